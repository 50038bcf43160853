"""One-state timings of the C backend with and without -mprefer-vector-width=256 (median of 7).

Run: ``python benchmarks/bench_vector_width.py`` (builds the Panda and TALOS twice, about a minute).
"""
import sys, time, statistics, warnings, numpy as np, krondyn
import krondyn.codegen.c_backend as cb
from importlib.metadata import distribution
orig = cb.Compiler.flags
def wide(self):
    return [f for f in orig(self) if f != "-mprefer-vector-width=256"]
d = distribution("example-robot-data")
talos = next(d.locate_file(f) for f in d.files if str(f).endswith("talos_data/robots/talos_reduced.urdf"))
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    robots = {"panda": krondyn.load("panda"), "talos": krondyn.load(talos, massless_ok=True)}
models = {}
for label, fl in (("256", orig), ("512", wide)):
    cb.Compiler.flags = fl
    for name, r in robots.items():
        models[(label, name)] = krondyn.compile(r, "c", quiet=True, cache=False)
cb.Compiler.flags = orig
def t(f, rep=20000):
    t0 = time.perf_counter()
    for _ in range(rep): f()
    return (time.perf_counter() - t0) / rep * 1e6
res = {k: {"M": [], "MCg": [], "tau": []} for k in models}
for _ in range(7):
    for k, m in models.items():
        n = m.n; q = np.linspace(-0.5, 0.5, n); qd = np.linspace(0.3, -0.2, n)
        res[k]["M"].append(t(lambda: m.M(q))); res[k]["MCg"].append(t(lambda: m.MCg(q, qd))); res[k]["tau"].append(t(lambda: m.tau(q, qd, qd)))
for k, v in res.items():
    print(k, {m: round(statistics.median(x), 3) for m, x in v.items()})
