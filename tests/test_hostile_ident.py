"""Hostile logs for ``krondyn identify`` (docs/security.md, "Identification"): each class gives a
one-line error with exit 2, or a bounded, correct result.

Classes: torques all zero; torques of 1e-300 or ±1e300; positions that overflow the regressor;
a file without line ends (``/dev/zero``) or larger than the byte limit; NUL bytes and non-UTF-8;
``--validate`` on such a log (``"overall"`` never Infinity); too many numbers in all.
"""
import io
import json
import math
import os
import time
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest

import krondyn
from krondyn.cli import main
from krondyn.io import runs
from krondyn.io.runs import RunFileError, read_run, run_for, write_run


def run_cli(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def one_line_error(code, err, *needles):
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("krondyn: error:") and "Traceback" not in err, err
    for needle in needles:
        assert needle in err, err


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """planar2r along a closed-form trajectory (q, q̇, q̈ written out by hand), τ from the model."""
    folder = tmp_path_factory.mktemp("hostile-logs")
    robot = krondyn.load("planar2r")
    t = np.arange(0, 4, 0.01)
    q = np.column_stack([np.sin(1.3 * t), np.cos(2.1 * t)])
    qd = np.column_stack([1.3 * np.cos(1.3 * t), -2.1 * np.sin(2.1 * t)])
    qdd = np.column_stack([-1.69 * np.sin(1.3 * t), -4.41 * np.cos(2.1 * t)])
    tau = krondyn.regressor(robot).tau(q, qd, qdd)
    paths = {}
    for name, tt in (("zero", 0 * tau), ("tiny", 1e-300 * np.sign(tau)), ("huge", 1e300 * np.sign(tau)),
                     ("neghuge", -1e300 * np.ones_like(tau)), ("ok", tau)):
        paths[name] = folder / f"{name}.csv"
        write_run(paths[name], run_for(robot, t, q, qd, qdd, tt))
        paths[name + "_q"] = folder / f"{name}_q.csv"
        write_run(paths[name + "_q"], run_for(robot, t, q, tau=tt))
    return robot, paths


@pytest.mark.parametrize("name, needle", [("zero", "every torque is zero"), ("tiny", "largest |tau| is 1e-300"),
                                          ("huge", "largest |tau| is 1e+300"), ("neghuge", "largest |tau| is 1e+300")])
@pytest.mark.parametrize("suffix", ["", "_q"])
def test_torques_all_zero_tiny_or_huge_are_one_line_errors(logs, name, needle, suffix):
    _, paths = logs
    code, out, err = run_cli(["identify", "planar2r", "--data", str(paths[name + suffix]), "--format", "json"])
    one_line_error(code, err, needle, f"{name}{suffix}.csv")
    assert out == ""


@pytest.mark.parametrize("name", ["zero", "tiny", "huge"])
def test_validate_on_such_a_log_is_an_error_not_infinity(logs, name):
    _, paths = logs
    code, out, err = run_cli(["identify", "planar2r", "--data", str(paths["ok"]), "--validate", str(paths[name]),
                              "--format", "json", "--no-consistent"])
    one_line_error(code, err, f"{name}.csv")
    assert "Infinity" not in out and "NaN" not in out


def test_validate_on_a_good_log_gives_a_finite_overall(logs):
    """The bounded, correct result: the model's own torques are predicted exactly."""
    _, paths = logs
    code, out, err = run_cli(["identify", "planar2r", "--data", str(paths["ok"]), "--validate", str(paths["ok"]),
                              "--format", "json", "--no-consistent"])
    assert code == 0, err

    def bad(c):
        raise AssertionError(c)
    rep = json.loads(out, parse_constant=bad)
    assert 0 <= rep["validation"]["ls"]["overall"] < 1e-9


def test_positions_that_overflow_the_regressor(logs, tmp_path):
    robot, _ = logs
    t = np.arange(0, 4, 0.01)
    q = np.column_stack([1e300 * np.sin(t), np.cos(t)])
    path = tmp_path / "far.csv"
    write_run(path, run_for(robot, t, q, q, q, np.ones_like(q)))
    code, _, err = run_cli(["identify", "planar2r", "--data", str(path)])
    one_line_error(code, err, "far.csv", "|q| up to 1e+300")


def test_dev_zero_is_refused_at_once():
    if not os.path.exists("/dev/zero"):
        pytest.skip("no /dev/zero on this system")
    start = time.monotonic()
    code, _, err = run_cli(["identify", "planar2r", "--data", "/dev/zero"])
    one_line_error(code, err, "/dev/zero: line 1: longer than 65536 bytes")
    assert time.monotonic() - start < 5


def test_byte_limit_line_limit_nul_and_utf8(tmp_path, monkeypatch):
    path = tmp_path / "big.csv"
    path.write_text("t,q1,q2,tau1,tau2\n" + "".join(f"{k}.0,0,0,0,0\n" for k in range(200)))
    monkeypatch.setattr(runs, "MAX_BYTES", 1000)
    with pytest.raises(RunFileError, match=r"big.csv: line \d+: the file is larger than 1000 bytes"):
        read_run(path, n=2)
    monkeypatch.setattr(runs, "MAX_BYTES", 1 << 30)
    path.write_text("t,q1,q2\n0," + "1" * 70000 + ",0\n")
    with pytest.raises(RunFileError, match="line 2: longer than 65536 bytes"):
        read_run(path, n=2)
    path.write_bytes(b"t,q1,q2\n0,0\x00,0\n")
    with pytest.raises(RunFileError, match="line 2: a NUL byte"):
        read_run(path, n=2)
    path.write_bytes(b"t,q1,q2\n0,\xff,0\n")
    with pytest.raises(RunFileError, match="line 2: not UTF-8 text"):
        read_run(path, n=2)
    path.write_bytes(b"\xef\xbb\xbft,q1,q2\n0,0,0\n1,1,1\n")        # a byte-order mark is still fine
    assert read_run(path, n=2).q.tolist() == [[0.0, 0.0], [1.0, 1.0]]


def test_numbers_in_all_are_bounded(tmp_path, monkeypatch):
    path = tmp_path / "many.csv"
    path.write_text("t,q1,q2\n" + "".join(f"{k},0,0\n" for k in range(50)))
    monkeypatch.setattr(runs, "MAX_VALUES", 60)
    with pytest.raises(RunFileError, match="line 22: more than 60 numbers in all"):
        read_run(path, n=2)


def test_python_api_gives_the_same_errors(logs):
    robot, paths = logs
    run = read_run(paths["ok"], robot)
    with pytest.raises(RunFileError, match="every torque is zero"):
        krondyn.identify(robot, run.with_(tau=np.zeros_like(run.tau)), consistent=False)
    with pytest.raises(RunFileError, match="tau: not every value is a finite number"):
        krondyn.identify(robot, run.with_(tau=np.full_like(run.tau, math.nan)), consistent=False)
