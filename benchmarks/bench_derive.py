"""``krondyn derive`` of a big model: wall time and output size per format.

Runs the command line as a user does (a fresh ``python -m krondyn`` process each
time, so imports and the derivation count), stdout to a file:

* ``derive ROBOT --format text|latex|json`` (the default: the compact form above
  ``COMPACT_ABOVE_CHARS``), and ``--format latex --standalone``;
* optionally ``pdflatex`` on the standalone document (``--pdflatex``);
* optionally the full form of a smaller robot (``--full ROBOT``, ``--no-cse``).

Each command runs ``--repeat`` times; the table shows the minimum and the
median wall time, the least CPU time (user + system of the child: what the
command costs when the machine is shared) and the size of the output.

Run: ``python benchmarks/bench_derive.py [--robot panda] [--repeat 3] [--pdflatex]
[--full puma560] [--json benchmarks/results_derive.json]``.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def timed(argv, out: Path, cwd=None) -> tuple[float, float]:
    """(wall time, CPU time of the child: user + system) of one run, stdout to *out*."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    with open(out, "w") as f:
        proc = subprocess.run(argv, stdout=f, stderr=subprocess.PIPE, text=True, cwd=cwd)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed: {proc.stderr.strip()}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robot", default="panda")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--pdflatex", action="store_true", help="also compile the standalone LaTeX")
    ap.add_argument("--full", metavar="ROBOT", help="also time --no-cse (the full form) for this robot")
    ap.add_argument("--json", metavar="FILE")
    args = ap.parse_args()
    py = [sys.executable, "-m", "krondyn", "derive"]
    cases = [(f"{args.robot} --format {f}", [args.robot, "--quiet", "--format", f]) for f in ("text", "latex", "json")]
    cases.append((f"{args.robot} --format latex --standalone",
                  [args.robot, "--quiet", "--format", "latex", "--standalone"]))
    if args.full:
        cases += [(f"{args.full} --no-cse --format {f}", [args.full, "--quiet", "--no-cse", "--format", f])
                  for f in ("text", "latex")]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, argv in cases:
            out = Path(tmp) / "out.txt"
            runs = [timed(py + argv, out) for _ in range(args.repeat)]
            walls, cpus = [w for w, _ in runs], [c for _, c in runs]
            rows.append({"command": f"krondyn derive {label}", "min_s": min(walls),
                         "median_s": statistics.median(walls), "cpu_s": min(cpus), "bytes": out.stat().st_size})
            print(f"{rows[-1]['command']:<55} {min(walls):6.2f} s (median {statistics.median(walls):6.2f} s, "
                  f"CPU {min(cpus):5.2f} s)  {out.stat().st_size / 1e6:8.3f} MB", flush=True)
            if args.pdflatex and "--standalone" in argv:
                pdflatex = shutil.which("pdflatex")
                if pdflatex is None:
                    print("pdflatex: not installed (Debian: texlive-latex-base)")
                    continue
                tex = Path(tmp) / "model.tex"
                shutil.copy(out, tex)
                t = time.perf_counter()
                proc = subprocess.run([pdflatex, "-no-shell-escape", "-interaction=nonstopmode", "-halt-on-error",
                                       tex.name], cwd=tmp, capture_output=True, text=True)
                wall = time.perf_counter() - t
                log = (Path(tmp) / "model.log").read_text(errors="replace")
                pages = next((line.split("(")[1].split()[0] for line in log.splitlines()
                              if line.startswith("Output written")), "?")
                rows.append({"command": "pdflatex (the standalone document)", "min_s": wall, "median_s": wall,
                             "bytes": (Path(tmp) / "model.pdf").stat().st_size if proc.returncode == 0 else 0,
                             "pages": pages, "overfull": log.count("Overfull \\hbox"),
                             "returncode": proc.returncode})
                print(f"{'pdflatex (the standalone document)':<55} {wall:6.2f} s  rc {proc.returncode}, "
                      f"{pages} pages, {rows[-1]['overfull']} overfull lines", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps({"robot": args.robot, "cpus": os.cpu_count(),
                                               "load": os.getloadavg()[0], "rows": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()
