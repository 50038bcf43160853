"""The symbolic model through the public API: ``krondyn.derive(r)``, then ``m.M``, ``m.C``
(and ``m.g``), for the Panda's 7 joints with all 70 inertial parameters symbolic.

Run: ``python benchmarks/derive_api.py [--rounds N]``; prints one JSON line and a
Markdown row for docs/benchmarks.md. Each round runs in a fresh process (SymPy's and
SymEngine's caches start empty), best and median of the rounds reported.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

_CHILD = r"""
import json, time, warnings
t_import = time.perf_counter()
import krondyn
from krondyn.codegen.prepare import prepare
t_import = time.perf_counter() - t_import
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    panda = krondyn.load("panda")
robot = prepare(panda, "inertial").robot            # 70 inertial symbols, lengths folded in
out = {"n": robot.n, "symbols": len(robot.symbols)}
t0 = time.perf_counter()
m = krondyn.derive(robot)
out["derive"] = time.perf_counter() - t0
t1 = time.perf_counter()
M = m.M
out["M"] = time.perf_counter() - t1
t1 = time.perf_counter()
C = m.C
out["C"] = time.perf_counter() - t1
t1 = time.perf_counter()
g = m.g
out["g"] = time.perf_counter() - t1
out["derive + M + C"] = out["derive"] + out["M"] + out["C"]
t1 = time.perf_counter()
import sympy
out["import sympy"] = time.perf_counter() - t1
t1 = time.perf_counter()
e = M[0, 0]                       # first touch of an entry: converted to SymPy here
out["M[0, 0] to SymPy"] = time.perf_counter() - t1
t1 = time.perf_counter()
e = C[1, 2]
out["C[1, 2] to SymPy"] = time.perf_counter() - t1
t1 = time.perf_counter()
full = M.as_sympy()
out["all of M to SymPy"] = time.perf_counter() - t1
t1 = time.perf_counter()
full = C.as_sympy()
out["all of C to SymPy"] = time.perf_counter() - t1
out["import"] = t_import
print(json.dumps(out))
"""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args(argv)
    runs = []
    for _ in range(args.rounds):
        res = subprocess.run([sys.executable, "-c", _CHILD], capture_output=True, text=True, cwd=str(ROOT),
                             check=True)
        runs.append(json.loads(res.stdout.strip().splitlines()[-1]))
    keys = [k for k in runs[0] if k not in ("n", "symbols")]
    summary = {"n": runs[0]["n"], "symbols": runs[0]["symbols"], "rounds": args.rounds,
               "median": {k: statistics.median(r[k] for r in runs) for k in keys},
               "best": {k: min(r[k] for r in runs) for k in keys}}
    print(json.dumps(summary, indent=1))
    med = summary["median"]
    print(f"| {summary['n']} | {summary['symbols']} | {med['derive']:.3f} | {med['M']:.4f} | {med['C']:.4f} "
          f"| **{med['derive + M + C']:.3f}** | {med['M[0, 0] to SymPy']:.3f} | {med['C[1, 2] to SymPy']:.3f} "
          f"| {med['all of M to SymPy']:.2f} | {med['all of C to SymPy']:.2f} |")


if __name__ == "__main__":
    main()
