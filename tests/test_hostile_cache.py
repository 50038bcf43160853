"""Hostile and concurrent use of the compiled-model cache, exact cache keys, export
names and output paths (docs/security.md, "Cache, keys, export names and output paths").

One test per class:

* the task-space / derivative module is loaded by a second process without a build
  (a compiler that logs every call and is made to fail in the second process);
* eight processes building the same model and its extra module at once all succeed and
  agree, and the cache holds two valid entries, no leftovers;
* the cache key and the description hash see the exact binary value of every number;
* export names that clash with the generator's own names or a standard module;
* output paths that are not regular files; names with control characters on the
  terminal; a file named like a built-in; a tool frame at 1e308 in ``show``.
"""
import json
import math
import os
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import krondyn
from krondyn.codegen import cache

ROOT = Path(__file__).resolve().parents[1]
L1, L2 = 1.0, 0.8   # planar2r's link lengths (krondyn/robots/planar2r.yaml)


def _env(cache_dir, **extra):
    env = dict(os.environ, KRONDYN_CACHE_DIR=str(cache_dir), PYTHONPATH=str(ROOT))
    env.update({k: str(v) for k, v in extra.items()})
    return env


def _wrapper_cc(tmp_path) -> Path:
    """A C compiler that logs every call to $KD_CC_LOG and fails when $KD_CC_FAIL is set
    (its file never changes, so the cache key — which includes the compiler's identity —
    is the same in every process)."""
    real = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if real is None:
        pytest.skip("no C compiler")   # the NumPy half of the test below still runs
    cc = tmp_path / "logging-cc"
    cc.write_text(textwrap.dedent(f"""\
        #!/bin/sh
        echo "$@" >> "$KD_CC_LOG"
        if [ -n "$KD_CC_FAIL" ]; then exit 1; fi
        exec {real} "$@"
        """))
    cc.chmod(0o755)
    return cc


#: a process that compiles planar2r, evaluates the main and the extra module, prints JSON
_PROBE = textwrap.dedent("""\
    import json, sys, warnings, numpy as np, krondyn
    from krondyn.codegen import CompilerWarning
    warnings.simplefilter("error", CompilerWarning)
    start = sys.argv[2] if len(sys.argv) > 2 else None
    if start:
        import os, time
        while not os.path.exists(start):
            time.sleep(0.005)
    m = krondyn.compile(krondyn.load("planar2r"), sys.argv[1], quiet=True)
    q = np.array([0.3, -0.7]); qd = np.array([0.2, 0.5]); qdd = np.array([-1.0, 0.4])
    T = m.fk(q, link="tool")
    dq, dqd = m.tau_derivatives(q, qd, qdd)
    print(json.dumps({"cache": m.info["cache"], "build_id": m.info["build_id"], "M": m.M(q).tolist(),
                      "T": np.asarray(T).tolist(), "J": np.asarray(m.jacobian(q)).tolist(),
                      "dtau_dq": np.asarray(dq).tolist(), "dtau_dqd": np.asarray(dqd).tolist()}))
    """)


def _fk_planar2r(q):
    """The tool position of planar2r by hand: x = l1 c1 + l2 c12, y = l1 s1 + l2 s12."""
    return np.array([L1 * math.cos(q[0]) + L2 * math.cos(q[0] + q[1]),
                     L1 * math.sin(q[0]) + L2 * math.sin(q[0] + q[1]), 0.0])


def _dtau_dqd_fd(qd_step=1e-6):
    """∂τ/∂q̇ of planar2r by central differences of the compiled τ (the main module only)."""
    robot = krondyn.load("planar2r")
    m = krondyn.compile(robot, "numpy", cache=False, quiet=True)
    q = np.array([0.3, -0.7]); qd = np.array([0.2, 0.5]); qdd = np.array([-1.0, 0.4])
    cols = []
    for j in range(2):
        e = np.zeros(2); e[j] = qd_step
        cols.append((m.tau(q, qd + e, qdd) - m.tau(q, qd - e, qdd)) / (2 * qd_step))
    return np.array(cols).T


def _build_ids(root):
    out = {}
    for path, manifest in cache.entries(root):
        out[manifest.get("part")] = manifest["build_id"]
    return out


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_extra_module_is_loaded_by_a_second_process_without_a_build(backend, tmp_path):
    root = tmp_path / "cache"
    cc = _wrapper_cc(tmp_path) if backend == "c" else None
    common = {"CC": cc} if cc else {}
    first = subprocess.run([sys.executable, "-c", _PROBE, backend], capture_output=True, text=True, timeout=600,
                           env=_env(root, KD_CC_LOG=tmp_path / "first.log", **common))
    assert first.returncode == 0, first.stderr
    if cc:
        assert (tmp_path / "first.log").read_text().strip()        # the first process compiled
    built_ids = _build_ids(root)
    assert sorted(built_ids) == ["extra", "main"]
    # the second process: the compiler fails if called (a CompilerWarning would then be an error)
    t0 = time.perf_counter()
    second = subprocess.run([sys.executable, "-c", _PROBE, backend], capture_output=True, text=True, timeout=600,
                            env=_env(root, KD_CC_LOG=tmp_path / "second.log", KD_CC_FAIL=1, **common))
    seconds = time.perf_counter() - t0
    assert second.returncode == 0, second.stderr
    assert not (tmp_path / "second.log").exists()                  # never called
    assert _build_ids(root) == built_ids                           # nothing rebuilt nor republished
    a, b = (json.loads(r.stdout.strip().splitlines()[-1]) for r in (first, second))
    assert a["cache"] == "built" and b["cache"] == "hit"
    assert b["build_id"] == a["build_id"]
    assert b == dict(a, cache="hit")
    q = np.array([0.3, -0.7])
    np.testing.assert_allclose(np.array(b["T"])[:3, 3], _fk_planar2r(q), rtol=0, atol=1e-14)
    np.testing.assert_allclose(b["dtau_dqd"], _dtau_dqd_fd(), rtol=0, atol=1e-7)
    # the extra module's entry is valid: listed as such by `krondyn cache info`
    info = subprocess.run([sys.executable, "-m", "krondyn", "cache", "info", "--format", "json"],
                          capture_output=True, text=True, timeout=120, env=_env(root))
    assert info.returncode == 0, info.stderr
    rows = json.loads(info.stdout)["entries"]
    assert len(rows) == 2 and all(r["status"] == "ok" for r in rows), rows
    parts = sorted(json.loads((root / r["key"] / "manifest.json").read_text())["part"] for r in rows)
    assert parts == ["extra", "main"]
    assert seconds < 60


@pytest.mark.slow
def test_parallel_builders_of_the_same_model_and_extras_all_succeed(tmp_path):
    root = tmp_path / "cache"
    start = tmp_path / "go"
    backend = "c" if (shutil.which("cc") or shutil.which("gcc")) else "numpy"
    procs = [subprocess.Popen([sys.executable, "-c", _PROBE, backend, str(start)], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, env=_env(root)) for _ in range(8)]
    time.sleep(1.0)
    start.touch()    # all eight start building at once
    outs = []
    for p in procs:
        out, err = p.communicate(timeout=900)
        assert p.returncode == 0, err
        assert "Directory not empty" not in err
        outs.append(json.loads(out.strip().splitlines()[-1]))
    for o in outs[1:]:
        for k in ("M", "T", "J", "dtau_dq", "dtau_dqd"):
            assert o[k] == outs[0][k]
    np.testing.assert_allclose(np.array(outs[0]["T"])[:3, 3], _fk_planar2r(np.array([0.3, -0.7])), atol=1e-14)
    # one entry per part, both valid, nothing left behind
    info = cache.info(root)
    assert len(info["entries"]) == 2 and all(r["status"] == "ok" for r in info["entries"]), info
    assert info["leftovers"] == 0
    # every process reports the build of the entry it loaded, which is the published one
    published = {json.loads((root / r["key"] / "manifest.json").read_text()).get("part"):
                 json.loads((root / r["key"] / "manifest.json").read_text())["build_id"] for r in info["entries"]}
    assert {o["build_id"] for o in outs} == {published["main"]}


# ----------------------------------------------------------------------------- exact cache keys

def _far_com_robot(tmp_path, D: str) -> Path:
    """Two general links: link 2's joint at x = D, its centre of mass at -1e16 in its frame, mass 1.
    By hand at q = 0: M11 = I1zz + m2 (D - 1e16)^2 = 0.01 + (D - 1e16)^2 (link 2 has no inertia)."""
    path = tmp_path / f"far-{len(list(tmp_path.glob('far-*')))}.yaml"
    path.write_text(textwrap.dedent(f"""\
        name: far-com
        links:
          - joint: revolute
            origin: {{xyz: [0, 0, 0], rpy: [0, 0, 0]}}
            axis: [0, 0, 1]
            mass: 1
            inertia: [0.01, 0.01, 0.01]
          - joint: revolute
            origin: {{xyz: [{D}, 0, 0], rpy: [0, 0, 0]}}
            axis: [0, 0, 1]
            mass: 1
            com: [-1e16, 0, 0]
            inertia: [0, 0, 0]
        """))
    return path


def test_cache_key_sees_the_last_bit_of_every_number(tmp_path, monkeypatch, capsys):
    from krondyn.cli import main
    monkeypatch.setenv("KRONDYN_CACHE_DIR", str(tmp_path / "cache"))
    # the order of the report: 1e16 + 2 first, then the two that used to hit its entry
    for D, d in [("1e16 + 2", 2.0), ("1e16", 0.0), ("1e16 + 4", 4.0)]:
        assert (1e16 + d) - 1e16 == d       # all three are exact doubles, 2 apart
        # at q = 0 (elsewhere the rotated 1e16 terms cancel only to within their own rounding)
        assert main(["eval", str(_far_com_robot(tmp_path, D)), "--q", "0,0", "--format", "json",
                     "--quiet", "--backend", "numpy"]) == 0
        M = np.array(json.loads(capsys.readouterr().out)["M"])
        assert M[0, 0] == pytest.approx(0.01 + d * d, rel=1e-12), D
    # --set: 1.0000000000000002 and 1.0 are two models, two keys, two descriptions
    from krondyn.codegen.prepare import description_hash, prepare
    base = krondyn.load("planar2r")
    a, b = base.with_parameters(m2=1.0000000000000002), base.with_parameters(m2=1.0)
    assert prepare(a).key != prepare(b).key
    assert description_hash(a) != description_hash(b)
    ma = krondyn.compile(a, "numpy", cache_dir=tmp_path / "c2", quiet=True)
    mb = krondyn.compile(b, "numpy", cache_dir=tmp_path / "c2", quiet=True)
    assert ma.info["cache"] == mb.info["cache"] == "built" and ma.info["key"] != mb.info["key"]
    # planar2r by hand (Spong §7.4.1): M22 = m2 (l2/2)^2 + m2 (l2^2 + w^2)/12
    for m2, model in [(1.0000000000000002, ma), (1.0, mb)]:
        hand = m2 * (L2 / 2) ** 2 + m2 * (L2 ** 2 + 0.05 ** 2) / 12
        assert model.M(np.array([0.3, -0.4]))[1, 1] == pytest.approx(hand, rel=1e-15)
    # the exported header's description sha256 differs too
    from krondyn.codegen.export import export
    heads = []
    for robot, where in [(a, "ea"), (b, "eb")]:
        files = export(robot, "python", tmp_path / where, quiet=True)
        heads.append([ln for ln in files[0].read_text().splitlines() if "sha256" in ln])
    assert heads[0] and heads[0] != heads[1]


def test_exact_text_distinguishes_floats_and_ignores_term_order():
    import symengine as se
    from krondyn.robot import exact_text
    x, y = se.symbols("x y")
    assert exact_text(x + se.RealDouble(1e16 + 2)) != exact_text(x + se.RealDouble(1e16))
    assert exact_text(se.RealDouble(0.0)) != exact_text(se.RealDouble(-0.0))
    assert exact_text(x * y + se.sin(x)) == exact_text(se.sin(x) + y * x)
    assert exact_text(se.Rational(1, 3)) != exact_text(se.RealDouble(1 / 3))
    assert exact_text(x ** 2) != exact_text(se.Integer(2) ** x)
    assert exact_text(se.Integer(10) ** 70 + 1) != exact_text(se.Integer(10) ** 70)


# ----------------------------------------------------------------------------- export names

def _named(name):
    from dataclasses import replace
    return replace(krondyn.load("planar2r"), name=name)


def _planar2r_M(q):
    """planar2r's M by hand (Spong §7.4.1, square bars of side w = 0.05, m1 = 1, m2 = 0.8)."""
    m1, m2, w = 1.0, 0.8, 0.05
    lc1, lc2 = L1 / 2, L2 / 2
    I1, I2 = m1 * (L1 ** 2 + w ** 2) / 12, m2 * (L2 ** 2 + w ** 2) / 12
    c2 = math.cos(q[1])
    m11 = m1 * lc1 ** 2 + m2 * (L1 ** 2 + lc2 ** 2 + 2 * L1 * lc2 * c2) + I1 + I2
    m12 = m2 * (lc2 ** 2 + L1 * lc2 * c2) + I2
    return np.array([[m11, m12], [m12, m2 * lc2 ** 2 + I2]])


Q = (0.3, -0.4)


def test_export_names_that_clash_are_renamed_or_refused(tmp_path, capsys):
    from krondyn.cli import main
    from krondyn.codegen.export import export, reserved_name
    cc = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    # C: a robot named kd (the kernels are kd_kin, kd_M, ...) or math (math.h)
    for robot_name, ident in [("kd", "kd_robot"), ("math", "math_robot"), ("KD", "kd_robot")]:
        out = tmp_path / f"c-{robot_name}"
        files = export(_named(robot_name), "c", out, quiet=True)
        assert sorted(f.name for f in files) == [f"{ident}.c", f"{ident}.h"]
        if cc is None:
            continue
        (out / "main.c").write_text(textwrap.dedent(f"""\
            #include <stdio.h>
            #include <math.h>
            #include "{ident}.h"
            int main(void) {{
                double q[2] = {{{Q[0]!r}, {Q[1]!r}}}, M[4];
                {ident}_M(q, M);
                printf("%.17g %.17g %.17g %.17g %.17g\\n", M[0], M[1], M[2], M[3], sqrt(4.0));
                return 0;
            }}
            """))
        res = subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-I.", "main.c",
                              f"{ident}.c", "-lm", "-o", "main"], cwd=out, capture_output=True, text=True)
        assert res.returncode == 0, res.stderr
        got = np.array(subprocess.run([str(out / "main")], capture_output=True, text=True, check=True)
                       .stdout.split(), dtype=float)
        np.testing.assert_allclose(got[:4].reshape(2, 2), _planar2r_M(Q), rtol=1e-13)
        assert got[4] == 2.0
    # Python: a robot named math writes math_robot.py; math is still the standard library's
    for robot_name, ident in [("math", "math_robot"), ("json", "json_robot"), ("class", "class_robot"),
                              ("numpy", "numpy_robot")]:
        out = tmp_path / f"py-{robot_name}"
        (path,) = export(_named(robot_name), "python", out, quiet=True)
        assert path.name == f"{ident}.py"
        code = (f"import {ident}, math, json, numpy\n"
                "assert math.sqrt(4.0) == 2.0 and json.dumps([1]) == '[1]' and numpy.zeros(1).size == 1\n"
                f"print({ident}.M({list(Q)!r}))\n")
        res = subprocess.run([sys.executable, "-c", code], cwd=out, capture_output=True, text=True, timeout=60)
        assert res.returncode == 0, res.stderr
        np.testing.assert_allclose(np.array(json.loads(res.stdout)), _planar2r_M(Q), rtol=1e-13)
    # JAX / CasADi write kd_jax.py / kd_casadi.py: nothing to rename; Julia's module is KdDynamics
    assert reserved_name("kd", "jax") is None and reserved_name("math", "julia") is None
    # an explicit --name that is reserved is a one-line error, nothing written
    for lang, name in [("c", "kd"), ("c", "stdio"), ("octave", "kd"), ("python", "os"), ("python", "import")]:
        out = tmp_path / f"refused-{lang}-{name}"
        assert main(["export", "planar2r", "--lang", lang, "--name", name, "--output", str(out), "--quiet"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--name" in err[0] and "reserved" in err[0], err
        assert not out.exists()


def test_octave_export_of_a_robot_named_kd_runs(tmp_path):
    from krondyn.codegen.export import export
    files = export(_named("kd"), "octave", tmp_path, quiet=True)
    assert sorted(f.name for f in files) == [f"kd_robot_{x}.m" for x in ("C", "M", "g", "tau")]
    octave = shutil.which("octave-cli") or shutil.which("octave")
    if octave is None:
        pytest.skip("octave not installed: the names are checked only")
    res = subprocess.run([octave, "--no-gui", "--norc", "--quiet", "--no-window-system", "--eval",
                          f"M = kd_robot_M([{Q[0]!r}; {Q[1]!r}]); printf('%.17g ', M');"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    np.testing.assert_allclose(np.array(res.stdout.split(), dtype=float).reshape(2, 2), _planar2r_M(Q), rtol=1e-13)


# ----------------------------------------------------------------------------- output paths

def _plant(kind, path: Path):
    """A hostile output target at *path*: a FIFO, or a symbolic link to fd 1 or to /dev/null."""
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "fd1":
        path.symlink_to("/proc/self/fd/1")
    else:
        path.symlink_to("/dev/null")
    return (os.lstat(path).st_mode, os.readlink(path) if path.is_symlink() else None)


def _state(path: Path):
    return (os.lstat(path).st_mode, os.readlink(path) if path.is_symlink() else None)


COMMANDS = {
    "convert": lambda t: ["convert", "planar2r", "--to", "yaml", "--output", str(t)],
    "excite": lambda t: ["excite", "planar2r", "--duration", "1", "--harmonics", "1", "--output", str(t)],
    "excite-plot": lambda t: ["excite", "planar2r", "--duration", "1", "--harmonics", "1",
                              "--output", str(t.parent / "traj.csv"), "--plot", str(t)],
    "show": lambda t: ["show", "planar2r", "--output", str(t)],
    "export": lambda t: ["export", "planar2r", "--lang", "python", "--output", str(t.parent)],
    "simulate": lambda t: ["simulate", "planar2r", "--controller", "computed-torque", "--duration", "0.05",
                           "--output", str(t.parent)],
}
#: the file each command is made to write (the hostile target's name)
TARGETS = {"convert": "arm.yaml", "excite": "traj.csv", "excite-plot": "plot.png", "show": "arm.png",
           "export": "planar2r.py", "simulate": "summary.json"}


@pytest.mark.parametrize("kind", ["fifo", "fd1", "devnull"])
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_outputs_that_are_not_regular_files_are_refused(tmp_path, capsys, command, kind):
    from krondyn.cli import main
    if not hasattr(os, "mkfifo"):
        pytest.skip("POSIX only")
    target = tmp_path / TARGETS[command]
    before = _plant(kind, target)
    assert main([*COMMANDS[command](target), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("krondyn: error:") and "not a regular file" in err[0], err
    assert _state(target) == before                      # the FIFO / the link is still there, untouched
    if command == "excite-plot":
        assert not (tmp_path / "traj.csv").exists()
    if command == "simulate":
        assert not (tmp_path / "run.csv").exists()      # refused before any work: nothing half-written


def test_write_atomic_refuses_system_paths_and_keeps_ordinary_links(tmp_path):
    from krondyn.io.files import OutputPathError, check_output, write_atomic
    for path in ("/dev/stdout", "/dev/null", "/proc/self/fd/1", "/sys/kernel/x"):
        with pytest.raises(OutputPathError, match="system directory"):
            check_output(path)
    chain = tmp_path / "a"
    chain.symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to("/proc/self/fd/2")
    with pytest.raises(OutputPathError, match="/proc/self/fd/2"):
        write_atomic(chain, "x")
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    with pytest.raises(OutputPathError):
        check_output(loop)
    (tmp_path / "d").mkdir()
    with pytest.raises(OutputPathError, match="a directory"):
        write_atomic(tmp_path / "d", "x")
    assert isinstance(OutputPathError("p", "a FIFO"), OSError)     # reported like any failed write
    # a link to a regular file is replaced, not written through (unchanged rule)
    victim = tmp_path / "victim"
    victim.write_text("precious")
    link = tmp_path / "out.txt"
    link.symlink_to(victim)
    write_atomic(link, "new")
    assert victim.read_text() == "precious" and link.read_text() == "new" and not link.is_symlink()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b", "d", "loop", "out.txt", "victim"]


# ----------------------------------------------------------------------------- terminals and names

_CONTROL = __import__("re").compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f\u200e\u200f\u202a-\u202e\u2066-\u2069]")

_EVIL = textwrap.dedent("""\
    name: "arm\\e[2J\\e]0;owned\\a"
    convention: standard
    source: "s\\e[31m"
    notes: ["n\\e[1m"]
    links:
      - name: "l1\\e[31mred\\u202e"
        joint: revolute
        a: 0.5
        mass: 1
        com: [-0.25, 0, 0]
        inertia: [0, 0.02, 0.02]
      - name: "l2\\e[0m"
        joint: revolute
        a: 0.4
        mass: 1
        com: [-0.2, 0, 0]
        inertia: [0.001, 0.01, 0.01]
    """)


def test_names_with_control_characters_never_reach_the_terminal_raw(tmp_path, capsys, monkeypatch):
    from krondyn.cli import main
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("KRONDYN_CACHE_DIR", str(tmp_path / "cache"))
    (tmp_path / "evil.yaml").write_text(_EVIL)
    runs = [["eval", "evil.yaml", "--q", "0,0", "--backend", "numpy"], ["derive", "evil.yaml"],
            ["check", "evil.yaml", "--states", "3"], ["export", "evil.yaml", "--lang", "c", "--output", "ex"],
            ["show", "evil.yaml", "--output", "a.png"],
            # the MuJoCo plant's "regularised" warning names the link (link 1 has a zero moment)
            ["simulate", "evil.yaml", "--controller", "computed-torque", "--duration", "0.02", "--plant", "mujoco",
             "--regularize", "--output", "sim"],
            ["cache", "info"]]
    seen = ""
    for argv in runs:
        code = main(argv)
        out, err = capsys.readouterr()
        assert code in (0, 1), (argv, err)
        bad = _CONTROL.findall(out + err)
        assert not bad, (argv, bad, err)
        seen += err
    assert "MuJoCo plant regularised: link 1 (l1\\x1b[31mred\\u202e)" in seen
    assert "\\x1b" in seen


def test_a_bare_name_is_the_builtin_even_with_a_file_of_that_name_here(tmp_path, monkeypatch, capsys):
    from krondyn.cli import main
    from krondyn.io.loader import BuiltinNameWarning
    monkeypatch.chdir(tmp_path)
    (tmp_path / "planar2r").write_text(_EVIL)          # planted: a different, 2-link robot
    with pytest.warns(BuiltinNameWarning, match=r"write \./planar2r"):
        robot = krondyn.load("planar2r")
    assert robot.name == "planar2r" and robot.values["l1"] == L1
    with pytest.warns(krondyn.PhysicalWarning):
        planted = krondyn.load("./planar2r")
    assert planted.name.startswith("arm")
    # on the command line: the built-in's M (by hand), and one warning line saying so
    assert main(["eval", "planar2r", "--q", ",".join(map(str, Q)), "--format", "json", "--quiet",
                 "--backend", "numpy"]) == 0
    out, err = capsys.readouterr()
    np.testing.assert_allclose(json.loads(out)["M"], _planar2r_M(Q), rtol=1e-12)
    assert err.count("\n") == 1 and "built-in robot planar2r" in err and "./planar2r" in err
    # no file of that name: no warning
    (tmp_path / "planar2r").unlink()
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error", BuiltinNameWarning)
        krondyn.load("planar2r")


def test_show_of_a_tool_frame_at_1e308_is_a_one_line_error(tmp_path, capsys):
    from krondyn.cli import main
    path = tmp_path / "far.yaml"
    path.write_text(textwrap.dedent("""\
        name: fartool
        convention: standard
        tool: {xyz: [1e308, 0, 0], rpy: [0, 0, 0]}
        links:
          - joint: revolute
            a: 1
            mass: 1
            com: [-0.5, 0, 0]
            inertia: [0.01, 0.1, 0.1]
        """))
    assert main(["show", str(path), "--output", str(tmp_path / "far.png"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the tool frame is at 1e+308 m" in err[0] and "far.yaml" in err[0], err
    assert not (tmp_path / "far.png").exists()
    # at 1e6 m it is drawn
    path.write_text(path.read_text().replace("1e308", "1e6"))
    assert main(["show", str(path), "--output", str(tmp_path / "far.png"), "--quiet"]) == 0
    assert (tmp_path / "far.png").read_bytes()[:4] == b"\x89PNG"


def test_canonical_keeps_the_sign_of_zero_within_one_description():
    import symengine as se
    from dataclasses import replace
    robot = krondyn.load("planar2r")
    a = replace(robot, gravity=(se.RealDouble(0.0), se.RealDouble(-9.81), se.RealDouble(-0.0)))
    b = replace(robot, gravity=(se.RealDouble(0.0), se.RealDouble(-9.81), se.RealDouble(0.0)))
    assert a.canonical() != b.canonical()
