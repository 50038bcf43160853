"""``krondyn export``: standalone C (compiled with -std=c99 -Wall -Wextra
-Werror and driven from a small C program), Python (imported), Octave and
Julia (run when the tool is installed, else checked for structure), each
compared with krondyn's compiled model."""
import importlib.util
import os
import re
import shutil
import subprocess
import warnings

import numpy as np
import pytest

import krondyn
from engines import assert_close, random_states
from krondyn.codegen.export import export
from krondyn.codegen.prepare import description_hash


def _load(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        return krondyn.load(name)


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("export-cache")


CASES = [("puma560", None), ("paper-3link", "inertial"), ("stanford", None)]


def _reference(name, free, cache_dir):
    robot = _load(name)
    return robot, krondyn.compile(robot, "numpy", free=free, cache_dir=cache_dir, quiet=True)


def _states(n, count=4):
    return list(random_states(n, count, seed=13))


def _check(values, model, params, what):
    """values: list over states of dicts M, C, g, tau (flat arrays)."""
    n = model.n
    for (q, qd, qdd), got in zip(_states(n), values):
        kw = {} if params is None else {"params": params}
        assert_close(np.reshape(got["M"], (n, n)), model.M(q, **kw), rtol=1e-12, what=f"{what} M")
        assert_close(np.reshape(got["C"], (n, n)), model.C(q, qd, **kw), rtol=1e-12, what=f"{what} C", floor=1.0)
        assert_close(got["g"], model.g(q, **kw), rtol=1e-12, what=f"{what} g", floor=1.0)
        assert_close(got["tau"], model.tau(q, qd, qdd, **kw), rtol=1e-12, what=f"{what} tau", floor=1.0)


def _params(model, free):
    if free is None:
        return None
    p = model.params.copy()
    return p * (1 + 0.1 * np.sin(np.arange(p.size)))       # not the defaults: the argument is used


@pytest.mark.parametrize("name,free", CASES)
def test_c_export_compiles_strictly_and_matches(tmp_path, cache_dir, name, free):
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        pytest.skip("no C compiler")
    robot, model = _reference(name, free, cache_dir)
    files = export(robot, "c", tmp_path, free=free, quiet=True)
    ident = re.sub(r"[^a-z0-9_]", "_", name.lower())
    assert {f.name for f in files} == {f"{ident}.h", f"{ident}.c"}
    header = (tmp_path / f"{ident}.h").read_text()
    assert description_hash(robot) in header and "row-major" in header
    # the math library: both files say how to link, and the driver below links the same way
    assert "link the program with -lm" in header and "-lm" in (tmp_path / f"{ident}.c").read_text()
    for i in range(1, robot.n + 1):
        assert f"q{i}: " in header
    subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c", f"{ident}.c", "-o", "x.o"],
                   cwd=tmp_path, check=True, capture_output=True)
    n = robot.n
    P = ", p" if free else ""
    m = len(model.free)
    driver = f"""
#include <stdio.h>
#include "{ident}.h"
int main(void) {{
    double q[{n}], qd[{n}], qdd[{n}], p[{max(m, 1)}], M[{n * n}], C[{n * n}], g[{n}], tau[{n}];
    int i;
    for (i = 0; i < {m}; i++) if (scanf("%lf", &p[i]) != 1) return 1;
    (void)p;
    while (1) {{
        for (i = 0; i < {n}; i++) if (scanf("%lf", &q[i]) != 1) return 0;
        for (i = 0; i < {n}; i++) if (scanf("%lf", &qd[i]) != 1) return 1;
        for (i = 0; i < {n}; i++) if (scanf("%lf", &qdd[i]) != 1) return 1;
        {ident}_M(q{P}, M); {ident}_C(q, qd{P}, C); {ident}_g(q{P}, g); {ident}_tau(q, qd, qdd{P}, tau);
        for (i = 0; i < {n * n}; i++) printf("%.17g ", M[i]);
        for (i = 0; i < {n * n}; i++) printf("%.17g ", C[i]);
        for (i = 0; i < {n}; i++) printf("%.17g ", g[i]);
        for (i = 0; i < {n}; i++) printf("%.17g ", tau[i]);
        printf("\\n");
    }}
}}
"""
    (tmp_path / "driver.c").write_text(driver)
    subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "driver.c", "x.o", "-lm", "-o", "driver"],
                   cwd=tmp_path, check=True, capture_output=True)
    params = _params(model, free)
    lines = [] if params is None else [" ".join(repr(float(x)) for x in params)]
    for q, qd, qdd in _states(n):
        lines.append(" ".join(repr(float(x)) for x in np.concatenate([q, qd, qdd])))
    res = subprocess.run([str(tmp_path / "driver")], input="\n".join(lines) + "\n", capture_output=True,
                         text=True, check=True)
    values = []
    for row in res.stdout.strip().splitlines():
        x = np.array(row.split(), dtype=float)
        values.append({"M": x[:n * n], "C": x[n * n:2 * n * n], "g": x[2 * n * n:2 * n * n + n],
                       "tau": x[2 * n * n + n:]})
    assert len(values) == 4
    _check(values, model, params, "C export")


@pytest.mark.parametrize("name,free", CASES)
def test_python_export_imports_and_matches(tmp_path, cache_dir, name, free):
    robot, model = _reference(name, free, cache_dir)
    (path,) = export(robot, "python", tmp_path, free=free, quiet=True)
    spec = importlib.util.spec_from_file_location(f"exported_{path.stem}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert description_hash(robot) in mod.__doc__
    params = _params(model, free)
    extra = () if params is None else (list(params),)
    values = []
    for q, qd, qdd in _states(robot.n):
        q, qd, qdd = list(q), list(qd), list(qdd)
        values.append({"M": np.ravel(mod.M(q, *extra)), "C": np.ravel(mod.C(q, qd, *extra)),
                       "g": np.array(mod.g(q, *extra)), "tau": np.array(mod.tau(q, qd, qdd, *extra))})
    _check(values, model, params, "Python export")


def _octave_files_are_well_formed(files, ident):
    names = {f.name for f in files}
    assert names == {f"{ident}_{k}.m" for k in ("M", "C", "g", "tau")}
    for f in files:
        text = f.read_text()
        assert text.startswith("function "), f
        assert f"{f.stem}(" in text.splitlines()[0]
        opens = len(re.findall(r"^\s*function\b", text, re.M))
        ends = len(re.findall(r"^\s*end\s*$", text, re.M))
        assert opens == ends, f
        assert "Robot description sha256" in text


@pytest.mark.parametrize("name,free", [("puma560", None), ("paper-3link", "inertial")])
def test_octave_export(tmp_path, cache_dir, name, free):
    robot, model = _reference(name, free, cache_dir)
    files = export(robot, "octave", tmp_path, free=free, quiet=True)
    ident = re.sub(r"[^a-z0-9_]", "_", name.lower())
    _octave_files_are_well_formed(files, ident)
    octave = shutil.which("octave-cli") or shutil.which("octave")
    if octave is None:
        pytest.skip("octave not installed: structure checked only")
    n = robot.n
    params = _params(model, free)
    P = ", p" if free else ""
    script = [] if params is None else ["p = [" + " ".join(repr(float(x)) for x in params) + "];"]
    for q, qd, qdd in _states(n):
        vec = lambda x: "[" + " ".join(repr(float(v)) for v in x) + "]"
        script += [f"q = {vec(q)}; qd = {vec(qd)}; qdd = {vec(qdd)};",
                   f"M = {ident}_M(q{P}); C = {ident}_C(q, qd{P}); g = {ident}_g(q{P}); t = {ident}_tau(q, qd, qdd{P});",
                   "printf('%.17g ', reshape(M.', 1, []), reshape(C.', 1, []), g(:)', t(:)'); printf('\\n');"]
    res = subprocess.run([octave, "--no-gui", "--norc", "--quiet", "--no-window-system", "--eval", "\n".join(script)],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    rows = [r for r in res.stdout.strip().splitlines() if r.strip()]
    assert len(rows) == 4, res.stderr
    values = []
    for row in rows:
        x = np.array(row.split(), dtype=float)
        values.append({"M": x[:n * n], "C": x[n * n:2 * n * n], "g": x[2 * n * n:2 * n * n + n],
                       "tau": x[2 * n * n + n:]})
    _check(values, model, params, "Octave export")


def test_julia_export(tmp_path, cache_dir):
    robot, model = _reference("puma560", None, cache_dir)
    (path,) = export(robot, "julia", tmp_path, quiet=True)
    text = path.read_text()
    assert re.search(r"^module Puma560Dynamics$", text, re.M) and text.rstrip().endswith("end # module")
    assert "export puma560_M, puma560_C, puma560_g, puma560_tau" in text
    assert description_hash(robot) in text
    opens = len(re.findall(r"^\s*(function|module|for)\b", text, re.M))
    ends = len(re.findall(r"^\s*end\b", text, re.M))
    assert opens == ends
    julia = shutil.which("julia")
    if julia is None:
        pytest.skip("julia not installed: structure checked only")
    n = robot.n
    script = [f'include("{path}")', "using .Puma560Dynamics", "using Printf"]
    for q, qd, qdd in _states(n):
        vec = lambda x: "[" + ", ".join(repr(float(v)) for v in x) + "]"
        script += [f"q = {vec(q)}; qd = {vec(qd)}; qdd = {vec(qdd)}",
                   "v = vcat(vec(permutedims(puma560_M(q))), vec(permutedims(puma560_C(q, qd))), puma560_g(q), "
                   "puma560_tau(q, qd, qdd))",
                   'println(join([@sprintf("%.17g", x) for x in v], " "))']
    res = subprocess.run([julia, "--startup-file=no", "-e", "\n".join(script)], capture_output=True, text=True,
                         timeout=300)
    rows = res.stdout.strip().splitlines()
    assert len(rows) == 4, res.stderr
    values = []
    for row in rows:
        x = np.array(row.split(), dtype=float)
        values.append({"M": x[:n * n], "C": x[n * n:2 * n * n], "g": x[2 * n * n:2 * n * n + n],
                       "tau": x[2 * n * n + n:]})
    _check(values, model, None, "Julia export")


def test_cli_export(tmp_path, capsys):
    from krondyn.cli import main
    assert main(["export", "planar2r", "--lang", "c", "--output", str(tmp_path), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "planar2r.c" in out and (tmp_path / "planar2r.h").exists()
    assert main(["export", "planar2r", "--lang", "python", "--output", str(tmp_path), "--free", "m1,g"]) == 0
    text = (tmp_path / "planar2r.py").read_text()
    assert "m1, g" in text
    assert main(["export", "planar2r", "--lang", "python", "--output", str(tmp_path), "--free", "zz"]) == 2
