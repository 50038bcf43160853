"""A Hypothesis fuzzer for the options of ``krondyn excite`` and ``krondyn simulate``
(docs/security.md), in the pattern of tests/test_fuzz.py.

Every option gets either a sane value or a hostile one: huge, tiny, negative, zero, NaN,
infinity, Unicode digits, underscores, hex, empty, hostile strings, lists of the wrong
length. Each case runs the command line in-process in a sandbox directory on a small
robot, and asserts:

* the command returns 0, 1 (``simulate``: a run that stopped, with its message) or 2 (one
  line ``krondyn: error: ...``), and never raises;
* exit 0: the run file it wrote reads back (finite, strictly increasing t) and, for
  ``simulate``, summary.json is strict JSON; ``excite``'s trajectory keeps the joint limits;
* exit 2: nothing was written;
* no file appears outside the sandbox; each case finishes within a time budget.

Profiles: in the suite 24 cases (12 per command, about 40 s), the same every run; with
``KRONDYN_FUZZ=big``, ``KRONDYN_FUZZ_OPTIONS_EXAMPLES`` cases (default 400, about 12 min on the
2-core machine under load) from ``--hypothesis-seed``.
"""
import contextlib
import io
import json
import os
import shutil
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from hostile import HOSTILE
from krondyn.cli import main

BIG = os.environ.get("KRONDYN_FUZZ") == "big"
#: cases in all, half per command
EXAMPLES = int(os.environ.get("KRONDYN_FUZZ_OPTIONS_EXAMPLES", "400")) if BIG else 24
#: seconds one case may take (the sane time limits and durations below take a few)
CASE_BUDGET = 90.0

settings.register_profile("krondyn-fuzz-options", max_examples=max(EXAMPLES // 2, 1), deadline=None,
                          derandomize=not BIG, suppress_health_check=list(HealthCheck), database=None,
                          print_blob=True)

OUTSIDE = Path(tempfile.mkdtemp(prefix="krondyn-fuzz-options-outside-"))

#: text that is not a usable number, for any option
BAD_NUMBERS = ["nan", "inf", "-inf", "1e999", "-1e999", "1e-300", "-1", "0", "-0", "1e308", "5e-324",
               "\u0661", "\uff11", "1_0", "0x10", "", " ", "1e", ".", "+-1", "10**10", "pi/0", "1,2"]
bad = st.one_of(st.sampled_from(BAD_NUMBERS), st.sampled_from(HOSTILE), st.text(max_size=12))


def _num(lo, hi):
    return st.floats(lo, hi, allow_nan=False).map(lambda x: f"{x:.6g}")


def _opt(draw, name, tame, wild=bad, p_wild=0.07):
    """[name, value] with a sane value most of the time, a hostile one otherwise; or nothing."""
    choice = draw(st.integers(0, 99))
    if choice < 10:
        return []
    value = draw(wild) if choice < 10 + 100 * p_wild else draw(tame)
    return [name, value]


@st.composite
def excite_options(draw):
    argv = []
    argv += ["--duration", draw(bad if draw(st.integers(0, 19)) < 2 else _num(0.5, 4.0))]
    argv += _opt(draw, "--harmonics", st.integers(1, 4).map(str), st.one_of(bad, st.sampled_from(
        ["20000", "101", "-3", "2.5", "1e3"])))
    argv += _opt(draw, "--base-frequency", _num(0.2, 2.0), st.one_of(bad, st.sampled_from(["1e300", "1e-300", "1e4"])))
    argv += _opt(draw, "--rate", _num(20.0, 200.0), st.one_of(bad, st.sampled_from(["1e9", "1e6", "0.5"])))
    argv += _opt(draw, "--random", st.integers(1, 4).map(str), st.one_of(bad, st.sampled_from(
        ["100000000", "100001", "-5"])))
    argv += _opt(draw, "--seed", st.integers(0, 2**32 - 1).map(str), st.one_of(bad, st.sampled_from(
        ["-1", "4294967296", "1e3"])))
    # never a long valid time limit: the suite's budget
    argv += ["--time-limit", draw(st.one_of(_num(0.2, 1.5), st.sampled_from(["-1", "0", "nan", "1e300", "\u0661"])))
             if draw(st.integers(0, 19)) < 2 else draw(_num(0.2, 1.5))]
    argv += _opt(draw, "--boundary", st.sampled_from(["rest", "rest", "rest", "periodic"]),
                 st.sampled_from(["free", "", "rest\n"]))
    robot = draw(st.sampled_from(["planar2r", "planar2r", "paper-3link"]))
    return robot, argv


def _gains(n):
    one = _num(0.0, 400.0)
    return st.one_of(one, st.lists(one, min_size=n, max_size=n).map(",".join))


@st.composite
def simulate_options(draw):
    robot = draw(st.sampled_from(["planar2r", "planar2r", "paper-3link"]))
    n = 2 if robot == "planar2r" else 3
    wild_gain = st.one_of(bad, st.sampled_from(["1e308", "1e10", "-1e10", "1,2,3,4", "-50"]),
                          st.lists(_num(-1e3, 1e3), min_size=1, max_size=5).map(",".join))
    argv = ["--controller", draw(st.sampled_from(["computed-torque", "pd-gravity", "slotine-li", "feedforward"]))]
    argv += ["--duration", draw(st.one_of(_num(0.05, 0.3), st.sampled_from(["1e6", "1e-300", "-1", "nan", "\u0662"])))
             if draw(st.integers(0, 19)) < 2 else draw(_num(0.05, 0.3))]
    argv += _opt(draw, "--sample", _num(0.005, 0.05), st.one_of(bad, st.sampled_from(["1e-6", "1e-9", "1e7"])))
    argv += _opt(draw, "--kp", _gains(n), wild_gain)
    argv += _opt(draw, "--kd", _gains(n), wild_gain)
    argv += _opt(draw, "--lambda", _gains(n), wild_gain)
    argv += _opt(draw, "--k", _gains(n), wild_gain)
    argv += _opt(draw, "--rtol", _num(1e-10, 1e-4), st.one_of(bad, st.sampled_from(["1e-300", "2", "1e-14"])))
    argv += _opt(draw, "--atol", _num(1e-10, 1e-4), st.one_of(bad, st.sampled_from(["1e-300", "1e7"])))
    argv += _opt(draw, "--method", st.sampled_from(["DOP853", "RK45", "Radau", "LSODA"]),
                 st.one_of(st.sampled_from(["euler", "", "dop853"]), st.sampled_from(HOSTILE)))
    state = st.lists(_num(-1.0, 1.0), min_size=n, max_size=n).map(",".join)
    argv += _opt(draw, "--q0", state, st.one_of(bad, st.lists(_num(-1e300, 1e300), min_size=n, max_size=n)
                                               .map(",".join)))
    argv += _opt(draw, "--qd0", state, bad)
    argv += _opt(draw, "--friction", st.sampled_from(["auto", "on", "off"]), st.sampled_from(["yes", ""]))
    argv += ["--max-seconds", draw(st.one_of(st.just("20"), st.sampled_from(["0", "-1", "nan", "1e300"])))
             if draw(st.integers(0, 19)) < 2 else "20"]
    return robot, argv


# --------------------------------------------------------------------------- running one case

def _cli(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as exc:           # argparse: a usage error
            rc = exc.code
    return rc, out.getvalue(), err.getvalue()


def _one_line_error(rc, err, argv):
    lines = [ln for ln in err.splitlines() if ln.startswith("krondyn: error:")]
    assert len(lines) == 1, (argv, err)
    assert "Traceback" not in err


def _strict_json(text):
    def bad_constant(c):
        raise AssertionError(f"invalid JSON constant {c}")
    return json.loads(text, parse_constant=bad_constant)


def _listing(root: Path):
    return sorted(str(p) for p in root.rglob("*")) if root.exists() else []


def _sandboxed(run):
    parent = Path(tempfile.mkdtemp(prefix="krondyn-fuzz-options-"))
    sandbox = parent / "sandbox"
    sandbox.mkdir()
    before_outside = _listing(OUTSIDE)
    old_env, old_cwd = os.environ.get("KRONDYN_CACHE_DIR"), os.getcwd()
    os.environ["KRONDYN_CACHE_DIR"] = str(Path(tempfile.gettempdir()) / "krondyn-fuzz-options-cache")
    os.chdir(sandbox)
    t0 = time.monotonic()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            run(sandbox)
    finally:
        os.chdir(old_cwd)
        if old_env is None:
            os.environ.pop("KRONDYN_CACHE_DIR", None)
        else:
            os.environ["KRONDYN_CACHE_DIR"] = old_env
    assert time.monotonic() - t0 < CASE_BUDGET
    assert _listing(OUTSIDE) == before_outside
    created = set(_listing(parent)) - {str(sandbox)}
    assert all(p.startswith(str(sandbox)) for p in created)
    shutil.rmtree(parent, ignore_errors=True)


@settings(settings.get_profile("krondyn-fuzz-options"))
@given(excite_options())
def test_fuzz_excite_options(case):
    robot_name, options = case

    def run(sandbox):
        import krondyn
        from krondyn.io.runs import read_run
        from krondyn.ident.excitation import joint_limits
        argv = ["excite", robot_name, "--output", "traj.csv", "--quiet", *options]
        rc, out, err = _cli(argv)
        assert rc in (0, 2), (argv, rc, err)
        if rc == 2:
            _one_line_error(rc, err, argv)
            assert not (sandbox / "traj.csv").exists()
            event("excite: refused with a one-line error")
            return
        event("excite: designed")
        robot = krondyn.load(robot_name)
        traj = read_run(sandbox / "traj.csv", robot)
        assert traj.qd is not None and traj.qdd is not None
        lim = joint_limits(robot)
        assert np.all(traj.q >= lim.lower - 1e-9) and np.all(traj.q <= lim.upper + 1e-9)
        assert np.all(np.abs(traj.qd) <= lim.velocity + 1e-9)
        assert np.all(np.abs(traj.qdd) <= lim.acceleration + 1e-9)
        assert "condition number" in out and "wrote traj.csv" in out
    _sandboxed(run)


@settings(settings.get_profile("krondyn-fuzz-options"))
@given(simulate_options())
def test_fuzz_simulate_options(case):
    robot_name, options = case

    def run(sandbox):
        import krondyn
        from krondyn.io.runs import read_run
        argv = ["simulate", robot_name, "--output", "sim", "--quiet", *options]
        rc, out, err = _cli(argv)
        assert rc in (0, 1, 2), (argv, rc, err)
        if rc == 2:
            _one_line_error(rc, err, argv)
            assert not (sandbox / "sim" / "summary.json").exists()
            event("simulate: refused with a one-line error")
            return
        summary = _strict_json((sandbox / "sim" / "summary.json").read_text())
        assert summary["success"] is (rc == 0)
        if rc == 1:
            _one_line_error(rc, err, argv)
            assert summary["message"].startswith("simulation stopped:")
            event("simulate: stopped, with its message")
            return
        event("simulate: ran")
        run = read_run(sandbox / "sim" / "run.csv", krondyn.load(robot_name), require=("qd", "qdd", "tau"))
        for block in (run.q, run.qd, run.qdd, run.tau):
            assert np.all(np.isfinite(block))
        for f in ("q.png", "error.png", "torque.png"):
            assert (sandbox / "sim" / f).read_bytes()[:4] == b"\x89PNG"
    _sandboxed(run)
