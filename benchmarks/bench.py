#!/usr/bin/env python3
"""krondyn's benchmarks, in one run, interleaved, on this machine.

1. One state from Python, PUMA 560 and Panda: krondyn M, C, g, tau (C and
   NumPy backends) against Pinocchio (crba, computeCoriolisMatrix,
   computeGeneralizedGravity, rnea, aba) and the Robotics Toolbox for Python
   (inertia, coriolis, gravload, rne).
2. Batches of 10^5 states: krondyn M, C, g against a Python loop over Pinocchio.
3. Derivation and compile times for n = 2..7 (the Panda's first n joints),
   numeric and with every inertial parameter symbolic, cold and warm cache
   (warm: a new process), and peak memory of the 7-DOF compile.
4. Operation counts of the generated PUMA 560 code, beside Armstrong, Khatib
   & Burdick (1986).
5. Task space and derivatives, Panda: tau_derivatives, qdd_derivatives,
   jacobian, fk, jacobian_dot_qd against Pinocchio (one state), a batch of
   tau_derivatives against a Python loop over computeRNEADerivatives, and the
   cold compile with derivatives (``--section derivatives`` runs only this).

Three more sections are scripts of their own, run through ``--section`` (options after
``--`` go to the script) or directly; their tables are pasted into docs/benchmarks.md below
the line bench.py keeps:

* ``--section backends`` (``bench_backends.py``): the JAX and CasADi backends against
  adam-robotics, one state and a vmap batch;
* ``--section threads`` (``bench_threads.py``): C batches on 1, 2, all threads, and where two
  threads start to pay;
* ``--section scaling`` (``bench_scaling.py``): random chains of n = 2 … 50 joints, cold
  compile, code size, operation count, one state against Pinocchio, fitted growth exponents,
  and the 200-link refusal.

``bench_ab.py OLD NEW`` (not a section) times two source trees of krondyn against each other,
interleaved, for a change that must not move a figure (docs/benchmarks.md, the backend-contract
refactor).

Candidates are timed in rounds; in each round every candidate runs once
(a block of calls of about --block seconds), so that load on the machine
hits all of them alike. Reported: the median over rounds. Ratios are
taken between medians of the same run.

Usage::

    python benchmarks/bench.py                 # about 5-8 minutes
    python benchmarks/bench.py --quick         # about 2 minutes, fewer rounds, 10^4 batch
    python benchmarks/bench.py --output docs/benchmarks.md

Pinocchio models are built from the same DH numbers and inertial data as
krondyn's (``tests/engines.py``); the toolbox uses its own models
(``models.DH.Puma560``, ``models.DH.Panda``), same structure, its numbers.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "tests"))   # engines.py: Pinocchio from DH numbers
sys.path.insert(0, str(ROOT))

import krondyn  # noqa: E402

warnings.simplefilter("ignore")

# Armstrong, Khatib & Burdick, "The explicit dynamic model and inertial
# parameters of the PUMA 560 arm", IEEE ICRA 1986, pp. 510-518: abstract and Table 1.
AKB = {"full explicit model": (739, 426, 1165), "abbreviated (1% significance)": (None, None, 305),
       "6-DOF recursive Newton-Euler (as cited there)": (None, None, 1560)}


# --------------------------------------------------------------------------- machine

def machine() -> dict:
    info = {"platform": platform.platform(), "python": sys.version.split()[0], "cores": os.cpu_count()}
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    info["cpu"] = line.split(":", 1)[1].strip()
                    break
        with open("/proc/meminfo") as fh:
            info["memory"] = f"{int(fh.readline().split()[1]) / 2**20:.1f} GiB"
    except OSError:
        info["cpu"] = platform.processor()
    from krondyn.codegen.c_backend import find_compiler
    comp = find_compiler()
    if comp:
        out = subprocess.run([comp.path, "--version"], capture_output=True, text=True).stdout.splitlines()
        info["compiler"] = f"{out[0] if out else comp.path} ({' '.join(comp.flags())})"
    versions = {"krondyn": krondyn.__version__, "numpy": np.__version__}
    for mod in ("symengine", "pinocchio", "roboticstoolbox"):
        try:
            versions[mod] = __import__(mod).__version__
        except Exception:                      # noqa: BLE001 - optional
            versions[mod] = "not installed"
    info["versions"] = versions
    return info


def load_average() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


# --------------------------------------------------------------------------- timing

def calibrate(fn, block: float) -> int:
    """Calls per block of about *block* seconds."""
    fn()
    k, t = 1, 0.0
    while True:
        t0 = time.perf_counter()
        for _ in range(k):
            fn()
        t = time.perf_counter() - t0
        if t >= block / 4 or k > 1 << 22:
            break
        k *= 4
    return max(1, int(k * block / max(t, 1e-9)))


def interleaved(cands: dict, rounds: int, block: float) -> dict:
    """name -> median µs per call over *rounds* interleaved rounds."""
    counts = {name: calibrate(fn, block) for name, fn in cands.items()}
    samples = {name: [] for name in cands}
    for _ in range(rounds):
        for name, fn in cands.items():
            k = counts[name]
            t0 = time.perf_counter()
            for _ in range(k):
                fn()
            samples[name].append((time.perf_counter() - t0) / k * 1e6)
    return {name: statistics.median(v) for name, v in samples.items()}


# --------------------------------------------------------------------------- models

def robots():
    return {name: krondyn.load(name) for name in ("puma560", "panda")}


def pinocchio_model(robot):
    import pinocchio as pin
    from engines import dh_numbers, pinocchio_from_dh
    model = pinocchio_from_dh(*dh_numbers(robot))
    return pin, model, model.createData()


def rtb_model(name):
    try:
        import roboticstoolbox as rtb
    except ImportError:
        return None
    return {"puma560": rtb.models.DH.Puma560, "panda": rtb.models.DH.Panda}[name]()


# --------------------------------------------------------------------------- 1. one state

def single_state(rob, rounds, block, cache_dir):
    out = {}
    for name, robot in rob.items():
        n = robot.n
        rng = np.random.default_rng(1)
        q, qd, qdd = (rng.uniform(-1, 1, n) for _ in range(3))
        kc = krondyn.compile(robot, "c", cache_dir=cache_dir, quiet=True)
        kn = krondyn.compile(robot, "numpy", cache_dir=cache_dir, quiet=True)
        pin, pm, pdata = pinocchio_model(robot)
        tau = kc.tau(q, qd, qdd)
        cands = {
            "krondyn-c M": lambda: kc.M(q),
            "krondyn-c C": lambda: kc.C(q, qd),
            "krondyn-c g": lambda: kc.g(q),
            "krondyn-c M+C+g": lambda: (kc.M(q), kc.C(q, qd), kc.g(q)),
            "krondyn-c MCg": lambda: kc.MCg(q, qd),
            "krondyn-c tau": lambda: kc.tau(q, qd, qdd),
            "krondyn-c qdd": lambda: kc.qdd(q, qd, tau),
            "pinocchio crba": lambda: pin.crba(pm, pdata, q),
            "pinocchio C": lambda: pin.computeCoriolisMatrix(pm, pdata, q, qd),
            "pinocchio g": lambda: pin.computeGeneralizedGravity(pm, pdata, q),
            "pinocchio crba+C+g": lambda: (pin.crba(pm, pdata, q), pin.computeCoriolisMatrix(pm, pdata, q, qd),
                                           pin.computeGeneralizedGravity(pm, pdata, q)),
            "pinocchio rnea": lambda: pin.rnea(pm, pdata, q, qd, qdd),
            "pinocchio aba": lambda: pin.aba(pm, pdata, q, qd, tau),
            "krondyn-numpy M": lambda: kn.M(q),
            "krondyn-numpy C": lambda: kn.C(q, qd),
            "krondyn-numpy g": lambda: kn.g(q),
            "krondyn-numpy MCg": lambda: kn.MCg(q, qd),
            "krondyn-numpy tau": lambda: kn.tau(q, qd, qdd),
        }
        R = rtb_model(name)
        if R is not None:
            cands.update({
                "rtb inertia": lambda: R.inertia(q),
                "rtb coriolis": lambda: R.coriolis(q, qd),
                "rtb gravload": lambda: R.gravload(q),
                "rtb rne": lambda: R.rne(q, qd, qdd),
            })
        print(f"  one state: {name} ({len(cands)} candidates, {rounds} rounds) ...", flush=True)
        res = interleaved(cands, rounds, block)
        if R is not None:
            res["rtb inertia+coriolis+gravload"] = res["rtb inertia"] + res["rtb coriolis"] + res["rtb gravload"]
        out[name] = res
    return out


# --------------------------------------------------------------------------- 2. batches

def batches(rob, N, rounds, cache_dir):
    out = {}
    for name, robot in rob.items():
        n = robot.n
        rng = np.random.default_rng(2)
        Q, QD, QDD = (rng.uniform(-1, 1, (N, n)) for _ in range(3))
        kc = krondyn.compile(robot, "c", cache_dir=cache_dir, quiet=True)
        kn = krondyn.compile(robot, "numpy", cache_dir=cache_dir, quiet=True)
        pin, pm, pdata = pinocchio_model(robot)
        Mo, Co, go = np.empty((N, n, n)), np.empty((N, n, n)), np.empty((N, n))

        def pin_loop():
            for i in range(N):
                qi, qdi = Q[i], QD[i]
                pin.crba(pm, pdata, qi)
                pin.computeCoriolisMatrix(pm, pdata, qi, qdi)
                pin.computeGeneralizedGravity(pm, pdata, qi)

        def pin_loop_store():
            for i in range(N):
                qi, qdi = Q[i], QD[i]
                Mo[i] = pin.crba(pm, pdata, qi)
                Co[i] = pin.computeCoriolisMatrix(pm, pdata, qi, qdi)
                go[i] = pin.computeGeneralizedGravity(pm, pdata, qi)

        def pin_rnea_loop():
            for i in range(N):
                pin.rnea(pm, pdata, Q[i], QD[i], QDD[i])

        cands = {
            "krondyn-c MCg (one call)": lambda: kc.MCg(Q, QD),
            "krondyn-c M, C, g (three calls)": lambda: (kc.M(Q), kc.C(Q, QD), kc.g(Q)),
            "krondyn-c tau": lambda: kc.tau(Q, QD, QDD),
            "krondyn-numpy MCg": lambda: kn.MCg(Q, QD),
            "pinocchio loop crba+C+g": pin_loop,
            "pinocchio loop crba+C+g, results stored": pin_loop_store,
            "pinocchio loop rnea": pin_rnea_loop,
        }
        print(f"  batch of {N}: {name} ({rounds} rounds) ...", flush=True)
        samples = {k: [] for k in cands}
        for _ in range(rounds):
            for k, fn in cands.items():
                t0 = time.perf_counter()
                fn()
                samples[k].append((time.perf_counter() - t0) / N * 1e6)
        out[name] = {k: statistics.median(v) for k, v in samples.items()}
    return out


# --------------------------------------------------------------------------- 3. derivation and compile

_CHILD = r"""
import json, resource, sys, time, warnings
from dataclasses import replace
warnings.simplefilter("ignore")
t_import = time.perf_counter()
import krondyn
t_import = time.perf_counter() - t_import
n, free, cache_dir = int(sys.argv[1]), (None if sys.argv[2] == "none" else sys.argv[2]), sys.argv[3]
panda = krondyn.load("panda")
robot = replace(panda, links=panda.links[:n], name=f"panda{n}")
t0 = time.perf_counter()
model = krondyn.compile(robot, "c", free=free, cache_dir=cache_dir, quiet=True)
seconds = time.perf_counter() - t0
import numpy as np
model.M(np.zeros(n))
manifest = json.load(open(model.info["path"] + "/manifest.json"))
# VmHWM: this process's peak resident set (ru_maxrss would include the parent's at fork)
hwm = None
try:
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            hwm = int(line.split()[1]) / 1024
except OSError:
    hwm = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"seconds": seconds, "import": t_import, "cache": model.info["cache"],
                  "generate": manifest.get("generate_seconds"), "cc": manifest.get("compile_seconds"),
                  "path": model.info["path"], "flags": manifest.get("flags"), "compiler": manifest.get("compiler"),
                  "rss_self_MB": hwm}))
"""


def compiler_memory(entry: dict) -> float | None:
    """Peak resident set (MB) of the largest compiler process of a build, measured by
    re-running each unit's compile under GNU time (None if it is not installed)."""
    import sysconfig
    gnu_time = "/usr/bin/time"
    if not os.path.exists(gnu_time) or not entry.get("flags"):
        return None
    path = Path(entry["path"])
    worst = 0.0
    for unit in sorted(path.glob("kd_*.c")):
        cmd = [entry["compiler"], *entry["flags"], "-std=gnu99", "-I", str(path)]
        if unit.name == "kd_module.c":
            cmd += ["-I", sysconfig.get_paths()["include"], "-I", np.get_include()]
        cmd += ["-c", str(unit), "-o", os.devnull]
        res = subprocess.run([gnu_time, "-f", "%M", *cmd], capture_output=True, text=True)
        try:
            worst = max(worst, int(res.stderr.strip().splitlines()[-1]) / 1024)
        except (ValueError, IndexError):
            return None
    return worst


def _child(n, free, cache_dir):
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-c", _CHILD, str(n), free or "none", str(cache_dir)],
                         capture_output=True, text=True, cwd=str(ROOT))
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        raise RuntimeError(res.stderr)
    out = json.loads(res.stdout.strip().splitlines()[-1])
    out["process"] = wall
    return out


def derivation_and_compile(max_n, cache_dir):
    from krondyn.codegen.prepare import prepare
    from krondyn.symbolic.dynamics import dynamics
    from krondyn.symbolic.kinematics import kinematics
    panda = krondyn.load("panda")
    rows = []
    for n in range(2, max_n + 1):
        robot = replace(panda, links=panda.links[:n], name=f"panda{n}")
        row = {"n": n}
        for label, free in (("numeric", None), ("inertial", "inertial")):
            work = prepare(robot, free).robot
            t0 = time.perf_counter()
            dyn = dynamics(kinematics(work))
            row[f"derive {label}"] = time.perf_counter() - t0
            row[f"symbols {label}"] = len(set().union(*(e.free_symbols for e in dyn.M)) - set(work.q))
            print(f"  n = {n}, {label}: derived in {row[f'derive {label}']:.3f} s; compiling cold ...", flush=True)
            root = Path(cache_dir) / f"n{n}-{label}"
            row[f"cold {label}"] = _child(n, free, root)
            row[f"warm {label}"] = _child(n, free, root)
            if n == max_n:
                row[f"cold {label}"]["rss_children_MB"] = compiler_memory(row[f"cold {label}"])
        rows.append(row)
    return rows


# --------------------------------------------------------------------------- 5. task space and derivatives

_DERIV_CHILD = r"""
import json, sys, time, warnings
warnings.simplefilter("ignore")
import numpy as np
t0 = time.perf_counter()
import krondyn
robot = krondyn.load("panda")
m = krondyn.compile(robot, "c", cache_dir=sys.argv[1], quiet=True)
t1 = time.perf_counter()
m.tau_derivatives(np.zeros(7), np.zeros(7), np.zeros(7))
t2 = time.perf_counter()
print(json.dumps({"compile": t1 - t0, "derivatives": t2 - t1, "total": t2 - t0}))
"""


def derivatives_bench(rounds, block, N, batch_rounds, cache_dir):
    """Panda, one state: krondyn's tau_derivatives, qdd_derivatives, jacobian, fk,
    jacobian_dot_qd against Pinocchio's computeRNEADerivatives, computeABADerivatives,
    computeFrameJacobian (LOCAL_WORLD_ALIGNED), framesForwardKinematics and
    forwardKinematics + getFrameClassicalAcceleration; a batch of N tau_derivatives
    against a Python loop over computeRNEADerivatives; cold compile with derivatives."""
    import pinocchio as pin
    from krondyn.chain import chain_numbers
    from krondyn.robot import substitute
    from krondyn.validate.pinocchio import build_model

    robot = krondyn.load("panda")
    n = robot.n
    chain = chain_numbers(robot)
    pm = build_model(chain)
    T = chain.links[-1].tip @ np.array([[float(x) for x in row] for row in substitute(robot).tool])
    fid = pm.addFrame(pin.Frame("tool", n, 0, pin.SE3(T[:3, :3].copy(), T[:3, 3].copy()), pin.FrameType.OP_FRAME))
    pdata = pm.createData()
    kc = krondyn.compile(robot, "c", cache_dir=cache_dir, quiet=True)
    kc.fk(np.zeros(n))                           # build the task-space and derivative module
    rng = np.random.default_rng(5)
    q, qd, qdd = (rng.uniform(-1, 1, n) for _ in range(3))
    tau = kc.tau(q, qd, qdd)
    LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    zero = np.zeros(n)

    def pin_jdot():
        pin.forwardKinematics(pm, pdata, q, qd, zero)
        pin.updateFramePlacement(pm, pdata, fid)
        return pin.getFrameClassicalAcceleration(pm, pdata, fid, LWA)
    cands = {
        "krondyn-c tau_derivatives": lambda: kc.tau_derivatives(q, qd, qdd),
        "pinocchio computeRNEADerivatives": lambda: pin.computeRNEADerivatives(pm, pdata, q, qd, qdd),
        "krondyn-c qdd_derivatives": lambda: kc.qdd_derivatives(q, qd, tau),
        "pinocchio computeABADerivatives": lambda: pin.computeABADerivatives(pm, pdata, q, qd, tau),
        "krondyn-c jacobian": lambda: kc.jacobian(q),
        "pinocchio computeFrameJacobian": lambda: pin.computeFrameJacobian(pm, pdata, q, fid, LWA),
        "krondyn-c fk": lambda: kc.fk(q),
        "pinocchio framesForwardKinematics": lambda: pin.framesForwardKinematics(pm, pdata, q),
        "krondyn-c jacobian_dot_qd": lambda: kc.jacobian_dot_qd(q, qd),
        "pinocchio classical acceleration": pin_jdot,
        "krondyn-c tau": lambda: kc.tau(q, qd, qdd),
        "krondyn-c linearize": lambda: kc.linearize(q, qd, tau),
    }
    print(f"  derivatives: panda ({len(cands)} candidates, {rounds} rounds) ...", flush=True)
    single = interleaved(cands, rounds, block)
    Q, QD, QDD = (rng.uniform(-1, 1, (N, n)) for _ in range(3))

    def loop():
        for k in range(N):
            pin.computeRNEADerivatives(pm, pdata, Q[k], QD[k], QDD[k])
    times = {"krondyn-c batch": [], "pinocchio loop": []}
    for _ in range(batch_rounds):
        t0 = time.perf_counter()
        kc.tau_derivatives(Q, QD, QDD)
        times["krondyn-c batch"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        loop()
        times["pinocchio loop"].append(time.perf_counter() - t0)
    batch = {k: statistics.median(v) for k, v in times.items()}
    print("  derivatives: cold compile with derivatives (new process, empty cache) ...", flush=True)
    root = Path(cache_dir).parent / "deriv-cold"
    res = subprocess.run([sys.executable, "-c", _DERIV_CHILD, str(root)], capture_output=True, text=True,
                         cwd=str(ROOT))
    if res.returncode != 0:
        raise RuntimeError(res.stderr)
    cold = json.loads(res.stdout.strip().splitlines()[-1])
    from krondyn.codegen.extras import extra_programs
    from krondyn.codegen.prepare import prepare
    ops = {}
    for name in ("puma560", "panda"):
        r = krondyn.load(name)
        progs = extra_programs(prepare(r, None))
        ops[name] = {k: progs[k].ops()["total"] for k in ("kin", "dtau", "fk", "fkd")}
    return {"single": single, "batch": batch, "N": N, "cold": cold, "ops": ops}


def derivatives_report(res) -> str:
    s, b = res["single"], res["batch"]
    rows = [("tau_derivatives", "krondyn-c tau_derivatives", "pinocchio computeRNEADerivatives"),
            ("qdd_derivatives", "krondyn-c qdd_derivatives", "pinocchio computeABADerivatives"),
            ("jacobian (tool)", "krondyn-c jacobian", "pinocchio computeFrameJacobian"),
            ("fk (all links)", "krondyn-c fk", "pinocchio framesForwardKinematics"),
            ("jacobian_dot_qd", "krondyn-c jacobian_dot_qd", "pinocchio classical acceleration")]
    L = ["<!-- derivatives -->", "## Task space and derivatives (Panda)", "",
         "One state from Python, interleaved rounds in one process, median µs per call (Pinocchio: the "
         "model built by `krondyn.validate.pinocchio` from the same numbers, with a tool frame; "
         "`pinocchio classical acceleration` = forwardKinematics(q, qd, 0) + updateFramePlacement + "
         "getFrameClassicalAcceleration).", "",
         "| quantity | krondyn C | Pinocchio | ratio | target |", "|---|---|---|---|---|"]
    for label, k, p in rows:
        target = "≤ 1.0× (aim 0.5×)" if label.startswith(("tau_", "qdd_", "jacobian (")) else "—"
        L.append(f"| {label} | {fmt(s[k])} | {fmt(s[p])} | {s[k] / s[p]:.2f}× | {target} |")
    L += ["", f"For scale: krondyn `tau` {fmt(s['krondyn-c tau'])} µs, `linearize` (A, B from "
          f"qdd_derivatives) {fmt(s['krondyn-c linearize'])} µs.", "",
          f"Batch of {res['N']:,} states: `tau_derivatives` {b['krondyn-c batch'] * 1e3:.1f} ms "
          f"({b['krondyn-c batch'] / res['N'] * 1e6:.3f} µs per state) against a Python loop over "
          f"`computeRNEADerivatives` {b['pinocchio loop'] * 1e3:.0f} ms: "
          f"**{b['pinocchio loop'] / b['krondyn-c batch']:.1f}×** (target ≥ 5×).", "",
          f"Cold compile of the Panda with derivatives (new process, empty cache): `compile` "
          f"{res['cold']['compile']:.1f} s (M, C, g, τ, q̈ only), then the first `tau_derivatives` call "
          f"builds the task-space and derivative module in {res['cold']['derivatives']:.1f} s; "
          f"{res['cold']['total']:.1f} s in all (target < 30 s).", "",
          "Operation counts of the generated programs (after CSE, values folded in):", "",
          "| robot | kin (shared) | dtau (∂τ/∂q, ∂τ/∂q̇) | fk | fkd (fk + ż, ȯ) |", "|---|---|---|---|---|"]
    for name, o in res["ops"].items():
        L.append(f"| {name} | {o['kin']} | {o['dtau']} | {o['fk']} | {o['fkd']} |")
    L += ["<!-- /derivatives -->", ""]
    return "\n".join(L)


# --------------------------------------------------------------------------- 4. operation counts

def op_counts(robot):
    from krondyn.codegen.closed_form import closed_form_programs
    from krondyn.codegen.prepare import prepare
    from krondyn.codegen.spatial import spatial_programs
    prepared = prepare(robot)
    sp = spatial_programs(prepared.robot, prepared.free)
    cf = closed_form_programs(prepared.robot, prepared.free)

    def total(progs, names):
        out = {"mul": 0, "add": 0, "div": 0, "fun": 0}
        for nm in names:
            for k, v in progs[nm].ops().items():
                if k in out:
                    out[k] += v
        out["total"] = sum(out.values())
        return out
    return {
        "spatial: M": total(sp, ["kin", "M"]),
        "spatial: C": total(sp, ["kin", "C"]),
        "spatial: g": total(sp, ["g"]),
        "spatial: M, C, g together": total(sp, ["kin", "M", "C", "gk"]),
        "spatial: tau (Newton-Euler)": total(sp, ["kin", "tau"]),
        "closed-form: M, dM/dq, g (CSE)": total(cf, ["kin"]),
        "closed-form: M, C, g together": total(cf, ["kin", "C"]),
    }


# --------------------------------------------------------------------------- report

def fmt(x, digits=3):
    if x is None:
        return "—"
    if x >= 100:
        return f"{x:.0f}"
    if x >= 10:
        return f"{x:.1f}"
    return f"{x:.{digits}g}" if x < 1 else f"{x:.2f}"


def report(mach, load0, load1, single, batch, comp, ops, args, elapsed) -> tuple[str, list]:
    L = ["# krondyn benchmarks", "",
         "Measured by `benchmarks/bench.py` in one run; every candidate timed in interleaved rounds "
         f"({args.rounds} rounds of ~{args.block:g} s blocks for single states, {args.batch_rounds} rounds for batches); "
         "figures are medians over rounds, ratios are between medians of this run. "
         "Re-run: `python benchmarks/bench.py` (options: `--quick`, `--rounds`, `--batch`, `--max-n`).", "",
         "## Machine", "",
         f"* CPU: {mach.get('cpu', '?')}, {mach['cores']} cores, {mach.get('memory', '?')} RAM",
         f"* {mach['platform']}, Python {mach['python']}",
         f"* compiler: {mach.get('compiler', 'none found')}",
         "* " + ", ".join(f"{k} {v}" for k, v in mach["versions"].items()),
         f"* load average (1, 5, 15 min) at the start: {load0}; at the end: {load1} "
         "(the machine is shared: absolute times vary, ratios of one run are what to compare)",
         f"* total benchmark time: {elapsed / 60:.1f} min", ""]
    targets = []

    # targets first
    pa = single.get("panda")
    if pa:
        r3 = pa["krondyn-c M+C+g"] / pa["pinocchio crba+C+g"]
        r1 = pa["krondyn-c MCg"] / pa["pinocchio crba+C+g"]
        targets.append(("Panda, one state, M + C + g from Python: ≤ Pinocchio's time (aim ½)",
                        f"{pa['krondyn-c M+C+g']:.2f} µs (M, C, g: three calls) vs {pa['pinocchio crba+C+g']:.2f} µs "
                        f"→ **{r3:.2f}×**; one `MCg` call {pa['krondyn-c MCg']:.2f} µs → **{r1:.2f}×**",
                        "met" + (", aim met" if r3 <= 0.5 else (" (aim met with MCg)" if r1 <= 0.5 else ", aim missed"))
                        if r3 <= 1 else "MISSED"))
    bp = batch.get("panda")
    if bp:
        rb = bp["pinocchio loop crba+C+g"] / bp["krondyn-c MCg (one call)"]
        rb3 = bp["pinocchio loop crba+C+g"] / bp["krondyn-c M, C, g (three calls)"]
        targets.append((f"Panda, batch of {args.batch} states, M, C, g: ≥ 5× the states/s of a Python loop over "
                        "Pinocchio (aim 10×)",
                        f"{bp['krondyn-c MCg (one call)']:.3f} µs/state (MCg) vs {bp['pinocchio loop crba+C+g']:.2f} "
                        f"µs/state → **{rb:.1f}×**; three batch calls M, C, g → **{rb3:.1f}×**",
                        ("met" + (", aim met" if rb >= 10 else ", aim missed")) if rb >= 5 else "MISSED"))
    row7 = next((r for r in comp if r["n"] == 7), None)
    if row7:
        d = row7["derive inertial"]
        targets.append(("7-DOF arm, all 70 inertial parameters symbolic: M, C, g derived < 5 s (aim 1 s)",
                        f"**{d:.2f} s** ({row7['symbols inertial']} symbols in M)",
                        ("met" + (", aim met" if d <= 1 else ", aim missed")) if d < 5 else "MISSED"))
        cold, warm = row7["cold numeric"], row7["warm numeric"]
        targets.append(("Panda compiled from a cold cache < 10 s",
                        f"**{cold['seconds']:.2f} s** (code generation {cold['generate']:.2f} s, C compiler "
                        f"{cold['cc']:.2f} s wall on {mach['cores']} cores)",
                        "met" if cold["seconds"] < 10 else "MISSED"))
        targets.append(("Panda from a warm cache, in a new process, < 0.2 s",
                        f"**{warm['seconds'] * 1e3:.0f} ms** in `krondyn.compile` (cache {warm['cache']}); the whole "
                        f"process {warm['process']:.2f} s, of which `import krondyn` {warm['import']:.2f} s",
                        "met" if warm["seconds"] < 0.2 and warm["cache"] == "hit" else "MISSED"))
        ci = row7["cold inertial"]
        cc_mb = max(cold.get("rss_children_MB") or 0, ci.get("rss_children_MB") or 0)
        py_mb = max(cold["rss_self_MB"], ci["rss_self_MB"])
        jobs = mach["cores"]
        mem = py_mb + jobs * cc_mb          # the Python process plus one compiler per core at once
        targets.append(("7-DOF compile < 1 GB resident",
                        f"**{mem:.0f} MB** at most: the Python process {cold['rss_self_MB']:.0f} MB "
                        f"({ci['rss_self_MB']:.0f} MB with 70 symbolic parameters) plus {jobs} compiler processes "
                        f"of at most {cc_mb:.0f} MB each",
                        "met" if mem < 1024 else "MISSED"))
    L += ["## Targets", "", "| target | measured | status |", "|---|---|---|"]
    L += [f"| {a} | {b} | {c} |" for a, b, c in targets]
    L += [""]

    L += ["## One state from Python (µs per call, median)", ""]
    for name, res in single.items():
        pin3 = res["pinocchio crba+C+g"]
        L += [f"### {name}", "", "| quantity | krondyn C | krondyn NumPy | Pinocchio | RTB | krondyn C / Pinocchio |",
              "|---|---|---|---|---|---|"]
        rows = [("M", "krondyn-c M", "krondyn-numpy M", "pinocchio crba", "rtb inertia"),
                ("C", "krondyn-c C", "krondyn-numpy C", "pinocchio C", "rtb coriolis"),
                ("g", "krondyn-c g", "krondyn-numpy g", "pinocchio g", "rtb gravload"),
                ("M + C + g (three calls)", "krondyn-c M+C+g", None, "pinocchio crba+C+g",
                 "rtb inertia+coriolis+gravload"),
                ("M, C, g in one call (`MCg`)", "krondyn-c MCg", "krondyn-numpy MCg", "pinocchio crba+C+g", None),
                ("τ (krondyn `tau` / `rnea` / `rne`)", "krondyn-c tau", "krondyn-numpy tau", "pinocchio rnea", "rtb rne"),
                ("q̈ (krondyn `qdd` / `aba`)", "krondyn-c qdd", None, "pinocchio aba", None)]
        for label, a, b, c, d in rows:
            va, vb, vc, vd = (res.get(x) if x else None for x in (a, b, c, d))
            ratio = f"{va / vc:.2f}" if va and vc else "—"
            L.append(f"| {label} | {fmt(va)} | {fmt(vb)} | {fmt(vc)} | {fmt(vd)} | {ratio} |")
        if res.get("rtb inertia+coriolis+gravload"):
            L.append("")
            L.append(f"RTB's M + C + g takes {res['rtb inertia+coriolis+gravload'] / res['krondyn-c M+C+g']:.0f}× "
                     f"krondyn's; Pinocchio's {pin3 / res['krondyn-c M+C+g']:.1f}×.")
        L.append("")

    L += [f"## Batches of {args.batch} states (µs per state, median of {args.batch_rounds})", "",
          "| robot | krondyn C `MCg` | krondyn C `M`, `C`, `g` | krondyn NumPy `MCg` | Pinocchio loop crba+C+g "
          "| same, results stored | ratio (loop / krondyn `MCg`) | krondyn C `tau` | Pinocchio loop rnea |",
          "|---|---|---|---|---|---|---|---|---|"]
    for name, res in batch.items():
        L.append(f"| {name} | {fmt(res['krondyn-c MCg (one call)'])} | {fmt(res['krondyn-c M, C, g (three calls)'])} "
                 f"| {fmt(res['krondyn-numpy MCg'])} | {fmt(res['pinocchio loop crba+C+g'])} "
                 f"| {fmt(res['pinocchio loop crba+C+g, results stored'])} "
                 f"| **{res['pinocchio loop crba+C+g'] / res['krondyn-c MCg (one call)']:.1f}×** "
                 f"| {fmt(res['krondyn-c tau'])} | {fmt(res['pinocchio loop rnea'])} |")
    L.append("")
    L += ["The ratio uses the faster Pinocchio loop (results not copied out), so it is conservative. "
          "krondyn's batch runs in one thread (the GIL is released, so a caller may use more).", ""]

    L += ["## Derivation and compile times, the Panda's first n joints", "",
          "Derivation: `dynamics(kinematics(robot))` (M, ∂M/∂q, C by (52), the comparison C's, g), "
          "numeric values folded in, or with the 10 inertial parameters of every link symbolic. "
          "Compile: `krondyn.compile(robot, 'c')` in a new process, cold (empty cache) and warm (same cache).", "",
          "| n | derive numeric (s) | derive, 10n inertial symbols (s) | compile cold (s) | compile cold, symbolic inertial (s) "
          "| warm (ms) | warm, symbolic inertial (ms) | process, warm (s) | peak RSS of the compiling Python process (MB) |",
          "|---|---|---|---|---|---|---|---|---|"]
    for r in comp:
        L.append(f"| {r['n']} | {r['derive numeric']:.3f} | {r['derive inertial']:.3f} "
                 f"| {r['cold numeric']['seconds']:.2f} | {r['cold inertial']['seconds']:.2f} "
                 f"| {r['warm numeric']['seconds'] * 1e3:.0f} | {r['warm inertial']['seconds'] * 1e3:.0f} "
                 f"| {r['warm numeric']['process']:.2f} "
                 f"| {r['cold numeric']['rss_self_MB']:.0f} |")
    L.append("")
    L += ["## Operation count of the generated PUMA 560 code (after CSE)", "",
          "krondyn: the kernels as generated for `puma560` (Corke's parameters, motor inertia and friction "
          "included, every value folded in); add counts subtractions, `fun` counts sin, cos, sqrt. "
          "Armstrong, Khatib & Burdick (1986) as reported in their paper (their measured parameter set).", "",
          "| code | multiplications | additions | divisions | functions | total |", "|---|---|---|---|---|---|"]
    for label, o in ops.items():
        L.append(f"| krondyn {label} | {o['mul']} | {o['add']} | {o['div']} | {o['fun']} | {o['total']} |")
    for label, (m_, a_, t_) in AKB.items():
        L.append(f"| AKB 1986: {label} | {m_ if m_ is not None else '—'} | {a_ if a_ is not None else '—'} | — | — | {t_} |")
    L.append("")
    return "\n".join(L), targets


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer rounds, batch of 10^4, n up to 7 still")
    ap.add_argument("--rounds", type=int, default=None, help="interleaved rounds for single states (default 9)")
    ap.add_argument("--block", type=float, default=None, help="seconds per candidate per round (default 0.05)")
    ap.add_argument("--batch", type=int, default=None, help="states per batch (default 100000)")
    ap.add_argument("--batch-rounds", type=int, default=None, help="rounds for batches (default 3)")
    ap.add_argument("--max-n", type=int, default=7, help="largest n for derivation/compile times (2..7)")
    ap.add_argument("--output", default=str(ROOT / "docs" / "benchmarks.md"), help="markdown report to write")
    ap.add_argument("--section", choices=["all", "derivatives", *SCRIPTS], default="all",
                    help="derivatives: run only section 5 and replace it in --output; "
                         "backends, threads, scaling: run that script (its options after --)")
    ap.add_argument("--notes", default=str(HERE / "notes.md"),
                    help="markdown appended to the report (analysis of the figures), if the file exists")
    argv = list(sys.argv[1:] if argv is None else argv)
    rest = argv[argv.index("--") + 1:] if "--" in argv else []
    args = ap.parse_args(argv[:argv.index("--")] if "--" in argv else argv)
    if args.section in SCRIPTS:
        import importlib
        sys.path.insert(0, str(HERE))
        return importlib.import_module(SCRIPTS[args.section]).main(rest)
    args.rounds = args.rounds or (5 if args.quick else 9)
    args.block = args.block or (0.03 if args.quick else 0.05)
    args.batch = args.batch or (10_000 if args.quick else 100_000)
    args.batch_rounds = args.batch_rounds or (2 if args.quick else 3)
    t_start = time.perf_counter()
    load0 = load_average()
    mach = machine()
    print(f"krondyn benchmarks on {mach.get('cpu')} ({mach['cores']} cores); load {load0}", flush=True)
    if args.section == "derivatives":
        with tempfile.TemporaryDirectory(prefix="krondyn-bench-") as tmp:
            res = derivatives_bench(args.rounds, args.block, args.batch, args.batch_rounds, Path(tmp) / "cache")
        section = derivatives_report(res).replace(
            "<!-- /derivatives -->", f"\nLoad average {load0} before, {load_average()} after.\n<!-- /derivatives -->")
        out = Path(args.output)
        text = out.read_text() if out.exists() else ""
        a, b = text.find("<!-- derivatives -->"), text.find("<!-- /derivatives -->")
        if a >= 0 and b >= 0:
            end = text.find("\n", text.find("\n", b) + 1)
            text = text[:a] + section + text[end + 1 if end >= 0 else len(text):]
        else:
            text = text.rstrip("\n") + "\n\n" + section
        out.write_text(text)
        print(section)
        return 0
    rob = robots()
    with tempfile.TemporaryDirectory(prefix="krondyn-bench-") as tmp:
        cache_dir = Path(tmp) / "cache"
        print("1. one state", flush=True)
        single = single_state(rob, args.rounds, args.block, cache_dir)
        print("2. batches", flush=True)
        batch = batches(rob, args.batch, args.batch_rounds, cache_dir)
        print("3. derivation and compile", flush=True)
        comp = derivation_and_compile(args.max_n, Path(tmp) / "compile")
        print("5. task space and derivatives", flush=True)
        deriv = derivatives_bench(args.rounds, args.block, args.batch, args.batch_rounds, cache_dir)
    print("4. operation counts", flush=True)
    ops = op_counts(rob["puma560"])
    load1 = load_average()
    text, targets = report(mach, load0, load1, single, batch, comp, ops, args, time.perf_counter() - t_start)
    text += "\n" + derivatives_report(deriv)
    notes = Path(args.notes)
    if notes.exists():
        text += "\n" + notes.read_text()
    # the sections other scripts measure (bench_backends, bench_threads, bench_scaling) are kept
    out = Path(args.output)
    old = out.read_text() if out.exists() else ""
    if KEEP in old:
        text = text.rstrip("\n") + "\n\n" + old[old.index(KEEP):]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    print()
    for a, b, c in targets:
        print(f"[{c}] {a}\n        {b.replace('**', '')}")
    print(f"\nwritten: {args.output}")
    raw = HERE / "results.json"
    raw.write_text(json.dumps({"machine": mach, "load": [load0, load1], "single": single, "batch": batch,
                               "compile": comp, "ops": ops}, indent=1, default=str))
    return 0


#: the sections that are scripts of their own
SCRIPTS = {"backends": "bench_backends", "threads": "bench_threads", "scaling": "bench_scaling"}

#: docs/benchmarks.md from this line on is written by hand from the other scripts' output
KEEP = "<!-- other benchmarks: kept by bench.py -->"


if __name__ == "__main__":
    sys.exit(main())
