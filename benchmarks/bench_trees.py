#!/usr/bin/env python3
"""Kinematic trees: krondyn's compiled models against Pinocchio on real robots, in one run.

Robots (example-robot-data, fixed base, the whole tree; a ``<mimic>`` element is removed, so
that its joint is independent — Pinocchio's default reading, ``mimic=False``): Baxter (19
joints), the Allegro right hand (16), Talos ``talos_reduced`` (32). Pinocchio is built from the
same file (``pin.buildModelFromUrdf``).

1. One state from Python (interleaved rounds in one process, median µs per call; the C
   backend): ``MCg`` against ``crba + computeCoriolisMatrix + computeGeneralizedGravity``,
   ``tau`` against ``rnea``, ``qdd`` against ``aba``, ``tau_derivatives`` against
   ``computeRNEADerivatives``.
2. A batch of 10⁵ states: ``MCg`` in one call against a Python loop over the three Pinocchio
   calls, without and with the results stored (median of rounds, µs per state); and a batch of
   100 states, whose outputs stay in the cache, for the kernels' own cost (M and C are written
   dense: 8 (2n² + n) bytes per state, 5.9 KB for Baxter, 16.6 KB for Talos).
3. The cold compile of Talos (a new process, an empty cache): ``krondyn.compile`` (M, C, g,
   τ, q̈, …) and the first ``tau_derivatives`` call (the part built on first use: fk,
   Jacobians, derivatives), wall time and the CPU time of the process and of the compilers.
4. Operation counts of the generated kernels (after CSE) with the branch sparsity (sibling
   entries of M, C and ∂τ/∂q are the constant 0, no work) and without it (the same tree
   recursion made to compute every entry i ≤ j of M, every C_ij and ∂τ_i/∂q_j as a chain would:
   ``ChainValues.support`` replaced, for this count only, by {0 … i}).

The machine is shared: figures move with its load (the load average is printed).

Usage::

    python benchmarks/bench_trees.py                    # ~5 minutes
    python benchmarks/bench_trees.py --quick            # fewer rounds, a batch of 10^4
    python benchmarks/bench_trees.py --json benchmarks/results_trees.json
"""
from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE))

import krondyn  # noqa: E402
from bench import interleaved, load_average, machine  # noqa: E402

warnings.simplefilter("ignore")

ROBOTS = {
    "baxter": "baxter_description/urdf/baxter.urdf",
    "allegro": "allegro_hand_description/urdf/allegro_right_hand.urdf",
    "talos": "talos_data/robots/talos_reduced.urdf",
}
MIMIC = re.compile(r"<mimic\b[^>]*/>|<mimic\b[^>]*>.*?</mimic>", re.S)


def robot_file(rel: str, tmp: Path) -> Path:
    """example-robot-data's file, its <mimic> elements removed (written to *tmp* if any)."""
    from test_urdf import example_robot_data
    path = example_robot_data(rel)
    text, count = MIMIC.subn("", path.read_text())
    if not count:
        return path
    out = tmp / path.name
    out.write_text(text)
    return out


def pinocchio(path: Path):
    import pinocchio as pin
    model = pin.buildModelFromUrdf(str(path))
    model.gravity.linear = np.array([0.0, 0.0, -krondyn.io.urdf.STANDARD_GRAVITY])
    return pin, model, model.createData()


def pin_config(model, q):
    from test_urdf import pin_config as cfg
    return cfg(model, q)


def single_state(robot, path, rounds, block, cache_dir):
    pin, pm, pd = pinocchio(path)
    model = krondyn.compile(robot, "c", cache_dir=cache_dir, quiet=True)
    n = robot.n
    rng = np.random.default_rng(1)
    q, qd, qdd = (rng.uniform(-1, 1, n) for _ in range(3))
    qp = pin_config(pm, q)
    tau = pin.rnea(pm, pd, qp, qd, qdd).copy()
    model.tau_derivatives(q, qd, qdd)                       # the extra part, built before timing
    cands = {
        "krondyn MCg": lambda: model.MCg(q, qd),
        "pinocchio crba+C+g": lambda: (pin.crba(pm, pd, qp), pin.computeCoriolisMatrix(pm, pd, qp, qd),
                                       pin.computeGeneralizedGravity(pm, pd, qp)),
        "krondyn tau": lambda: model.tau(q, qd, qdd),
        "pinocchio rnea": lambda: pin.rnea(pm, pd, qp, qd, qdd),
        "krondyn qdd": lambda: model.qdd(q, qd, tau),
        "pinocchio aba": lambda: pin.aba(pm, pd, qp, qd, tau),
        "krondyn tau_derivatives": lambda: model.tau_derivatives(q, qd, qdd),
        "pinocchio computeRNEADerivatives": lambda: pin.computeRNEADerivatives(pm, pd, qp, qd, qdd),
    }
    return interleaved(cands, rounds, block)


def batch(robot, path, N, rounds, cache_dir):
    pin, pm, pd = pinocchio(path)
    model = krondyn.compile(robot, "c", cache_dir=cache_dir, quiet=True)
    n = robot.n
    rng = np.random.default_rng(2)
    Q, QD = rng.uniform(-1, 1, (N, n)), rng.uniform(-1, 1, (N, n))
    QP = np.array([pin_config(pm, q) for q in Q])
    Mo, Co, go = np.empty((N, n, n)), np.empty((N, n, n)), np.empty((N, n))
    small = 100
    Qs, QDs = Q[:small].copy(), QD[:small].copy()

    def loop():
        for i in range(N):
            pin.crba(pm, pd, QP[i])
            pin.computeCoriolisMatrix(pm, pd, QP[i], QD[i])
            pin.computeGeneralizedGravity(pm, pd, QP[i])

    def loop_store():
        for i in range(N):
            Mo[i] = pin.crba(pm, pd, QP[i])
            Co[i] = pin.computeCoriolisMatrix(pm, pd, QP[i], QD[i])
            go[i] = pin.computeGeneralizedGravity(pm, pd, QP[i])

    def small_batches():
        for _ in range(N // small):
            model.MCg(Qs, QDs)
    cands = {"krondyn MCg (one call)": lambda: model.MCg(Q, QD), "pinocchio loop crba+C+g": loop,
             "pinocchio loop crba+C+g, results stored": loop_store, "krondyn MCg, batches of 100": small_batches}
    samples = {k: [] for k in cands}
    for _ in range(rounds):
        for k, fn in cands.items():
            t0 = time.perf_counter()
            fn()
            samples[k].append((time.perf_counter() - t0) / N * 1e6)
    return {k: statistics.median(v) for k, v in samples.items()}


_COLD = r"""
import json, sys, time, warnings
warnings.simplefilter("ignore")
import numpy as np
import krondyn
path, cache = sys.argv[1], sys.argv[2]
robot = krondyn.load(path, massless_ok=True)
t0 = time.perf_counter()
c0 = time.process_time()
model = krondyn.compile(robot, "c", cache_dir=cache, quiet=True)
main = time.perf_counter() - t0
cpu = time.process_time() - c0
import resource
cc = resource.getrusage(resource.RUSAGE_CHILDREN)
cc = cc.ru_utime + cc.ru_stime
z = np.zeros(robot.n)
t0 = time.perf_counter()
model.tau_derivatives(z, z, z)
extra = time.perf_counter() - t0
cc2 = resource.getrusage(resource.RUSAGE_CHILDREN)
cc2 = cc2.ru_utime + cc2.ru_stime - cc
print(json.dumps({"compile (s)": main, "first tau_derivatives (s)": extra, "n": robot.n, "compile: process CPU (s)": cpu,
                  "compile: compilers CPU (s)": cc, "derivatives: compilers CPU (s)": cc2}))
"""


def cold_compile(path: Path) -> dict:
    with tempfile.TemporaryDirectory() as cache:
        res = subprocess.run([sys.executable, "-c", _COLD, str(path), cache], capture_output=True, text=True,
                             check=True, cwd=ROOT)
    return json.loads(res.stdout.strip().splitlines()[-1])


def op_counts(robot) -> dict:
    """Operations (mul, add, div, functions) of the kernels with and without the sparsity."""
    from krondyn.codegen import spatial as sp
    from krondyn.codegen.derivatives import spatial_derivative_programs
    from krondyn.codegen.prepare import prepare
    prepared = prepare(robot)

    def count(progs):
        out = {}
        for name, names in (("M", ["kin", "M"]), ("C", ["kin", "C"]), ("M, C, g", ["kin", "M", "C", "gk"]),
                            ("tau", ["kin", "tau"]), ("dtau", ["kin", "dtau"])):
            out[name] = sum(v for nm in names for k, v in progs[nm].ops().items() if k in ("mul", "add", "div", "fun"))
        return out
    sparse = count(spatial_derivative_programs(prepared.robot, prepared.free))
    original = sp.ChainValues.support
    try:
        sp.ChainValues.support = lambda self, i: frozenset(range(i + 1))     # every entry, as a chain
        dense = count(spatial_derivative_programs(prepared.robot, prepared.free))
    finally:
        sp.ChainValues.support = original
    pairs = sum(1 for i in range(robot.n) for j in range(i + 1, robot.n)
                if i not in robot.support(j))
    return {"with sparsity": sparse, "without": dense, "sibling pairs (i<j)": pairs,
            "pairs (i<j)": robot.n * (robot.n - 1) // 2}


def report(results: dict, meta: dict) -> str:
    L = [f"Measured by `benchmarks/bench_trees.py` ({meta['rounds']} interleaved rounds of ~{meta['block']:g} s blocks "
         f"for one state, {meta['batch_rounds']} rounds for batches of {meta['N']}); load average "
         f"{meta['load0']} before, {meta['load1']} after (a shared machine: 2 cores, other work running).", "",
         "### One state from Python (µs per call, median; ratio = krondyn / Pinocchio)", "",
         "| robot | n | M + C + g | crba + C + g | ratio | tau | rnea | ratio | qdd | aba | ratio "
         "| tau_derivatives | computeRNEADerivatives | ratio |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    pairs = [("krondyn MCg", "pinocchio crba+C+g"), ("krondyn tau", "pinocchio rnea"), ("krondyn qdd", "pinocchio aba"),
             ("krondyn tau_derivatives", "pinocchio computeRNEADerivatives")]
    for name, r in results.items():
        s = r["single"]
        cells = []
        for a, b in pairs:
            cells += [f"{s[a]:.2f}", f"{s[b]:.2f}", f"{s[a] / s[b]:.2f}"]
        L.append(f"| {name} | {r['n']} | " + " | ".join(cells) + " |")
    L += ["", f"### A batch of {meta['N']} states (µs per state, median)", "",
          "| robot | krondyn MCg (one call) | Pinocchio loop crba + C + g | speed-up | same loop, results stored "
          "| speed-up | krondyn MCg, batches of 100 | speed-up (loop / it) |", "|---|---|---|---|---|---|---|---|"]
    for name, r in results.items():
        b = r["batch"]
        a, p = b["krondyn MCg (one call)"], b["pinocchio loop crba+C+g"]
        ps, sm = b["pinocchio loop crba+C+g, results stored"], b["krondyn MCg, batches of 100"]
        L.append(f"| {name} | {a:.2f} | {p:.2f} | {p / a:.1f}x | {ps:.2f} | {ps / a:.1f}x | {sm:.2f} | {p / sm:.1f}x |")
    L += ["", "### Operation counts of the kernels (after CSE; mul + add + div + functions)", "",
          "| robot | sibling pairs / pairs | M | C | M, C, g | tau | dtau |", "|---|---|---|---|---|---|---|"]
    for name, r in results.items():
        o = r["ops"]
        cells = [f"{o['with sparsity'][k]} ({o['without'][k]})" for k in ("M", "C", "M, C, g", "tau", "dtau")]
        L.append(f"| {name} | {o['sibling pairs (i<j)']} / {o['pairs (i<j)']} | " + " | ".join(cells) + " |")
    L += ["", "(in brackets: without the sparsity — the same recursion computing every entry)"]
    if "cold" in meta:
        c = meta["cold"]
        L += ["", f"### Cold compile of Talos (fixed base, {c['n']} joints; a new process, an empty cache)", "",
              f"`krondyn.compile(robot, 'c')`: {c['compile (s)']:.1f} s wall (the process {c['compile: process CPU (s)']:.1f} s "
              f"of CPU, the C compilers {c['compile: compilers CPU (s)']:.1f} s of CPU on 2 cores); the first "
              f"`tau_derivatives` call (fk, Jacobians, derivatives built on first use): "
              f"{c['first tau_derivatives (s)']:.1f} s wall (the compilers {c['derivatives: compilers CPU (s)']:.1f} s of CPU)."]
    return "\n".join(L)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--rounds", type=int, default=None)
    ap.add_argument("--block", type=float, default=0.2)
    ap.add_argument("--batch", type=int, default=None)
    ap.add_argument("--batch-rounds", type=int, default=None)
    ap.add_argument("--robots", default=",".join(ROBOTS))
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    rounds = args.rounds or (3 if args.quick else 7)
    N = args.batch or (10_000 if args.quick else 100_000)
    batch_rounds = args.batch_rounds or (2 if args.quick else 3)
    meta = {"rounds": rounds, "block": args.block, "N": N, "batch_rounds": batch_rounds, "load0": load_average(),
            "machine": machine()}
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name in args.robots.split(","):
            path = robot_file(ROBOTS[name], tmp)
            robot = krondyn.load(path, massless_ok=True)
            print(f"{name}: {robot.n} joints", flush=True)
            r = {"n": robot.n}
            print("  operation counts ...", flush=True)
            r["ops"] = op_counts(robot)
            print("  one state ...", flush=True)
            r["single"] = single_state(robot, path, rounds, args.block, tmp / "cache")
            print(f"  batch of {N} ...", flush=True)
            r["batch"] = batch(robot, path, N, batch_rounds, tmp / "cache")
            results[name] = r
            if name == "talos":
                print("  cold compile ...", flush=True)
                meta["cold"] = cold_compile(path)
    meta["load1"] = load_average()
    text = report(results, meta)
    print(text)
    if args.json:
        args.json.write_text(json.dumps({"meta": meta, "results": results}, indent=1))


if __name__ == "__main__":
    main()
