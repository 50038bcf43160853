"""Timings that tests must not assert (they depend on the machine): printed as one JSON
line for docs/benchmarks.md.

* URDF refusals: how long ``krondyn.load`` takes to refuse each bad file of
  tests/data/urdf (entity declarations, xacro, ...), the slowest reported;
* the GIL during a C batch: the share of a 300 000-state Panda ``MCg`` call during which
  another Python thread kept running (1.0: it never waited);
* PUMA 560 identification from a simulated run: ``krondyn identify`` wall time.

Run: ``python benchmarks/timings.py``.
"""
from __future__ import annotations

import json
import sys
import threading
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))


def urdf_refusals() -> dict:
    import krondyn
    worst, name = 0.0, None
    for f in sorted((ROOT / "tests" / "data" / "urdf").glob("bad_*.urdf")):
        t0 = time.perf_counter()
        try:
            krondyn.load(f)
        except krondyn.KrondynError:
            pass
        dt = time.perf_counter() - t0
        if dt > worst:
            worst, name = dt, f.name
    return {"slowest refusal (s)": round(worst, 4), "file": name}


def gil_share() -> dict:
    import krondyn
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = krondyn.compile(krondyn.load("panda"), quiet=True)
    Q = np.random.default_rng(0).uniform(-1, 1, (300_000, 7))
    span = {}

    def work():
        span["t0"] = time.perf_counter()
        model.MCg(Q, Q)
        span["t1"] = time.perf_counter()
    t = threading.Thread(target=work)
    stamps = []
    t.start()
    while t.is_alive():
        stamps.append(time.perf_counter())
    t.join()
    t0, t1 = span["t0"], span["t1"]
    inside = [t0] + [s for s in stamps if t0 < s < t1] + [t1]
    gap = max(b - a for a, b in zip(inside, inside[1:]))
    return {"batch call (s)": round(t1 - t0, 3), "longest wait of the other thread (s)": round(gap, 4),
            "share of the call the other thread ran": round(1 - gap / (t1 - t0), 3)}


def identification() -> dict:
    """``krondyn identify puma560`` on a 20 s Fourier run of the Robotics Toolbox's PUMA 560
    with 2 % torque noise (the run of tests/test_identify.py)."""
    import io
    import tempfile
    from contextlib import redirect_stderr, redirect_stdout

    from krondyn.cli import main as cli
    from krondyn.io.runs import write_run
    from test_identify import NOISE, simulate
    with tempfile.TemporaryDirectory() as tmp:
        train, _ = simulate(1, NOISE)
        write_run(Path(tmp) / "train.csv", train)
        t0 = time.perf_counter()
        with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()):
            code = cli(["identify", "puma560", "--data", str(Path(tmp) / "train.csv"), "--format", "json",
                        "--quiet"])
        return {"exit status": code, "samples": int(len(train.t)),
                "krondyn identify wall time (s)": round(time.perf_counter() - t0, 2)}


def main():
    out = {"urdf": urdf_refusals(), "gil": gil_share(), "identification": identification()}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
