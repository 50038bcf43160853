#!/usr/bin/env python3
"""Scaling with the number of joints: random standard-DH chains, n = 2 … 50, and 200.

For each n (a seeded random chain of revolute joints, the same generator as
tests/test_scaling.py):

* cold compile in a new process with an empty cache: wall time, the process's CPU time
  and the compilers' CPU time (the children of the process), Python's code generation;
* bytes of generated C, operation count of the kernels, translation units;
* one state from Python, interleaved with Pinocchio built from the same robot
  (krondyn.validate.pinocchio_plant) in this process: krondyn ``MCg`` against
  ``crba + computeCoriolisMatrix + computeGeneralizedGravity``, ``tau`` against ``rnea``;
  best of the rounds in process CPU time (the machine is shared: the minimum is the least
  disturbed, and CPU time is not charged the waits for a core);
* growth exponents fitted by least squares on log-log (n ≥ 7).

The 200-link chain is refused before generation (``MAX_JOINTS``): the time to refuse and
the message are recorded.

Usage::

    python benchmarks/bench_scaling.py                      # n = 2 … 50, ~5 minutes alone
    python benchmarks/bench_scaling.py --sizes 2,7,20       # some sizes
    python benchmarks/bench_scaling.py --json benchmarks/scaling.json
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE))

import krondyn  # noqa: E402
from bench import load_average, machine  # noqa: E402

warnings.simplefilter("ignore")

SIZES = (2, 3, 5, 7, 10, 15, 20, 25, 30, 40, 50)


def random_dh_mapping(n: int, seed: int) -> dict:
    """The robot-file mapping of a seeded random standard-DH chain of n revolute joints."""
    rng = np.random.default_rng(seed)
    links = []
    for _ in range(n):
        a, b = rng.uniform(0.01, 1.0, 2)
        c = rng.uniform(abs(a - b) + 0.005, a + b - 0.001)
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        inertia = Q @ np.diag([a, b, c]) @ Q.T
        links.append(dict(joint="revolute", theta=0.0, d=float(rng.uniform(-0.3, 0.3)),
                          a=float(rng.uniform(-0.3, 0.3)), alpha=float(rng.uniform(-3, 3)),
                          mass=float(rng.uniform(0.1, 10)), com=rng.uniform(-0.2, 0.2, 3).tolist(),
                          inertia=[float(x) for x in (inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1],
                                                      inertia[0, 2], inertia[1, 2])]))
    return dict(name=f"chain{n}", convention="standard", gravity=[0, 0, -9.81], links=links)


def chain(n: int):
    from krondyn.io.robotfile import robot_from_mapping
    return robot_from_mapping(random_dh_mapping(n, seed=n))


_CHILD = r"""
import json, os, resource, sys, time
t0 = time.perf_counter(); c0 = time.process_time()
sys.path.insert(0, sys.argv[3]); sys.path.insert(0, sys.argv[4])
from bench_scaling import chain
import krondyn
n = int(sys.argv[1])
model = krondyn.compile(chain(n), cache_dir=sys.argv[2], quiet=True)
wall = time.perf_counter() - t0
path = model.info["path"]
man = json.load(open(os.path.join(path, "manifest.json")))
files = [f for f in os.listdir(path) if f.endswith((".c", ".h"))]
print(json.dumps({"wall": wall, "cpu": time.process_time() - c0,
                  "cc_cpu": resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime
                  + resource.getrusage(resource.RUSAGE_CHILDREN).ru_stime,
                  "generate": man.get("generate_seconds"), "compile": man.get("compile_seconds"),
                  "bytes": sum(os.path.getsize(os.path.join(path, f)) for f in files),
                  "units": sum(f.endswith(".c") for f in files), "ops": sum(model.info["ops"].values()),
                  "width": model.info["width"]}))
"""


def cold_compile(n: int, cache_dir: Path) -> dict:
    res = subprocess.run([sys.executable, "-c", _CHILD, str(n), str(cache_dir), str(HERE), str(ROOT)],
                         capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(res.stderr)
    return json.loads(res.stdout.strip().splitlines()[-1])


def best_us(cands: dict, rounds: int, block: float) -> dict:
    """name -> the least µs per call over *rounds* interleaved rounds (blocks of ~block s).

    Timed in process CPU time (``time.process_time``): on a shared machine a block that
    waits for a core is not charged the wait, so the ratios between candidates stay fair."""
    counts = {}
    for name, fn in cands.items():
        fn()
        k = 1
        while True:
            t0 = time.process_time()
            for _ in range(k):
                fn()
            if time.process_time() - t0 > block / 4 or k > 1 << 20:
                break
            k *= 4
        counts[name] = max(1, int(k * block / max(time.process_time() - t0, 1e-9)))
    best = {name: float("inf") for name in cands}
    for _ in range(rounds):
        for name, fn in cands.items():
            k = counts[name]
            t0 = time.process_time()
            for _ in range(k):
                fn()
            best[name] = min(best[name], (time.process_time() - t0) / k * 1e6)
    return best


def one_state(n: int, cache_dir: Path, rounds: int, block: float) -> dict:
    from krondyn.validate import pinocchio_plant
    robot = chain(n)
    model = krondyn.compile(robot, cache_dir=cache_dir, quiet=True)
    plant = pinocchio_plant(robot)
    pin, pm, pd = plant.pin, plant.model, plant.data
    rng = np.random.default_rng(n)
    q, qd, qdd = (rng.uniform(-1, 1, n) for _ in range(3))
    M, C, g = model.MCg(q, qd)      # the same numbers (a sanity check of the benchmark)
    assert np.allclose(M, plant.M(q), rtol=1e-9, atol=1e-9) and np.allclose(g, plant.g(q), rtol=1e-9, atol=1e-9)
    mcg, tau = model.MCg, model.tau

    def pin_mcg():
        pin.crba(pm, pd, q)
        pin.computeCoriolisMatrix(pm, pd, q, qd)
        pin.computeGeneralizedGravity(pm, pd, q)
    t = best_us({"MCg": lambda: mcg(q, qd), "pin M+C+g": pin_mcg, "tau": lambda: tau(q, qd, qdd),
                 "rnea": lambda: pin.rnea(pm, pd, q, qd, qdd)}, rounds, block)
    return {"MCg_us": t["MCg"], "pin_MCg_us": t["pin M+C+g"], "tau_us": t["tau"], "rnea_us": t["rnea"],
            "MCg_ratio": t["MCg"] / t["pin M+C+g"], "tau_ratio": t["tau"] / t["rnea"]}


def refuse_200() -> dict:
    t0 = time.perf_counter()
    try:
        krondyn.compile(chain(200), cache=False, quiet=True)
    except krondyn.KrondynError as exc:
        return {"seconds": time.perf_counter() - t0, "error": f"{type(exc).__name__}: {exc}"}
    return {"seconds": time.perf_counter() - t0, "error": None}


def exponent(rows, key, n_min=7) -> float | None:
    pts = [(r["n"], r[key]) for r in rows if r["n"] >= n_min and r.get(key)]
    if len(pts) < 2:
        return None
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


def report(rows, fits, big, mach, loads) -> str:
    out = [f"Machine: {mach.get('cpu', '?')}, {mach.get('cores')} cores; {mach.get('compiler', '')}.",
           f"Load average before / after: {loads[0]} / {loads[1]} (a shared machine: wall times include "
           "waiting for a core; the CPU columns do not).", "",
           "| n | cold compile wall s | python CPU s | compiler CPU s | bytes of C | units | operations | "
           "`MCg` µs | Pinocchio M+C+g µs | ratio | `tau` µs | `rnea` µs | ratio |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['n']} | {r['wall']:.2f} | {r['cpu']:.2f} | {r['cc_cpu']:.2f} | {r['bytes']:,} | {r['units']} | "
                   f"{r['ops']:,} | {r['MCg_us']:.2f} | {r['pin_MCg_us']:.2f} | {r['MCg_ratio']:.2f} | "
                   f"{r['tau_us']:.2f} | {r['rnea_us']:.2f} | {r['tau_ratio']:.2f} |")
    out += ["", "Growth exponents (least squares on log-log, n ≥ 7): " +
            ", ".join(f"{k} n^{v:.2f}" for k, v in fits.items() if v is not None) + ".", "",
            f"200 links: refused in {big['seconds']:.2f} s — {big['error']}"]
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default=",".join(map(str, SIZES)))
    ap.add_argument("--rounds", type=int, default=25)
    ap.add_argument("--block", type=float, default=0.02)
    ap.add_argument("--json", default=None, help="write the results here")
    args = ap.parse_args(argv)
    sizes = [int(x) for x in args.sizes.split(",")]
    mach, load0 = machine(), load_average()
    rows = []
    with tempfile.TemporaryDirectory(prefix="kd-scaling-") as tmp:
        for n in sizes:
            cache = Path(tmp) / f"n{n}"
            row = {"n": n, **cold_compile(n, cache)}
            row.update(one_state(n, cache, args.rounds, args.block))
            rows.append(row)
            print(f"n = {n}: cold {row['wall']:.2f} s (compiler CPU {row['cc_cpu']:.2f} s), "
                  f"{row['bytes']:,} bytes, MCg {row['MCg_ratio']:.2f}x Pinocchio, tau {row['tau_ratio']:.2f}x rnea",
                  flush=True)
    big = refuse_200()
    fits = {key: exponent(rows, key) for key in ("wall", "cc_cpu", "bytes", "ops", "MCg_us", "pin_MCg_us",
                                                 "tau_us", "rnea_us")}
    loads = (load0, load_average())
    text = report(rows, fits, big, mach, loads)
    print(text)
    if args.json:
        Path(args.json).write_text(json.dumps({"machine": mach, "load": loads, "rows": rows, "exponents": fits,
                                               "n200": big}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
