"""Identification as a workflow: excitation design, simulation, real-log filtering, mismatches, report.

Independent sources:

* the "measured" torques of the noisy-log tests are the Robotics Toolbox for Python's
  ``Puma560().rne`` (Corke & Armstrong-Hélouvry's numbers, motor inertia and friction
  included), with Gaussian noise and encoder quantisation added here;
* the base-parameter tests compare Y_b θ_b with Pinocchio's ``rnea`` on models Pinocchio
  builds from the same URDF files (example-robot-data), and the base-parameter counts with
  figaroh 1.0's (Panda URDF 43, UR5 URDF 36);
* the URDF limits are compared with Pinocchio's own reading of the same files;
* the excitation's condition number is recomputed here with NumPy's SVD from the written
  trajectory, and compared with random trajectories drawn here.
"""
import io
import json
import warnings
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
import symengine as se

import krondyn
from krondyn.cli import main
from krondyn.ident.excitation import excite, fourier_trajectory, joint_limits
from krondyn.io.expr import parse_expression
from krondyn.io.runs import RunFileError, read_run, run_for, write_run
from test_urdf import PANDA_ARM, example_robot_data, pin_config, pinocchio_model

import pinocchio as pin  # a test dependency (pyproject [test]): never skipped
import roboticstoolbox as rtb  # a test dependency (pyproject [test]): never skipped

COUNTS_PER_REV = 2 ** 17


def run_cli(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def quiet(name, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return krondyn.load(name, **kw)


# ---- base parameters of real URDFs ------------------------------------------------------------

@pytest.mark.parametrize("name, relative, tip, keep, count", [
    ("panda", "panda_description/urdf/panda.urdf", "panda_hand_tcp", PANDA_ARM, 43),
    ("ur5", "ur_description/urdf/ur5_robot.urdf", None, None, 36),
])
def test_base_parameters_of_urdfs_reproduce_pinocchio_rnea(name, relative, tip, keep, count):
    path = example_robot_data(relative)
    robot = quiet(str(path), tip=tip)
    reg = krondyn.regressor(robot)
    base = reg.base_parameters()
    assert base.count == count                                       # figaroh 1.0: Panda 43, UR5 36
    model = pinocchio_model(path, keep=keep)
    data = model.createData()
    # θ_b from the symbolic expressions, evaluated by krondyn's whitelist parser at the file's θ
    values = {se.Symbol(k): float(v) for k, v in zip(reg.names, reg.theta_array)}
    theta_b = np.array([float(parse_expression(e).subs(values)) for e in base.expressions])
    rng = np.random.default_rng(17)
    worst = 0.0
    for _ in range(10):
        q, qd, qdd = rng.uniform(-np.pi, np.pi, robot.n), rng.uniform(-2, 2, robot.n), rng.uniform(-3, 3, robot.n)
        tau_pin = np.asarray(pin.rnea(model, data, pin_config(model, q), qd, qdd)).reshape(-1)
        tau_b = base.Y(q, qd, qdd) @ theta_b
        scale = max(float(np.abs(tau_pin).max()), 1.0)
        worst = max(worst, float(np.abs(tau_b - tau_pin).max()) / scale)
    assert worst < 1e-10, worst


# ---- joint limits -------------------------------------------------------------------------------

def test_urdf_limits_are_pinocchio_s():
    path = example_robot_data("panda_description/urdf/panda.urdf")
    robot = quiet(str(path), tip="panda_hand_tcp")
    model = pinocchio_model(path, keep=PANDA_ARM)
    lim = joint_limits(robot)
    np.testing.assert_array_equal(lim.lower, np.asarray(model.lowerPositionLimit))
    np.testing.assert_array_equal(lim.upper, np.asarray(model.upperPositionLimit))
    np.testing.assert_array_equal(lim.velocity, np.asarray(model.velocityLimit))
    assert all(d.startswith("acceleration") for d in lim.defaulted)    # URDF has none


def test_robot_file_limits_and_their_errors(tmp_path):
    text = ("name: one\nconvention: standard\nlinks:\n  - {joint: revolute, a: 0.5, mass: 1, com: [-0.25, 0, 0], "
            "inertia: [0.01, 0.02, 0.02], limits: %s}\n")
    path = tmp_path / "one.yaml"
    path.write_text(text % "{position: [-pi/2, 1], velocity: 3, acceleration: 7}")
    robot = krondyn.load(str(path))
    lim = robot.links[0].limits
    assert lim.position == (-np.pi / 2, 1.0) and lim.velocity == 3.0 and lim.acceleration == 7.0
    for bad, message in [("{position: [1, -1]}", "links[1].limits.position: lower 1 is not below upper -1"),
                         ("{velocity: -1}", "links[1].limits.velocity: must be positive"),
                         ("{speed: 1}", "links[1].limits.speed: unknown key"),
                         ("{velocity: l1}", "links[1].limits.velocity: a limit must be a number")]:
        path.write_text(text % bad)
        with pytest.raises(krondyn.RobotFileError, match=message.replace("[", r"\[").replace("]", r"\]")):
            krondyn.load(str(path))


# ---- excitation --------------------------------------------------------------------------------

def own_condition(robot, q, qd, qdd):
    """cond of the unit-norm-column base regressor, computed here."""
    base = krondyn.regressor(robot).base_parameters()
    W = base.Y(q, qd, qdd).reshape(-1, base.count)
    s = np.linalg.svd(W / np.linalg.norm(W, axis=0), compute_uv=False)
    return s[0] / s[-1]


@pytest.mark.slow
def test_optimised_excitation_beats_random_and_keeps_the_limits(tmp_path):
    robot = krondyn.load("paper-3link")
    code, out, err = run_cli(["excite", "paper-3link", "--duration", "6", "--harmonics", "3", "--time-limit", "8",
                              "--output", str(tmp_path / "traj.csv"), "--plot", str(tmp_path / "traj.png")])
    assert code == 0, err
    assert "condition number" in out and "best of 20 random feasible trajectories" in out
    traj = read_run(tmp_path / "traj.csv", robot)
    assert traj.robot == "paper-3link" and traj.bandwidth == pytest.approx(3 / 6)
    assert (tmp_path / "traj.png").read_bytes()[:4] == b"\x89PNG"
    # at rest at both ends, within the (default) limits everywhere
    lim = joint_limits(robot)
    for x in (traj.qd, traj.qdd):
        assert np.abs(x[[0, -1]]).max() < 1e-9
    assert np.all(traj.q >= lim.lower - 1e-9) and np.all(traj.q <= lim.upper + 1e-9)
    assert np.all(np.abs(traj.qd) <= lim.velocity + 1e-9) and np.all(np.abs(traj.qdd) <= lim.acceleration + 1e-9)
    # qd, qdd are the derivatives of q (central differences)
    dt = traj.t[1] - traj.t[0]
    assert np.abs(np.gradient(traj.q, dt, axis=0) - traj.qd)[2:-2].max() < 1e-3
    # its condition number, recomputed here, is below that of random feasible trajectories of
    # the same length drawn here (random Fourier series scaled to the limits)
    cond = own_condition(robot, traj.q, traj.qd, traj.qdd)
    rng = np.random.default_rng(5)
    best_random = np.inf
    for seed in range(20):
        t, q, qd, qdd = fourier_trajectory(3, duration=6.0, rate=100.0, period=6.0, harmonics=3, speed=1.0,
                                           seed=int(rng.integers(1 << 30)))
        s = min(lim.velocity[0] / np.abs(qd).max(), lim.acceleration[0] / np.abs(qdd).max(),
                np.pi / np.abs(q).max())
        best_random = min(best_random, own_condition(robot, s * q, s * qd, s * qdd))
    assert cond < best_random, (cond, best_random)
    # the printed figures are the result's
    ex_cond = float(out.split("condition number ")[1].split(" ")[0])
    assert ex_cond == pytest.approx(cond, rel=0.05)


def test_excite_python_api_and_errors():
    robot = krondyn.load("planar2r")
    ex = krondyn.excite(robot, duration=4.0, harmonics=2, random=5, time_limit=5)
    assert ex.condition < ex.random_condition and len(ex.random_conditions) == 5
    assert ex.trajectory.bandwidth == pytest.approx(0.5)
    with pytest.raises(krondyn.KrondynError, match="boundary"):
        krondyn.excite(robot, duration=4.0, boundary="free")
    with pytest.raises(krondyn.KrondynError, match="whole number of periods"):
        krondyn.excite(robot, duration=4.0, base_frequency=0.3, boundary="periodic")
    code, _, err = run_cli(["excite", "planar2r", "--duration", "-1", "--output", "x.csv"])
    assert code == 2 and "--duration: must be positive" in err and err.count("\n") == 1


def test_simulate_tracks_an_excitation_and_identify_takes_its_run(tmp_path):
    code, _, err = run_cli(["excite", "paper-3link", "--duration", "4", "--harmonics", "2", "--time-limit", "3",
                            "--random", "5", "--output", str(tmp_path / "traj.csv")])
    assert code == 0, err
    code, out, err = run_cli(["simulate", "paper-3link", "--controller", "computed-torque", "--reference",
                              str(tmp_path / "traj.csv"), "--duration", "4", "--sample", "0.01",
                              "--output", str(tmp_path / "sim"), "--quiet"])
    assert code == 0, err
    run = read_run(tmp_path / "sim" / "run.csv", krondyn.load("paper-3link"), require=("qd", "qdd", "tau"))
    traj = read_run(tmp_path / "traj.csv", n=3)
    assert np.abs(run.q[-1] - traj.q[-1]).max() < 1e-6                   # tracked
    code, out, err = run_cli(["identify", "paper-3link", "--data", str(tmp_path / "sim" / "run.csv"),
                              "--format", "json", "--output", str(tmp_path / "rep")])
    assert code == 0, err
    rep = json.loads(out)
    truth, ls = np.array(rep["truth"], float), np.array(rep["ls"], float)
    assert np.abs(ls - truth).max() <= 1e-6 * np.abs(truth).max()       # noise-free: exact
    # the consistent fit converges on noise-free data too, to the (consistent) truth
    cons = rep["consistent"]
    assert cons["fit"]["success"], cons["fit"]
    assert np.abs(np.array(cons["base"]) - truth).max() <= 1e-4 * np.abs(truth).max()
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "The robot has no actuators: no friction terms were identified." in md and rep["friction"] == []
    assert all(f"| b{k + 1} | `{e}` |" in md for k, e in enumerate(rep["base_names"]))   # the symbolic expressions
    assert "- 0.065*m3" in rep["base_names"][0]                # (l1² + l2²) m3 regrouped, l1 = 0.19, l2 = 0.17 m
    # a run of another robot is refused, naming both
    code, _, err = run_cli(["identify", "planar2r", "--data", str(tmp_path / "sim" / "run.csv")])
    assert code == 2 and err.count("\n") == 1
    assert "3 joints in the run (q1..q3), robot planar2r has 2 (link1, link2)" in err


# ---- mismatched runs ---------------------------------------------------------------------------

def test_mismatched_runs_are_refused(tmp_path):
    robot = krondyn.load("planar2r")
    t = np.linspace(0, 1, 11)
    q, qd, qdd, tau = np.random.default_rng(3).normal(size=(4, 11, 2))
    run = run_for(robot, t, q, qd, qdd, tau)
    write_run(tmp_path / "a.csv", run)
    other = tmp_path / "b.csv"
    other.write_text((tmp_path / "a.csv").read_text().replace("# robot: planar2r", "# robot: scara"))
    code, _, err = run_cli(["identify", "planar2r", "--data", str(other)])
    assert code == 2 and "line 2: recorded on robot 'scara', not 'planar2r'" in err and err.count("\n") == 1
    renamed = tmp_path / "c.csv"
    renamed.write_text((tmp_path / "a.csv").read_text().replace("# joints: link1, link2", "# joints: upper, fore"))
    code, _, err = run_cli(["identify", "planar2r", "--data", str(renamed)])
    assert code == 2 and "the run's joints (upper, fore) are not robot planar2r's (link1, link2)" in err
    extra = tmp_path / "d.csv"
    lines = (tmp_path / "a.csv").read_text().splitlines()
    header = next(i for i, ln in enumerate(lines) if not ln.startswith("#"))
    lines[header] += ",current1"
    lines[header + 1:] = [ln + ",0.5" for ln in lines[header + 1:]]
    extra.write_text("\n".join(lines) + "\n")
    code, _, err = run_cli(["identify", "planar2r", "--data", str(extra), "--no-consistent"])
    assert code == 2 and "unknown column 'current1'" in err and "--columns" in err
    code, _, err = run_cli(["identify", "planar2r", "--data", str(extra), "--no-consistent",
                            "--columns", "current1=-"])
    assert code == 0, err
    code, _, err = run_cli(["identify", "planar2r", "--data", str(extra), "--columns", "current1"])
    assert code == 2 and "--columns: expected FILE_COLUMN=NAME pairs" in err
    with pytest.raises(RunFileError, match="3 joints in the run"):
        krondyn.identify(robot, run_for(krondyn.load("paper-3link"), t, np.zeros((11, 3)), tau=np.zeros((11, 3))))


# ---- real logs: t, q, tau only -------------------------------------------------------------------

@pytest.fixture(scope="module")
def puma_logs():
    """A 20 s, 1 kHz run of the toolbox's PUMA 560 with 1 % torque noise and 2^17-count encoders,
    and a fresh noise-free run on another trajectory."""
    robot = quiet("puma560")
    puma = rtb.models.DH.Puma560()
    t, q, qd, qdd = fourier_trajectory(6, duration=20.0, rate=1000.0, speed=4.0, seed=1)
    tau = puma.rne(q, qd, qdd)
    rng = np.random.default_rng(7)
    tau_noisy = tau + 0.01 * np.sqrt(np.mean(tau ** 2, axis=0)) * rng.standard_normal(tau.shape)
    step = 2 * np.pi / COUNTS_PER_REV
    q_counts = np.round(q / step) * step
    tf, qf, qdf, qddf = fourier_trajectory(6, duration=20.0, rate=100.0, speed=4.0, seed=2)
    fresh = run_for(robot, tf, qf, qdf, qddf, puma.rne(qf, qdf, qddf))
    reg = krondyn.regressor(robot)
    return robot, reg, reg.base_parameters(), (t, q_counts, qd, qdd, tau_noisy), fresh


@pytest.mark.slow
def test_log_of_t_q_tau_only_predicts_a_fresh_run_within_3_percent(puma_logs, tmp_path):
    robot, reg, base, (t, q, qd, qdd, tau), fresh = puma_logs
    log = tmp_path / "log.csv"
    write_run(log, run_for(robot, t, q, tau=tau))
    write_run(tmp_path / "fresh.csv", fresh)
    res = krondyn.identify(reg, log, base=base, validate=tmp_path / "fresh.csv", consistent=False)
    f = res.filtering
    assert f.estimated == ("qd", "qdd") and f.cutoff_from == "spectrum" and f.cutoff == pytest.approx(2.5, rel=0.01)
    err = res.validation.errors["ls"]
    assert err["overall"] < 0.03 and np.all(err["relative"] < 0.03), err
    print(f"\nPUMA 560, t/q/tau log (1 % noise, 2^17 counts/rev): fresh-run RMS error "
          + ", ".join(f"{100 * r:.2f}%" for r in err["relative"]) + f"; overall {100 * err['overall']:.3f}%")
    # friction identified jointly: joint-side viscous G² B against the robot file's
    assert [fr.identified for fr in res.friction] == [(f"B{i}", f"Tcp{i}", f"Tcn{i}") for i in range(1, 7)]
    for i, fr in enumerate(res.friction):
        a = robot.links[i].actuator
        G, B = float(a.gear_ratio), float(a.viscous)
        assert fr.viscous == pytest.approx(G * G * B, rel=0.2, abs=5 * fr.viscous_std)
        tcp, tcn = (float(c) for c in a.coulomb)
        assert fr.offset == pytest.approx(abs(G) * (tcp + tcn) / 2, abs=max(5 * fr.offset_std, 0.05))


@pytest.mark.slow
def test_same_log_with_qdd_given_predicts_within_1_percent(puma_logs):
    robot, reg, base, (t, q, qd, qdd, tau), fresh = puma_logs
    k = slice(None, None, 10)                                         # every 10th sample, as logged at 100 Hz
    res = krondyn.identify(reg, run_for(robot, t[k], q[k], qd[k], qdd[k], tau[k]), base=base, validate=fresh,
                           consistent=False)
    assert res.filtering is None
    err = res.validation.errors["ls"]
    assert err["overall"] < 0.01 and np.all(err["relative"] < 0.01), err


def test_filtering_errors(tmp_path):
    robot = krondyn.load("planar2r")
    t = np.array([0.0, 0.01, 0.02, 0.05] + list(np.arange(0.06, 1.0, 0.01)))
    q = np.column_stack([np.sin(t), np.cos(t)])
    code, _, err = run_cli(["identify", "planar2r", "--data", _write(tmp_path / "u.csv", robot, t, q)])
    assert code == 2 and "not uniformly sampled" in err
    t = np.arange(0.0, 2.0, 0.01)
    q = np.column_stack([np.sin(t), np.cos(t)])
    code, _, err = run_cli(["identify", "planar2r", "--data", _write(tmp_path / "v.csv", robot, t, q),
                            "--cutoff", "80"])
    assert code == 2 and "is not below the Nyquist frequency 50 Hz" in err


def _write(path, robot, t, q):
    write_run(path, run_for(robot, t, q, tau=q))
    return str(path)
