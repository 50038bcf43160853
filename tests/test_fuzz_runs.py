"""A Hypothesis fuzzer for run files given to ``krondyn identify`` (docs/security.md).

Each case starts from a valid log of planar2r (t, q and, on a draw, q̇, q̈; τ from the model
along a closed-form trajectory) and mutates it: hostile text in the header lines (robot,
joints, bandwidth, the column line), wild numbers in cells (huge, tiny, zero, negative zero,
nan/inf spellings, non-ASCII digits, expressions), torques scaled by 0, 1e-300 or 1e300,
constant or overflowing positions, repeated or decreasing times, missing or extra columns,
truncated rows, blank and comment lines, NUL bytes and invalid UTF-8. It runs
``identify --format json`` in-process in a sandbox directory (on a sample with ``--validate``
on a second mutated file, with the consistent fit, with ``--output``) and asserts:

* the command returns 0, 1 (the consistent fit failed its own checks, said on one line) or 2,
  and never raises;
* exit 0 only with strictly valid JSON (no NaN or Infinity) whose numbers are finite;
  exit 2 with exactly one line ``krondyn: error: ...``;
* no file appears outside the sandbox; each case finishes within a time budget.

Profiles: in the suite, 40 cases, the same every run; with ``KRONDYN_FUZZ=big``,
``KRONDYN_FUZZ_RUN_EXAMPLES`` cases (default 1000), new ones for each ``--hypothesis-seed``.
"""
import contextlib
import io
import json
import math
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
EXAMPLES = int(os.environ.get("KRONDYN_FUZZ_RUN_EXAMPLES", "1000")) if BIG else 40
CASE_BUDGET = 120.0

settings.register_profile("krondyn-fuzz-runs", max_examples=EXAMPLES, deadline=None, derandomize=not BIG,
                          suppress_health_check=list(HealthCheck), database=None, print_blob=True)

OUTSIDE = Path(tempfile.mkdtemp(prefix="krondyn-fuzz-runs-outside-"))

hostile = st.one_of(st.sampled_from(HOSTILE), st.text(max_size=24))
wild_cell = st.one_of(
    st.sampled_from(["1e308", "-1e308", "1e309", "1e-320", "5e-324", "0", "-0", "-0.0", "nan", "inf", "-inf",
                     "NaN", "Infinity", "1_000", "0x10", "1/3", "pi", "\u0661", "\uff11", "", " ", "1e", ".", "+-1",
                     "9" * 400, "1" + "0" * 5000]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr), hostile)


def _log(draw):
    """A valid planar2r log: header lines, column names, rows (lists of strings)."""
    rate = draw(st.sampled_from([100.0, 50.0, 200.0]))
    duration = draw(st.sampled_from([20.0, 12.0, 20.0, 1.0, 0.05]))
    t = np.arange(0.0, duration, 1.0 / rate)
    w1, w2 = draw(st.floats(2.0, 6.0)), draw(st.floats(2.0, 6.0))
    q = np.column_stack([np.sin(w1 * t), 0.5 + np.cos(w2 * t)])
    qd = np.column_stack([w1 * np.cos(w1 * t), -w2 * np.sin(w2 * t)])
    qdd = np.column_stack([-w1 * w1 * np.sin(w1 * t), -w2 * w2 * np.cos(w2 * t)])
    m1, m2, l1, g = 1.0, 0.8, 1.0, 9.81                 # a rough τ: the fit needs only something finite
    tau = np.column_stack([(m1 + m2) * qdd[:, 0] + g * np.cos(q[:, 0]), m2 * qdd[:, 1] + g * l1 * np.cos(q[:, 1])])
    scale = draw(st.sampled_from([1.0] * 6 + [0.0, 1e-300, 1e300, -1.0, 1e-13, 1e13]))
    tau = tau * scale
    full = draw(st.booleans())
    cols = ["t", "q1", "q2"] + (["qd1", "qd2", "qdd1", "qdd2"] if full else []) + ["tau1", "tau2"]
    data = np.column_stack([t, q] + ([qd, qdd] if full else []) + [tau]) if t.size else np.empty((0, len(cols)))
    rows = [[repr(float(x)) for x in row] for row in data]
    head = ["# krondyn run"]
    if draw(st.booleans()):
        head.append("# robot: " + draw(st.one_of(st.just("planar2r"), st.just("planar2r"), st.just("planar2r"), hostile)))
    if draw(st.booleans()):
        head.append("# joints: " + draw(st.one_of(st.just("link1, link2"), st.just("link1, link2"), st.just("link1, link2"), hostile)))
    if draw(st.booleans()):
        head.append("# bandwidth: " + draw(st.one_of(st.sampled_from(["0.5 Hz", "0.5 Hz", "0.5 Hz", "1e300", "0", "-1", "nan"]),
                                                     hostile)))
    return head, cols, rows


@st.composite
def run_file(draw):
    head, cols, rows = _log(draw)
    for _ in range(draw(st.sampled_from([0, 0, 0, 1, 2, 4]))):
        kind = draw(st.integers(0, 9))
        if kind <= 3 and rows:                                   # a wild cell
            r, c = draw(st.integers(0, len(rows) - 1)), draw(st.integers(0, 63))
            if rows[r]:
                rows[r][c % len(rows[r])] = draw(wild_cell)
        elif kind == 4 and rows:                                 # a whole column wild or constant
            c = draw(st.integers(0, 63))
            value = draw(st.one_of(st.sampled_from(["0", "1e300", "-1e300", "1e-300"]), wild_cell))
            for row in rows:
                if row:
                    row[c % len(row)] = value
        elif kind == 5 and rows:                                 # repeated or decreasing time
            r = draw(st.integers(0, len(rows) - 1))
            rows[r][0] = draw(st.sampled_from(["0", "-1", rows[0][0]]))
        elif kind == 6:                                          # the column line
            cols = list(cols)
            op = draw(st.integers(0, 3))
            if op == 0 and len(cols) > 1:
                cols.pop(draw(st.integers(0, len(cols) - 1)))
            elif op == 1:
                cols.append(draw(st.one_of(st.sampled_from(["q3", "tau3", "t", "qd1", "energy", "e1"]), hostile)))
            elif op == 2:
                cols[draw(st.integers(0, len(cols) - 1))] = draw(hostile)
            else:
                cols = cols[::-1]
        elif kind == 7 and rows:                                 # a truncated or longer row
            r = draw(st.integers(0, len(rows) - 1))
            rows[r] = rows[r][:-1] if draw(st.booleans()) else rows[r] + ["0"]
        elif kind == 8:                                          # header lines
            head.append(draw(st.sampled_from(["#", "# robot:", "# joints: a,b,c", "", "# bandwidth: 1e-300"])))
        else:                                                    # drop rows
            rows = rows[: draw(st.integers(0, max(len(rows), 1)))]
    text = "\n".join(head + [",".join(cols)] + [",".join(r) for r in rows]) + "\n"
    raw = text.encode("utf-8", errors="surrogatepass")
    tail = draw(st.sampled_from([b""] * 6 + [b"\x00", b"\xff\xfe", b"\r\n", b"1,2"]))
    return raw + tail


def _cli(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as exc:
            rc = exc.code
    return rc, out.getvalue(), err.getvalue()


def _strict_json(text):
    def bad(c):
        raise AssertionError(f"invalid JSON constant {c}")
    return json.loads(text, parse_constant=bad)


def _finite(x):
    if isinstance(x, dict):
        return all(_finite(v) for v in x.values())
    if isinstance(x, list):
        return all(_finite(v) for v in x)
    if isinstance(x, float):
        return math.isfinite(x)
    return True


def _listing(root: Path):
    return sorted(str(p) for p in root.rglob("*")) if root.exists() else []


@settings(settings.get_profile("krondyn-fuzz-runs"))
@given(run_file(), run_file(), st.integers(0, 5))
def test_fuzz_identify_run_files(data, other, options):
    parent = Path(tempfile.mkdtemp(prefix="krondyn-fuzz-runs-"))
    sandbox = parent / "sandbox"
    sandbox.mkdir()
    before = _listing(OUTSIDE)
    old_env, old_cwd = os.environ.get("KRONDYN_CACHE_DIR"), os.getcwd()
    os.environ["KRONDYN_CACHE_DIR"] = str(sandbox / "cache")
    os.chdir(sandbox)
    try:
        (sandbox / "run.csv").write_bytes(data)
        (sandbox / "other.csv").write_bytes(other)
        argv = ["identify", "planar2r", "--data", "run.csv", "--format", "json", "--quiet"]
        if options != 0:
            argv.append("--no-consistent")
        if options in (1, 2):
            argv += ["--validate", "other.csv" if options == 1 else "run.csv"]
        if options == 3:
            argv += ["--output", "out"]
        if options == 4:
            argv += ["--cutoff", "3"]
        t0 = time.monotonic()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rc, out, err = _cli(argv)
        assert time.monotonic() - t0 < CASE_BUDGET
        assert "Traceback" not in err
        if rc == 0:
            event("identified")
            rep = _strict_json(out)
            assert _finite(rep)
            assert len(rep["ls"]) == rep["base_count"]
            if "validation" in rep:
                assert math.isfinite(rep["validation"]["ls"]["overall"])
        elif rc == 1:
            event("consistent fit failed")
            _strict_json(out)
            assert err.count("\n") == 1 and "consistent fit failed" in err
        else:
            event("refused with a one-line error")
            if BIG:
                event(err.split(": ")[3][:40] if err.count(": ") >= 3 else err[:40])
            assert rc == 2, (rc, err)
            lines = [ln for ln in err.splitlines() if ln.startswith("krondyn: error:")]
            assert len(lines) == 1 and err.count("\n") == 1, err
            assert out == ""
    finally:
        os.chdir(old_cwd)
        if old_env is None:
            os.environ.pop("KRONDYN_CACHE_DIR", None)
        else:
            os.environ["KRONDYN_CACHE_DIR"] = old_env
    assert _listing(OUTSIDE) == before
    shutil.rmtree(parent, ignore_errors=True)
