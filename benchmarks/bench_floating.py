#!/usr/bin/env python3
"""Floating bases: krondyn's compiled free-flyer models against Pinocchio on real robots, in one run.

Robots (example-robot-data, floating base, the whole tree; a ``<mimic>`` element is removed, so
that its joint is independent — Pinocchio's default reading): Solo12 (12 joints), ANYmal C (12),
Unitree G1 (29), TALOS ``talos_reduced`` (32), TALOS ``talos_full_v2`` (44).
krondyn reads the text with ``robot_from_urdf_string(text, tree=True, floating=True,
massless_ok=True)``; Pinocchio builds the same text with ``buildModelFromXML(text,
JointModelFreeFlyer())``, gravity (0, 0, −9.80665). Conventions: Pinocchio's free-flyer,
q = [p, quaternion x y z w, joints] (nq = n + 7), v = [v_B, ω_B, q̇] (nv = n + 6).

1. One state from Python (interleaved rounds in one process, median µs per call; the C
   backend): ``MCg`` and ``M``, ``C``, ``g`` as three calls against ``crba +
   computeCoriolisMatrix + computeGeneralizedGravity``; ``tau`` against ``rnea``; ``qdd``
   against ``aba``; ``centroidal_map`` against ``computeCentroidalMap``; ``com`` against
   ``centerOfMass``; ``centroidal_map_dot_v`` against ``computeCentroidalMapTimeVariation``
   (then Ȧ_G v); Solo12's four feet, ``jacobians`` against ``computeFrameJacobian`` × 4
   (LOCAL_WORLD_ALIGNED). And, in the same rounds, where krondyn's time goes: the front's
   q → z (``model._z``) alone, the kernels at z (``model._inner.M(z)`` …) alone, the base's pose
   (``model._pose``) and, for comparison, the same robot compiled on a fixed base: its ``jacobian`` /
   ``fk`` of one foot.
2. A batch of 10⁵ Solo12 states: ``MCg`` and ``qdd`` in one call (C backend, batches on every
   processor; and ``MCg`` of a model compiled with ``threads=1``, and in
   batches of 100, whose outputs stay in the cache, for the kernels' own cost) and the JAX
   backend (``jax_enable_x64``, ``jax.jit`` of the batched call, timed after the warm-up; the
   jit time is reported) against Python loops over Pinocchio (median of rounds, µs per state).
3. Cold compiles of TALOS full (a new process, an empty cache, ``quiet=True``): C backend and
   NumPy backend, wall time and the CPU time of the process and of the compilers.

``tau_derivatives`` against ``computeRNEADerivatives`` (both in the tangent space).

The machine is shared: figures move with its load (the load average is recorded).

Usage::

    python benchmarks/bench_floating.py                 # ~4 minutes
    python benchmarks/bench_floating.py --quick         # fewer rounds, a batch of 10^4, no JAX
    python benchmarks/bench_floating.py --json benchmarks/results_floating.json
    python benchmarks/bench_floating.py --robots solo12,anymal_c,g1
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
    "solo12": "solo_description/robots/solo12.urdf",
    "talos_reduced": "talos_data/robots/talos_reduced.urdf",
    "talos_full": "talos_data/robots/talos_full_v2.urdf",
    "anymal_c": "anymal_c_simple_description/urdf/anymal.urdf",
    "g1": "g1_description/urdf/g1_29dof_rev_1_0.urdf",
}
DEFAULT = "solo12,anymal_c,g1,talos_reduced,talos_full"
COLD = "talos_full"
FEET = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
G = 9.80665
MIMIC = re.compile(r"<mimic\b[^>]*/>|<mimic\b[^>]*>.*?</mimic>", re.S)

TARGETS = {          # (krondyn candidate, Pinocchio candidate): ratio at most
    "M + C + g (MCg)": ("krondyn MCg", "pinocchio crba+C+g", 0.5),
    "M + C + g (three calls)": ("krondyn M+C+g", "pinocchio crba+C+g", 0.5),
    "tau": ("krondyn tau", "pinocchio rnea", 0.5),
    "qdd": ("krondyn qdd", "pinocchio aba", 0.8),
    "tau_derivatives": ("krondyn tau_derivatives", "pinocchio computeRNEADerivatives", 0.5),
    "centroidal_map": ("krondyn centroidal_map", "pinocchio computeCentroidalMap", 0.5),
    "com": ("krondyn com", "pinocchio centerOfMass", None),
    "centroidal_map_dot_v": ("krondyn centroidal_map_dot_v", "pinocchio computeCentroidalMapTimeVariation", None),
    "jacobians (4 feet)": ("krondyn jacobians (4 feet)", "pinocchio computeFrameJacobian x4", None),
}


def urdf_text(rel: str) -> str:
    """example-robot-data's file, its <mimic> elements removed."""
    from test_urdf import example_robot_data
    return MIMIC.sub("", example_robot_data(rel).read_text())


def load(rel: str):
    """(robot, Pinocchio model) of the file as tests/test_floating.py's ``load_real``."""
    import pinocchio as pin

    from krondyn.io.urdf import robot_from_urdf_string
    text = urdf_text(rel)
    robot = robot_from_urdf_string(text, source=rel, tree=True, floating=True, massless_ok=True)
    pm = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    pm.gravity.linear = np.array([0.0, 0.0, -G])
    return robot, pm


def states(robot, count, seed):
    from krondyn.configuration import ConfigurationSpace
    rng = np.random.default_rng(seed)
    Q = ConfigurationSpace.of(robot).random_configuration(rng, count, position_box=(-2.0, 2.0))
    return np.asarray(Q, dtype=float), rng.standard_normal((count, robot.nv)), rng.standard_normal((count, robot.nv))


def single_state(robot, pm, model, rounds, block, feet):
    import pinocchio as pin
    pd = pm.createData()
    Q, V, A = states(robot, 1, 1)
    q, v, a = Q[0], V[0], A[0]
    tau = pin.rnea(pm, pd, q, v, a).copy()
    z = model._z("M", q)
    inner = model._inner
    LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def dAv():
        pin.computeCentroidalMapTimeVariation(pm, pd, q, v)
        return pd.dAg @ v
    cands = {
        "krondyn MCg": lambda: model.MCg(q, v),
        "krondyn M+C+g": lambda: (model.M(q), model.C(q, v), model.g(q)),
        "pinocchio crba+C+g": lambda: (pin.crba(pm, pd, q), pin.computeCoriolisMatrix(pm, pd, q, v),
                                       pin.computeGeneralizedGravity(pm, pd, q)),
        "krondyn tau": lambda: model.tau(q, v, a),
        "pinocchio rnea": lambda: pin.rnea(pm, pd, q, v, a),
        "krondyn qdd": lambda: model.qdd(q, v, tau),
        "pinocchio aba": lambda: pin.aba(pm, pd, q, v, tau),
        "krondyn tau_derivatives": lambda: model.tau_derivatives(q, v, a),
        "pinocchio computeRNEADerivatives": lambda: pin.computeRNEADerivatives(pm, pd, q, v, a),
        "krondyn centroidal_map": lambda: model.centroidal_map(q),
        "pinocchio computeCentroidalMap": lambda: pin.computeCentroidalMap(pm, pd, q),
        "krondyn com": lambda: model.com(q),
        "pinocchio centerOfMass": lambda: pin.centerOfMass(pm, pd, q),
        "krondyn centroidal_map_dot_v": lambda: model.centroidal_map_dot_v(q, v),
        "pinocchio computeCentroidalMapTimeVariation": dAv,
        # where krondyn's time goes
        "front _z (q -> z)": lambda: model._z("M", q),
        "front _pose": lambda: model._pose("centroidal_map", q),
        "kernel M(z)": lambda: inner.M(z),
        "krondyn M": lambda: model.M(q),
        "kernel MCg(z, v)": lambda: inner.MCg(z, v),
        "kernel tau(z, v, a)": lambda: inner.tau(z, v, a),
        "kernel qdd(z, v, tau)": lambda: inner.qdd(z, v, tau),
    }
    if feet:
        ids = [pm.getFrameId(f) for f in feet]
        from dataclasses import replace

        from krondyn.robot import Base
        # the same robot on a fixed base, for comparison (the floating model reads its frames
        # from its own fk program)
        fixed = krondyn.compile(replace(model.robot, base=Base(name=model.robot.base.name)), "c", quiet=True)
        qJ = q[7:]
        model.jacobians(q, feet)                    # the task-space part, built on first use
        fixed.jacobians(qJ, feet)
        cands.update({
            "krondyn jacobians (4 feet)": lambda: model.jacobians(q, feet),
            "pinocchio computeFrameJacobian x4": lambda: [pin.computeFrameJacobian(pm, pd, q, i, LWA) for i in ids],
            "fixed-base jacobian (1 foot)": lambda: fixed.jacobian(qJ, feet[0]),
            "fixed-base fk (1 foot)": lambda: fixed.fk(qJ, feet[0]),
            "fixed-base jacobians (4 feet)": lambda: fixed.jacobians(qJ, feet),
        })
    return interleaved(cands, rounds, block)


def batch(robot, pm, model, N, rounds, jax_model, serial):
    """µs per state of one batch call against Python loops over Pinocchio, interleaved rounds."""
    import pinocchio as pin
    pd = pm.createData()
    Q, V, A = states(robot, N, 2)
    TAU = np.array([pin.rnea(pm, pd, q, v, a) for q, v, a in zip(Q, V, A)])

    def loop_mcg():
        for i in range(N):
            pin.crba(pm, pd, Q[i])
            pin.computeCoriolisMatrix(pm, pd, Q[i], V[i])
            pin.computeGeneralizedGravity(pm, pd, Q[i])

    def loop_aba():
        for i in range(N):
            pin.aba(pm, pd, Q[i], V[i], TAU[i])

    def touch():
        """Fresh arrays of MCg's output size (M, C, g: 8 (2 nv² + nv) bytes a state), written once."""
        for shape in ((N, robot.nv, robot.nv), (N, robot.nv, robot.nv), (N, robot.nv)):
            np.empty(shape).fill(0.0)
    small = 100
    Qs, Vs = Q[:small].copy(), V[:small].copy()

    def small_batches():
        for _ in range(N // small):
            model.MCg(Qs, Vs)
    cands = {"krondyn C MCg (one call)": lambda: model.MCg(Q, V),
             "krondyn C MCg (one call, threads=1)": lambda: serial.MCg(Q, V),
             "krondyn C MCg, batches of 100": small_batches,
             "krondyn C qdd (one call)": lambda: model.qdd(Q, V, TAU),
             "front _z of the batch": lambda: model._z("MCg", Q),
             "pinocchio loop crba+C+g": loop_mcg, "pinocchio loop aba": loop_aba,
             "write fresh arrays of MCg's output size": touch}
    jit = {}
    if jax_model is not None:
        import jax
        import jax.numpy as jnp
        Qj, Vj, Tj = jnp.asarray(Q), jnp.asarray(V), jnp.asarray(TAU)
        f_mcg = jax.jit(lambda q, v: jax_model.MCg(q, v))
        f_qdd = jax.jit(lambda q, v, t: jax_model.qdd(q, v, t))
        for name, f, args in (("MCg", f_mcg, (Qj, Vj)), ("qdd", f_qdd, (Qj, Vj, Tj))):
            t0 = time.perf_counter()
            jax.block_until_ready(f(*args))                 # trace, compile, first run
            jit[name] = time.perf_counter() - t0
        M_c = np.asarray(model.MCg(Q[:50], V[:50])[0])
        M_j = np.asarray(f_mcg(Qj, Vj)[0][:50])
        jit["max |M_jax - M_c| (first 50 states)"] = float(np.abs(M_j - M_c).max())
        cands["JAX MCg (jit, batched call)"] = lambda: jax.block_until_ready(f_mcg(Qj, Vj))
        cands["JAX qdd (jit, batched call)"] = lambda: jax.block_until_ready(f_qdd(Qj, Vj, Tj))
    samples = {k: [] for k in cands}
    for _ in range(rounds):
        for k, fn in cands.items():
            t0 = time.perf_counter()
            fn()
            samples[k].append((time.perf_counter() - t0) / N * 1e6)
    jit["samples (µs per state)"] = {k: [round(x, 4) for x in v] for k, v in samples.items()}
    return {k: statistics.median(v) for k, v in samples.items()}, jit


_COLD = r"""
import json, re, resource, sys, time, warnings
warnings.simplefilter("ignore")
sys.path.insert(0, "tests")
import krondyn
from krondyn.io.urdf import robot_from_urdf_string
from test_urdf import example_robot_data
rel, backend, cache = sys.argv[1], sys.argv[2], sys.argv[3]
text = re.sub(r"<mimic\b[^>]*/>|<mimic\b[^>]*>.*?</mimic>", "", example_robot_data(rel).read_text(), flags=re.S)
robot = robot_from_urdf_string(text, source=rel, tree=True, floating=True, massless_ok=True)
t0, c0 = time.perf_counter(), time.process_time()
model = krondyn.compile(robot, backend, cache_dir=cache, quiet=True)
wall, cpu = time.perf_counter() - t0, time.process_time() - c0
cc = resource.getrusage(resource.RUSAGE_CHILDREN)
print(json.dumps({"backend": backend, "n": robot.n, "compile (s)": wall, "compile: process CPU (s)": cpu,
                  "compile: compilers CPU (s)": cc.ru_utime + cc.ru_stime, "model": type(model).__name__,
                  "cache": model.info.get("cache"), "method": model.info.get("method"), "ops": model.info.get("ops")}))
"""


def cold_compile(rel: str, backend: str, cache: Path) -> dict:
    """``krondyn.compile`` in a new process with an empty cache (*cache* is left filled)."""
    res = subprocess.run([sys.executable, "-c", _COLD, rel, backend, str(cache)], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    return json.loads(res.stdout.strip().splitlines()[-1])


# --------------------------------------------------------------------------- report

def _status(ratio, target):
    return "—" if target is None else ("met" if ratio <= target else "**missed**")


def report(results: dict, meta: dict) -> str:
    names = list(results)
    L = [f"Measured by `benchmarks/bench_floating.py` ({meta['rounds']} interleaved rounds of ~{meta['block']:g} s "
         f"blocks for one state, {meta['batch_rounds']} rounds for the batch of {meta['N']}); load average "
         f"{meta['load0']} before, {meta['load1']} after (a shared machine: 2 cores, other work running); "
         f"{meta['total (s)'] / 60:.1f} min in all.", "",
         "### One state from Python, C backend (µs per call, median: krondyn / Pinocchio = ratio)", "",
         "| quantity | target | " + " | ".join(f"{n} (n = {results[n]['n']})" for n in names) + " |",
         "|---|---|" + "---|" * len(names)]
    for label, (a, b, target) in TARGETS.items():
        cells = []
        for n in names:
            s = results[n]["single"]
            if a in s:
                r = s[a] / s[b]
                cells.append(f"{s[a]:.2f} / {s[b]:.2f} = **{r:.2f}×** {'' if target is None else _status(r, target)}")
            else:
                cells.append("—")
        L.append(f"| {label} | {'—' if target is None else f'≤ {target}×'} | " + " | ".join(cells) + " |")
    L += ["", "### Where krondyn's time goes (one state, µs per call, median)", "",
          "| robot | front `_z` (q → z) | kernel `M(z)` | `M(q)` | kernel `MCg(z, v)` | `MCg(q, v)` "
          "| kernel `tau` | `tau` | kernel `qdd` | `qdd` | front `_pose` "
          "| kernel / Pinocchio: MCg, tau, qdd |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for n in names:
        s = results[n]["single"]
        ks = [s["kernel MCg(z, v)"] / s["pinocchio crba+C+g"], s["kernel tau(z, v, a)"] / s["pinocchio rnea"],
              s["kernel qdd(z, v, tau)"] / s["pinocchio aba"]]
        L.append(f"| {n} | {s['front _z (q -> z)']:.2f} | {s['kernel M(z)']:.2f} | {s['krondyn M']:.2f} | "
                 f"{s['kernel MCg(z, v)']:.2f} | {s['krondyn MCg']:.2f} | {s['kernel tau(z, v, a)']:.2f} | "
                 f"{s['krondyn tau']:.2f} | {s['kernel qdd(z, v, tau)']:.2f} | {s['krondyn qdd']:.2f} | "
                 f"{s['front _pose']:.2f} | " + ", ".join(f"{k:.2f}×" for k in ks) + " |")
    for n in names:
        s = results[n]["single"]
        if "fixed-base jacobian (1 foot)" in s:
            L += ["", f"{n}'s feet: the fixed-base model's `jacobian` of one foot {s['fixed-base jacobian (1 foot)']:.1f} µs, "
                  f"its `fk` of one foot {s['fixed-base fk (1 foot)']:.1f} µs, its `jacobians` of the 4 feet "
                  f"{s['fixed-base jacobians (4 feet)']:.1f} µs; the floating `jacobians` of the 4 feet "
                  f"{s['krondyn jacobians (4 feet)']:.1f} µs."]
    if "batch" in meta:
        b, jit, N = meta["batch"], meta.get("jit", {}), meta["N"]
        pm, pa = b["pinocchio loop crba+C+g"], b["pinocchio loop aba"]
        L += ["", f"### A batch of {N} Solo12 states (µs per state, median of {meta['batch_rounds']})", "",
              "| candidate | µs per state | Pinocchio loop | speed-up | target |", "|---|---|---|---|---|"]
        rows = [("krondyn C `MCg` (one call)", b["krondyn C MCg (one call)"], pm, "crba + C + g", 10),
                ("krondyn C `MCg` (one call, a model compiled with threads=1)", b["krondyn C MCg (one call, threads=1)"],
                 pm, "crba + C + g", 10),
                ("krondyn C `MCg`, batches of 100 (outputs stay in the cache)", b["krondyn C MCg, batches of 100"],
                 pm, "crba + C + g", 10),
                ("krondyn C `qdd` (one call)", b["krondyn C qdd (one call)"], pa, "aba", 10)]
        if "JAX MCg (jit, batched call)" in b:
            rows += [("JAX `MCg` (jit of the batched call)", b["JAX MCg (jit, batched call)"], pm, "crba + C + g", 2),
                     ("JAX `qdd` (jit of the batched call)", b["JAX qdd (jit, batched call)"], pa, "aba", 2)]
        for label, k, p, what, target in rows:
            L.append(f"| {label} | {k:.3f} | {p:.3f} ({what}) | **{p / k:.1f}×** | ≥ {target}× "
                     f"{'met' if p / k >= target else '**missed**'} |")
        touch = "write fresh arrays of MCg's output size"
        L += ["", f"The front's q → z of the whole batch: {b['front _z of the batch']:.3f} µs per state; writing fresh "
              f"arrays of MCg's output size ({8 * (2 * 18 * 18 + 18) * N / 1e6:.0f} MB) alone, in the same rounds: "
              f"{b[touch]:.3f} µs per state (samples "
              + ", ".join(f"{x:.2f}" for x in jit["samples (µs per state)"][touch]) + ")."]
        if "MCg" in jit:
            L += [f"JAX jit (trace + XLA compile + first run): MCg {jit['MCg']:.1f} s, qdd {jit['qdd']:.1f} s; "
                  f"JAX M against C M: {jit['max |M_jax - M_c| (first 50 states)']:.1e} at most."]
    for c in meta.get("cold", []):
        L += ["", f"Cold compile of {COLD} ({c['n']} joints, floating; a new process, an empty cache), backend "
              f"`{c['backend']}` (cache {c['cache']}): **{c['compile (s)']:.1f} s** wall (the process {c['compile: process CPU (s)']:.1f} s "
              f"of CPU, the C compilers {c['compile: compilers CPU (s)']:.1f} s of CPU on 2 cores)."]
    return "\n".join(L)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--rounds", type=int, default=None)
    ap.add_argument("--block", type=float, default=0.1)
    ap.add_argument("--batch", type=int, default=None)
    ap.add_argument("--batch-rounds", type=int, default=None)
    ap.add_argument("--robots", default=DEFAULT)
    ap.add_argument("--no-jax", action="store_true")
    ap.add_argument("--no-cold", action="store_true")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    start = time.perf_counter()
    rounds = args.rounds or (3 if args.quick else 7)
    N = args.batch or (10_000 if args.quick else 100_000)
    batch_rounds = args.batch_rounds or (2 if args.quick else 5)
    use_jax = not (args.no_jax or args.quick)
    meta = {"rounds": rounds, "block": args.block, "N": N, "batch_rounds": batch_rounds, "load0": load_average(),
            "machine": machine(), "feet": FEET, "gravity": G}
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name in args.robots.split(","):
            rel = ROBOTS[name]
            robot, pm = load(rel)
            print(f"{name}: {robot.n} joints (nq {robot.nq}, nv {robot.nv})", flush=True)
            r = {"n": robot.n, "nq": robot.nq, "nv": robot.nv, "file": rel}
            cache = tmp / f"cache-{name}"
            if name == COLD and not args.no_cold:
                meta["cold"] = []
                for backend in ("c", "numpy"):
                    print(f"  cold compile, {backend} ...", flush=True)
                    meta["cold"].append(cold_compile(rel, backend, cache if backend == "c" else tmp / "cache-np"))
            t0 = time.perf_counter()
            model = krondyn.compile(robot, "c", cache_dir=cache, quiet=True)
            r["compile in this process (s)"] = time.perf_counter() - t0
            model.tau_derivatives(*(x[0] for x in states(robot, 1, 3)))      # the derivative part, built here
            feet = FEET if all(f in [fr.name for fr in pm.frames] for f in FEET) and name == "solo12" else None
            print("  one state ...", flush=True)
            r["single"] = single_state(robot, pm, model, rounds, args.block, feet)
            if name == "solo12":
                jm = None
                if use_jax:
                    import jax
                    jax.config.update("jax_enable_x64", True)
                    jm = krondyn.compile(robot, "jax", cache_dir=cache, quiet=True)
                print(f"  batch of {N}{' (and JAX)' if jm is not None else ''} ...", flush=True)
                serial = krondyn.compile(robot, "c", cache_dir=cache, quiet=True, threads=1)
                meta["batch"], meta["jit"] = batch(robot, pm, model, N, batch_rounds, jm, serial)
            results[name] = r
    meta["load1"] = load_average()
    meta["total (s)"] = time.perf_counter() - start
    text = report(results, meta)
    print(text)
    if args.json:
        from krondyn.io.files import write_atomic
        write_atomic(args.json, json.dumps({"meta": meta, "results": results}, indent=1) + "\n")


if __name__ == "__main__":
    main()
