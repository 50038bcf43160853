#!/usr/bin/env python3
"""Two source trees of krondyn timed against each other on a loaded machine.

Usage::

    python benchmarks/bench_ab.py OLD_TREE NEW_TREE [--rounds 6] [--robots puma560,panda]

Each round runs one child process per tree (alternating which goes first); a child imports
krondyn from its tree, compiles the C and NumPy models (own cache per tree) and times one
state and a batch of 1000 states beside Pinocchio built from the same numbers in the same
process. Reported per call: the minimum over rounds (the least disturbed by other load; each
round's figure is already the best of five blocks) of each tree's time, of that time divided by Pinocchio's
time for the same quantity in that child (crba + computeCoriolisMatrix +
computeGeneralizedGravity for MCg, rnea for tau, aba for qdd, computeRNEADerivatives for
tau_derivatives), and NEW / OLD of those ratios — load on the machine hits both the krondyn
call and its Pinocchio reference alike, so the ratio of ratios is what a refactor moved.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

CHILD = r"""
import json, sys, time, warnings
sys.path.insert(0, sys.argv[1] + "/tests")
import numpy as np, krondyn, pinocchio as pin
from engines import dh_numbers, pinocchio_from_dh
warnings.simplefilter("ignore")
out = {}
for name in sys.argv[2].split(","):
    robot = krondyn.load(name)
    kc = krondyn.compile(robot, "c", quiet=True)
    kn = krondyn.compile(robot, "numpy", quiet=True)
    conv, rows, kinds, inertials, gravity, arm = dh_numbers(robot)
    pm = pinocchio_from_dh(conv, rows, kinds, inertials, gravity, arm)
    pd = pm.createData()
    n = robot.n
    rng = np.random.default_rng(1)
    q, qd, qdd = (rng.uniform(-1, 1, n) for _ in range(3))
    Q, QD, QDD = (rng.uniform(-1, 1, (1000, n)) for _ in range(3))
    tau = kc.tau(q, qd, qdd)
    kc.tau_derivatives(q, qd, qdd); kn.tau_derivatives(q, qd, qdd)
    cands = {
        "c MCg": lambda: kc.MCg(q, qd), "c M": lambda: kc.M(q), "c tau": lambda: kc.tau(q, qd, qdd),
        "c qdd": lambda: kc.qdd(q, qd, tau), "c tau_derivatives": lambda: kc.tau_derivatives(q, qd, qdd),
        "c jacobian": lambda: kc.jacobian(q),
        "c batch MCg": lambda: kc.MCg(Q, QD, threads=1), "c batch tau": lambda: kc.tau(Q, QD, QDD, threads=1),
        "numpy MCg": lambda: kn.MCg(q, qd), "numpy tau": lambda: kn.tau(q, qd, qdd),
        "numpy batch tau": lambda: kn.tau(Q, QD, QDD),
        "pin crba+C+g": lambda: (pin.crba(pm, pd, q), pin.computeCoriolisMatrix(pm, pd, q, qd),
                                 pin.computeGeneralizedGravity(pm, pd, q)),
        "pin crba": lambda: pin.crba(pm, pd, q), "pin rnea": lambda: pin.rnea(pm, pd, q, qd, qdd),
        "pin aba": lambda: pin.aba(pm, pd, q, qd, tau),
        "pin rnea derivatives": lambda: pin.computeRNEADerivatives(pm, pd, q, qd, qdd),
        "pin jacobian": lambda: pin.computeJointJacobians(pm, pd, q),
    }
    res = {}
    for key, fn in cands.items():
        fn()
        k, t = 1, 0.0
        while t < 0.02:
            k *= 2
            t0 = time.perf_counter()
            for _ in range(k):
                fn()
            t = time.perf_counter() - t0
        times = []
        for _ in range(5):
            t0 = time.perf_counter()
            for _ in range(k):
                fn()
            times.append((time.perf_counter() - t0) / k)
        res[key] = min(times)
    out[name] = res
print(json.dumps(out))
"""

REF = {"c MCg": "pin crba+C+g", "c M": "pin crba", "c tau": "pin rnea", "c qdd": "pin aba",
       "c tau_derivatives": "pin rnea derivatives", "c jacobian": "pin jacobian",
       "c batch MCg": "pin crba+C+g", "c batch tau": "pin rnea", "numpy MCg": "pin crba+C+g",
       "numpy tau": "pin rnea", "numpy batch tau": "pin rnea"}


def run(tree: str, robots: str) -> dict:
    env = dict(os.environ, PYTHONPATH=tree, KRONDYN_CACHE_DIR=f"/tmp/kdcache-ab-{abs(hash(tree)) % 10**6}")
    proc = subprocess.run([sys.executable, "-c", CHILD, tree, robots], capture_output=True, text=True, env=env)
    if proc.returncode:
        raise SystemExit(proc.stderr[-3000:])
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--robots", default="puma560,panda")
    args = ap.parse_args(argv)
    ratios = {"old": [], "new": []}
    for r in range(args.rounds):
        order = ("old", "new") if r % 2 == 0 else ("new", "old")
        for which in order:
            ratios[which].append(run(getattr(args, which), args.robots))
        print(f"round {r + 1}/{args.rounds}", file=sys.stderr, flush=True)
    print("| robot | call | old µs | new µs | old / Pinocchio | new / Pinocchio | new / old |")
    print("|---|---|---|---|---|---|---|")
    for robot in args.robots.split(","):
        for key, ref in REF.items():
            def med(which, f):
                return min(f(res[robot]) for res in ratios[which])
            t_old, t_new = med("old", lambda d: d[key]), med("new", lambda d: d[key])
            r_old, r_new = med("old", lambda d: d[key] / d[ref]), med("new", lambda d: d[key] / d[ref])
            print(f"| {robot} | {key} | {t_old * 1e6:.2f} | {t_new * 1e6:.2f} | {r_old:.3f} | {r_new:.3f} "
                  f"| {r_new / r_old:.3f} |")


if __name__ == "__main__":
    main()
