"""Identification you can trust: the cut-off on logs that are not periodic, and standard deviations
checked by Monte Carlo (docs/identification.md, "Filtering" and "Standard deviations").

The "measured" torques come from Pinocchio's RNEA on a model built from the DH numbers alone
(tests/engines.py), along a hand-written sum of sines (q, q̇, q̈ in closed form) whose
frequencies are not commensurate with the record: it starts and ends in motion, away from its
mean, with a DC offset on every joint.
"""
import io
import json
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest

import krondyn
from engines import dh_numbers, pinocchio_from_dh
from krondyn.cli import main
from krondyn.ident.filtering import _doubts, bandwidth_estimate, bandwidth_of
from krondyn.io.runs import run_for, write_run

COUNTS_PER_REV = 2 ** 17
FREQUENCIES = (0.8, 0.37, 0.53, 0.23)          # Hz: the highest is 0.8


def run_cli(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def trajectory(robot, seed, duration=10.0, rate=1000.0):
    """t, q, q̇, q̈ (closed form) and Pinocchio's τ along them."""
    import pinocchio as pin

    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, 1.0 / rate)
    n = robot.n
    q, qd, qdd = (np.zeros((t.size, n)) for _ in range(3))
    for j in range(n):
        for f in FREQUENCIES:
            a, ph, w = rng.uniform(0.3, 0.6), rng.uniform(0, 2 * np.pi), 2 * np.pi * f
            q[:, j] += a * np.sin(w * t + ph)
            qd[:, j] += a * w * np.cos(w * t + ph)
            qdd[:, j] -= a * w * w * np.sin(w * t + ph)
        q[:, j] += rng.uniform(-1, 1)                                         # the DC offset
    model = pinocchio_from_dh(*dh_numbers(robot))
    data = model.createData()
    tau = np.array([pin.rnea(model, data, q[i], qd[i], qdd[i]) for i in range(t.size)])
    return t, q, qd, qdd, tau


@pytest.fixture(scope="module")
def planar():
    robot = krondyn.load("planar2r")
    reg = krondyn.regressor(robot)
    return robot, reg, reg.base_parameters()


def test_non_periodic_log_gets_the_trajectory_s_bandwidth_and_predicts_a_fresh_run(planar, tmp_path):
    robot, reg, base = planar
    t, q, qd, qdd, tau = trajectory(robot, 1)
    assert np.all(np.abs(qd[[0, -1]]) > 0.1)                    # starts and ends in motion
    # the plain periodogram of this log reads the jump at the wrap-around as broad-band motion
    x = q - q.mean(axis=0)
    power = np.sum(np.abs(np.fft.rfft(x, axis=0)) ** 2, axis=1)
    plain = np.fft.rfftfreq(t.size, t[1] - t[0])[np.searchsorted(np.cumsum(power) / power.sum(), 0.999)]
    assert plain > 4.0
    step = 2 * np.pi / COUNTS_PER_REV
    rng = np.random.default_rng(5)
    log = tmp_path / "log.csv"
    write_run(log, run_for(robot, t, np.round(q / step) * step, tau=tau + 0.2 * rng.standard_normal(tau.shape)))
    t2, q2, qd2, qdd2, tau2 = trajectory(robot, 2)
    fresh = tmp_path / "fresh.csv"
    write_run(fresh, run_for(robot, t2, q2, qd2, qdd2, tau2))
    res = krondyn.identify(reg, log, base=base, validate=fresh, consistent=False)
    f = res.filtering
    assert f.cutoff_from == "spectrum" and f.bandwidth == pytest.approx(0.8, rel=0.1) and f.doubts == ()
    err = res.validation.errors["ls"]
    assert np.all(err["relative"] < 0.005) and err["overall"] < 0.005, err
    np.testing.assert_allclose(res.noise_std, 0.2, rtol=0.35)
    assert np.nanmax(np.abs(res.errors("ls")["normalized"])) < 4


def test_bandwidth_of_ignores_offsets_and_open_ends():
    t = np.arange(0.0, 7.77, 1e-3)
    for phase in (0.0, 0.7, 2.0):
        q = np.column_stack([3.0 + np.sin(2 * np.pi * 1.6 * t + phase), -2.0 + 0.5 * np.cos(2 * np.pi * 0.9 * t)])
        # within a few bins (1/T = 0.13 Hz) above the tone: what leaks past the end-matching
        # falls like f⁻⁶; the plain periodogram puts the 99.9 % point at several Hz
        assert 1.6 - 1 / 7.77 <= bandwidth_of(t, q) <= 1.6 + 5 / 7.77


def test_doubtful_cut_offs_are_reported(planar, tmp_path):
    robot, reg, base = planar
    t, q, qd, qdd, tau = trajectory(robot, 3, duration=30.0, rate=200.0)
    # a record of 2.4 periods: the spectrum cannot resolve the bandwidth (and a plain sine's
    # windowed and end-matched estimates disagree on so few bins)
    ts = np.arange(0.0, 3.0, 1e-3)
    est = bandwidth_estimate(ts, np.sin(2 * np.pi * 0.8 * ts + 0.3)[:, None])
    doubts = _doubts(est, 5 * est.bandwidth, "spectrum")
    assert est.cycles < 3 and any("periods of the estimated bandwidth" in d for d in doubts), doubts
    log = tmp_path / "log.csv"
    write_run(log, run_for(robot, t, q, tau=tau))
    code, out, err = run_cli(["identify", "planar2r", "--data", str(log), "--no-consistent", "--format", "json",
                              "--output", str(tmp_path / "rep")])
    assert code == 0, err
    assert json.loads(out)["filtering"]["doubts"] == []
    assert "DOUBTFUL" not in (tmp_path / "rep" / "report.md").read_text()
    code, out, err = run_cli(["identify", "planar2r", "--data", str(log), "--no-consistent", "--cutoff", "0.6",
                              "--format", "json", "--output", str(tmp_path / "rep2")])
    assert code == 0, err
    doubts = json.loads(out)["filtering"]["doubts"]
    assert len(doubts) == 1 and "above the cut-off 0.6 Hz" in doubts[0]
    assert "DOUBTFUL: " in (tmp_path / "rep2" / "report.md").read_text()


@pytest.mark.slow
def test_standard_deviations_and_noise_level_by_monte_carlo(planar):
    """60 logs of t, q, τ only (q with 1e-4 rad, τ with 0.2 N m of white noise), filtered by default:
    90–99 % of the parameter errors within ±2σ (95.4 % if σ is right), and the noise level the
    fit reports within 5 % of 0.2 N m on average, each within 40 %."""
    robot, reg, base = planar
    t, q, qd, qdd, tau = trajectory(robot, 11, duration=10.0, rate=500.0)
    z, noise = [], []
    for m in range(60):
        rng = np.random.default_rng(100 + m)
        run = run_for(robot, t, q + 1e-4 * rng.standard_normal(q.shape), tau=tau + 0.2 * rng.standard_normal(tau.shape))
        res = krondyn.identify(reg, run, base=base, consistent=False)
        z.append(res.errors("ls")["normalized"])
        noise.append(res.noise_std)
    z, noise = np.array(z), np.array(noise)
    inside = float(np.mean(np.abs(z) < 2))
    print(f"\nMonte Carlo, 60 logs: {100 * inside:.1f} % of {z.size} errors within 2 sigma; "
          f"noise {noise.mean(axis=0)} (0.2 added), z std {z.std(axis=0)}")
    assert 0.90 <= inside <= 0.99
    np.testing.assert_allclose(noise.mean(axis=0), 0.2, rtol=0.05)
    assert np.all(np.abs(noise / 0.2 - 1) < 0.4)


def test_noise_in_the_regressor_is_recognised(planar, tmp_path):
    """10 times the position noise (1e-3 rad) makes q's noise through q̈ the larger part of joint 1's
    residual noise (M11 q̈ with 0.04 rad/s² of noise at f_c = 4 Hz, against 0.017 N m of filtered τ
    noise): the fit says so; joint 2 (M22 = 0.17 kg m², several times smaller) stays dominated by τ."""
    robot, reg, base = planar
    t, q, qd, qdd, tau = trajectory(robot, 11, duration=10.0, rate=500.0)
    rng = np.random.default_rng(9)
    log = tmp_path / "log.csv"
    write_run(log, run_for(robot, t, q + 1e-3 * rng.standard_normal(q.shape),
                           tau=tau + 0.2 * rng.standard_normal(tau.shape)))
    res = krondyn.identify(reg, log, base=base, consistent=False)
    assert res.regressor_noise[0] > 0.5 and res.regressor_noise[1] < 0.5, res.regressor_noise
    code, out, err = run_cli(["identify", "planar2r", "--data", str(log), "--no-consistent"])
    assert code == 0, err
    assert "warning: joint 1:" in out and "errors in variables" in out and "warning: joint 2:" not in out
