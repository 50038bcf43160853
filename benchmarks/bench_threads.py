#!/usr/bin/env python3
"""Batches of the C backend on threads: states/s of the Panda with threads=1, 2, None.

* a batch of 10^5 Panda states, ``MCg``, ``M``, ``g``, ``tau``, ``qdd``: states/s for
  threads = 1, 2 and None (every processor), interleaved, best of the rounds;
* small batches (N = 8 … 4096) with ``g`` (the cheapest kernel) and ``MCg``, threads=1
  against threads=2, to show where the threshold (KD_MIN_WORK output doubles per thread)
  lies;
* one state ``MCg``: the model compiled with the default threads against threads=1 (the
  option must cost nothing on a single state).

Usage::

    python benchmarks/bench_threads.py [--rounds 15]
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import krondyn  # noqa: E402
from bench import load_average  # noqa: E402


def best(fns: dict, rounds: int, repeat: int = 1) -> dict:
    """name -> least seconds per call over interleaved rounds."""
    out = {k: float("inf") for k in fns}
    for _ in range(rounds):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            for _ in range(repeat):
                fn()
            out[k] = min(out[k], (time.perf_counter() - t0) / repeat)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--N", type=int, default=100_000)
    args = ap.parse_args(argv)
    print(f"cores: {os.cpu_count()}, affinity: {len(os.sched_getaffinity(0))}, load before: {load_average()}")
    robot = krondyn.load("panda")
    model = krondyn.compile(robot, quiet=True)
    one = krondyn.compile(robot, quiet=True, threads=1)
    rng = np.random.default_rng(0)
    N = args.N
    Q, QD, QDD = (rng.uniform(-1, 1, (N, 7)) for _ in range(3))
    TAU = model.tau(Q, QD, QDD)
    calls = {"MCg": (Q, QD), "M": (Q,), "g": (Q,), "tau": (Q, QD, QDD), "qdd": (Q, QD, TAU)}
    print(f"\nbatch of {N} Panda states, million states/s (best of {args.rounds} interleaved rounds)")
    print("| method | threads=1 | threads=2 | threads=None | 2 / 1 |")
    print("|---|---|---|---|---|")
    for name, a in calls.items():
        fn = getattr(model, name)
        t = best({t: (lambda t=t: fn(*a, threads=t)) for t in (1, 2, None)}, args.rounds)
        print(f"| {name} | {N / t[1] / 1e6:.2f} | {N / t[2] / 1e6:.2f} | {N / t[None] / 1e6:.2f} | {t[1] / t[2]:.2f} |")
    print(f"\nsmall batches (KD_MIN_WORK = {sys.modules[type(model._kernel).__module__].min_work} output doubles "
          "per thread): µs per call, threads=1 / threads=2 (forced past the threshold only where it allows)")
    print("| N | g t=1 | g t=2 | MCg t=1 | MCg t=2 |")
    print("|---|---|---|---|---|")
    for n_small in (8, 32, 128, 512, 2048, 8192):
        q, qd = Q[:n_small].copy(), QD[:n_small].copy()
        t = best({"g1": lambda: model.g(q, threads=1), "g2": lambda: model.g(q, threads=2),
                  "m1": lambda: model.MCg(q, qd, threads=1), "m2": lambda: model.MCg(q, qd, threads=2)},
                 args.rounds, repeat=20)
        print(f"| {n_small} | {t['g1'] * 1e6:.1f} | {t['g2'] * 1e6:.1f} | {t['m1'] * 1e6:.1f} | {t['m2'] * 1e6:.1f} |")
    q, qd = Q[0].copy(), QD[0].copy()
    fa, fb = model.MCg, one.MCg
    t = best({"default": lambda: fa(q, qd), "threads=1": lambda: fb(q, qd)}, args.rounds, repeat=20000)
    print(f"\none state MCg: default model {t['default'] * 1e6:.3f} µs, threads=1 model {t['threads=1'] * 1e6:.3f} µs")
    print(f"load after: {load_average()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
