"""Identification: the PUMA 560 simulated by an independent engine, identified by krondyn.

The "measured" torques come from the Robotics Toolbox for Python's ``Puma560().rne``
(Corke & Armstrong-Hélouvry's parameters, motor inertia and friction included), along
krondyn's Fourier excitation trajectory, with Gaussian torque noise of 2 % of each joint's
RMS torque. krondyn identifies the base parameters from that run (``krondyn identify``)
and predicts the torques of a fresh trajectory, which the toolbox computes without noise.
"""
import io
import json
import warnings
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest

import krondyn
from krondyn.cli import main
from krondyn.ident.excitation import fourier_trajectory
from krondyn.ident.identify import identify, prediction_error
from krondyn.io.runs import Run, RunFileError, read_run, write_run

import roboticstoolbox as rtb  # a test dependency (pyproject [test]): never skipped

NOISE = 0.02


def run_cli(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def simulate(seed, noise):
    """A Fourier run of the toolbox's PUMA 560: t, q, qd, qdd, tau (+ noise), and the noise level."""
    t, q, qd, qdd = fourier_trajectory(6, duration=20.0, rate=100.0, speed=4.0, seed=seed)
    tau = rtb.models.DH.Puma560().rne(q, qd, qdd)
    sigma = noise * np.sqrt(np.mean(tau ** 2, axis=0))
    rng = np.random.default_rng(seed + 100)
    return Run(t, q, qd, qdd, tau + sigma * rng.standard_normal(tau.shape)), sigma


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("runs")
    train, sigma = simulate(1, NOISE)
    fresh, _ = simulate(2, 0.0)
    write_run(folder / "train.csv", train)
    write_run(folder / "fresh.csv", fresh)
    return folder, train, fresh, sigma


def own_inertia(theta10):
    """I_C from standard parameters, written out here: I_C = I_O − m S(c)ᵀS(c), c = h/m."""
    m, h = theta10[0], np.asarray(theta10[1:4])
    xx, yy, zz, xy, xz, yz = theta10[4:10]
    IO = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    c = h / m
    return m, IO - m * (c @ c * np.eye(3) - np.outer(c, c))


def test_identify_the_toolbox_puma_and_predict_a_fresh_run(runs):
    folder, train, fresh, sigma = runs
    code, out, err = run_cli(["identify", "puma560", "--data", str(folder / "train.csv"),
                              "--validate", str(folder / "fresh.csv"), "--format", "json",
                              "--output", str(folder / "report")])
    assert code == 0, err
    rep = json.loads(out)
    assert json.loads((folder / "report" / "report.json").read_text()) == rep
    print(f"\nPUMA 560 identification: {rep['base_count']} base parameters, condition {rep['condition']:.3g} "
          "(its run time: benchmarks/timings.py)")
    # the noise level is recovered
    assert np.allclose(rep["noise_std"], sigma, rtol=0.1)
    # the estimates are within their statistical error of the toolbox's true values
    for est in ("ls", "consistent"):
        nrm = np.array([np.nan if x is None else x for x in rep["errors"][est]["normalized"]])
        assert np.nanmax(np.abs(nrm)) < 5.0, est
        print(f"  {est}: max |error|/std {np.nanmax(np.abs(nrm)):.2f}")
    truth, ls, std = (np.array(rep[k], dtype=float) for k in ("truth", "ls", "ls_std"))
    big = np.abs(truth) > 10 * std                               # well-determined parameters
    print(f"  LS relative error of the {big.sum()} well-determined base parameters: "
          f"max {np.max(np.abs(ls - truth)[big] / np.abs(truth[big])):.2%}")
    # torque prediction on the fresh run, against the toolbox's noise-free torques
    for est in ("ls", "consistent"):
        v = rep["validation"][est]
        assert max(v["relative_rms"]) < 0.02 and v["overall"] < 0.02, (est, v)
        print(f"  {est}: RMS prediction error per joint "
              + ", ".join(f"{100 * r:.2f}%" for r in v["relative_rms"]) + f"; overall {100 * v['overall']:.2f}%")
    # the consistent estimate is physically consistent, checked here from its standard parameters
    std_params = rep["consistent"]["standard"]
    for i in range(1, 7):
        th = [std_params[k] for k in (f"m{i}", f"h{i}x", f"h{i}y", f"h{i}z", f"IO{i}xx", f"IO{i}yy", f"IO{i}zz",
                                       f"IO{i}xy", f"IO{i}xz", f"IO{i}yz")]
        m, IC = own_inertia(th)
        assert m > 0 and np.all(np.linalg.eigvalsh(IC) > 0), (i, m, np.linalg.eigvalsh(IC))
        assert std_params[f"Jm{i}"] >= 0 and std_params[f"B{i}"] >= 0
        assert std_params[f"Tcp{i}"] >= 0 >= std_params[f"Tcn{i}"]


def test_density_constraint_gives_a_positive_pseudo_inertia(runs):
    _, train, fresh, _ = runs
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        reg = krondyn.regressor(krondyn.load("puma560"))
    base = reg.base_parameters()
    pd = identify(reg, train, base=base)
    dens = identify(reg, train, base=base, constraint="density")
    assert dens.fit["misfit"] >= pd.fit["misfit"] - 1e-6             # a smaller set fits no better
    th = dens.consistent_standard
    for i in range(6):
        m, hx, hy, hz, xx, yy, zz, xy, xz, yz = th[14 * i:14 * i + 10]
        IO = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        J = np.zeros((4, 4))
        J[:3, :3] = 0.5 * np.trace(IO) * np.eye(3) - IO                  # ∫ r rᵀ dm
        J[:3, 3] = J[3, :3] = (hx, hy, hz)
        J[3, 3] = m
        assert np.all(np.linalg.eigvalsh(J) > 0)
        _, IC = own_inertia(th[14 * i:14 * i + 10])
        e = np.sort(np.linalg.eigvalsh(IC))
        assert e[0] + e[1] >= e[2] * (1 - 1e-9)                         # the triangle inequality
    assert prediction_error(dens, fresh, estimate="consistent")["overall"] < 0.02


def test_unweighted_least_squares_and_a_prior_from_the_robot_file(runs):
    _, train, fresh, _ = runs
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        reg = krondyn.regressor(krondyn.load("puma560"))
    ident = identify(reg, train, weighted=False, prior="robot")
    assert prediction_error(ident, fresh)["overall"] < 0.02
    assert prediction_error(ident, fresh, estimate="consistent")["overall"] < 0.02
    with pytest.raises(krondyn.KrondynError, match="constraint"):
        identify(reg, train, constraint="lmi")


def test_fourier_trajectory_derivatives_are_exact():
    t, q, qd, qdd = fourier_trajectory(3, duration=10.0, rate=1000.0, seed=4)
    dt = t[1] - t[0]
    assert np.abs(np.gradient(q, dt, axis=0) - qd)[2:-2].max() < 1e-5
    assert np.abs(np.gradient(qd, dt, axis=0) - qdd)[2:-2].max() < 1e-4
    assert np.abs(qd).max() <= 1.0


def test_run_files_round_trip_and_extra_columns_only_when_mapped(tmp_path):
    run, _ = simulate(3, NOISE)
    write_run(tmp_path / "a.csv", run)
    back = read_run(tmp_path / "a.csv", n=6)
    for name in ("t", "q", "qd", "qdd", "tau"):
        assert np.array_equal(getattr(back, name), getattr(run, name))
    (tmp_path / "b.csv").write_text("# a comment\n\ncurrent, tau1, time, q1, qd1, qdd1\n"
                                    "7, 1.5, 0, 0.1, 0.2, 0.3\n9, -2, 0.01, 0.2, 0.3, 0.4\n")
    with pytest.raises(RunFileError, match="line 3, column 1: unknown column 'current'"):
        read_run(tmp_path / "b.csv", n=1)
    b = read_run(tmp_path / "b.csv", n=1, columns={"current": "-", "time": "t"})
    assert b.tau[:, 0].tolist() == [1.5, -2.0] and b.q[:, 0].tolist() == [0.1, 0.2] and b.t.tolist() == [0, 0.01]


@pytest.mark.parametrize("text, message", [
    ("t,q1,qd1,qdd1\n0,0,0,0\n1,0,0,0\n", "line 1: the header lacks the column(s) tau1..tau1"),
    ("t,q1,qd1,qdd1,tau1\n0,0,0,0,0\n1,0,abc,0,0\n", "line 3, column 3 (qd1): 'abc' is not a number"),
    ("t,q1,qd1,qdd1,tau1\n0,0,0,nan,0\n", "line 2, column 4 (qdd1): 'nan' is not a number"),
    ("t,q1,qd1,qdd1,tau1\n0,0,0,0\n", "line 2: expected 5 values (the header's columns), got 4"),
    ("t,q1,q1,qd1,qdd1,tau1\n", "line 1, column 3: column 'q1' appears twice"),
    ("t,q1,qd1,qdd1,tau1\n0,0,0,0,0\n", "line 1: need at least two samples after the header"),
    ("t,q1,qd1,qdd1,tau1\n0,0,0,0,0\n0,0,0,0,0\n", "line 3, column 1 (t): time 0 does not increase"),
    ("t,q1,tau1,x\n0,0,0,0\n1,0,0,0\n", "line 1, column 4: unknown column 'x'"),
    ("", "no header line"),
])
def test_bad_run_files_give_one_line_errors(tmp_path, text, message):
    robot = tmp_path / "one.yaml"
    robot.write_text("name: one\nconvention: standard\nlinks:\n  - {joint: revolute, d: 0, a: 0.5, alpha: 0, "
                     "mass: 1, com: [-0.25, 0, 0], inertia: [0.01, 0.02, 0.02]}\n")
    path = tmp_path / "run.csv"
    path.write_text(text)
    code, out, err = run_cli(["identify", str(robot), "--data", str(path)])
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert err.startswith(f"krondyn: error: {path}: ") and message in err, err


def test_bad_run_for_a_two_joint_robot_names_the_missing_columns(tmp_path):
    path = tmp_path / "run.csv"
    path.write_text("t,q1,qd1,qdd1,tau1\n0,0,0,0,0\n")
    code, _, err = run_cli(["identify", "planar2r", "--data", str(path)])
    assert code == 2 and "line 1: 1 joints in the run (q1..q1), robot planar2r has 2 (link1, link2)" in err
    code, _, err = run_cli(["identify", "planar2r", "--data", str(tmp_path / "missing.csv")])
    assert code == 2 and "missing.csv: cannot read" in err


def test_too_few_samples(tmp_path):
    path = tmp_path / "run.csv"
    path.write_text("t,q1,q2,qd1,qd2,qdd1,qdd2,tau1,tau2\n0,0,0,0,0,0,0,0,0\n0.1,0,0,0,0,0,0,0,0\n")
    code, _, err = run_cli(["identify", "planar2r", "--data", str(path)])
    assert code == 2 and "2 samples give 4 equations for 6 base parameters" in err


def test_identify_text_report(runs, tmp_path):
    folder, *_ = runs
    code, out, err = run_cli(["identify", "puma560", "--data", str(folder / "train.csv"),
                              "--validate", str(folder / "fresh.csv"), "--output", str(tmp_path / "r")])
    assert code == 0, err
    assert "base parameters from 2000 samples" in out and "prediction on" in out and "link 6: m = " in out
    assert "friction joint 1: identified B1, Tcp1, Tcn1" in out
    md = (tmp_path / "r" / "report.md").read_text()
    assert "## Base parameters" in md and "## Validation" in md and "## Friction" in md
    for name in ("torque_fit.png", "torque_validation.png"):
        assert (tmp_path / "r" / name).read_bytes()[:4] == b"\x89PNG"
