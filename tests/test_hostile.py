"""Hostile input (docs/security.md): no file text becomes code, bounded work for
every input, no silent wrong answers, one-line errors instead of tracebacks.

Each test names the class of hole it covers; the values they assert come from
closed forms derived by hand (a single revolute link: M = u^T I u), from
Python's own literal parser, from the C compiler, or from the files the run
must (not) create.
"""
import ast
import errno
import json
import math
import os
import shutil
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import krondyn
from krondyn.cli import main
from krondyn.codegen.escape import c_string, c_text, identifier, julia_text, octave_text, python_text
from krondyn.errors import KrondynError, LimitError, RobotFileError

from hostile import HOSTILE, payload as _payload


def _robot_file(tmp_path, name, **extra) -> Path:
    path = tmp_path / "robot.yaml"
    notes = extra.pop("notes", None)
    doc = {"name": name, "convention": "standard", "source": name,
           "links": [{"joint": "revolute", "name": "l1", "a": 0.5, "mass": 1.0, "com": [-0.25, 0, 0],
                      "inertia": [0.01, 0.02, 0.03]},
                     {"joint": "revolute", "name": "l2", "a": 0.4, "mass": 0.5, "com": [-0.2, 0, 0],
                      "inertia": [0.01, 0.02, 0.03]}]}
    if notes is not None:
        doc["notes"] = notes
    doc.update(extra)
    import yaml
    path.write_text(yaml.safe_dump(doc, allow_unicode=True), encoding="utf-8")
    return path


# --------------------------------------------------------------------------- escaping

@pytest.mark.parametrize("text", HOSTILE)
def test_python_text_round_trips_in_every_literal(text):
    esc = python_text(text)
    assert esc.isascii() and esc.isprintable()
    expected = text.encode("utf-8", "replace").decode("utf-8") if "\ud800" in text else text
    for q in ('"', "'", '"""', "'''"):
        assert ast.literal_eval(q + esc + q) == expected
    # as a comment it cannot end the line
    tree = ast.parse("x = 1  # " + esc + "\ny = 2\n")
    assert [type(n).__name__ for n in tree.body] == ["Assign", "Assign"]


@pytest.mark.parametrize("text", HOSTILE)
def test_julia_and_octave_text_have_no_terminators(text):
    for esc in (julia_text(text), octave_text(text)):
        assert esc.isascii() and esc.isprintable()
    j = julia_text(text)
    # every quote and dollar sign is escaped (preceded by an odd number of backslashes)
    for k, ch in enumerate(j):
        if ch in '"$':
            run = len(j[:k]) - len(j[:k].rstrip("\\"))
            assert run % 2 == 1, (text, j)
    o = octave_text(text)
    assert "{" not in o and "}" not in o and '"' not in o and "'" not in o


@pytest.fixture(scope="module")
def cc():
    path = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc") or shutil.which("clang")
    if path is None:
        pytest.skip("no C compiler")
    return path


def test_c_text_in_a_string_prints_the_utf8_bytes_and_in_a_comment_compiles(tmp_path, cc):
    texts = [t for t in HOSTILE if "\x00" not in t]
    body = "\n".join(f"    /* {c_text(t)} */ fputs({c_string(t)}, stdout); putchar(0); // {c_text(t)}"
                     for t in texts)
    src = tmp_path / "s.c"
    src.write_text(f"#include <stdio.h>\nint main(void)\n{{\n{body}\n    return 0;\n}}\n")
    subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wtrigraphs", str(src),
                    "-o", str(tmp_path / "s")], check=True, capture_output=True)
    out = subprocess.run([str(tmp_path / "s")], capture_output=True, check=True).stdout
    want = b"".join(t.encode("utf-8", "replace") + b"\0" for t in texts)
    assert out == want


def test_identifier_is_safe_everywhere():
    for t in HOSTILE + ["", "7", "_x"]:
        s = identifier(t)
        assert s[0].isalpha() and len(s) <= 48 and all(c.isalnum() or c == "_" for c in s) and s.isascii()


# --------------------------------------------------------------------------- file text never runs

def test_numpy_backend_module_with_a_hostile_name_runs_nothing(tmp_path):
    marker = tmp_path / "pwned"
    robot = krondyn.load(_robot_file(tmp_path, _payload(marker)))
    for cache in (False, True):
        model = krondyn.compile(robot, "numpy", cache=cache, cache_dir=tmp_path / "cache", quiet=True)
        model.M(np.zeros(2))
    # a cache hit imports the module again
    model = krondyn.compile(robot, "numpy", cache_dir=tmp_path / "cache", quiet=True)
    assert model.info["cache"] == "hit"
    assert not marker.exists()
    # the docstring holds the name exactly
    files = list((tmp_path / "cache").glob("*/_kd_*.py"))
    source = files[0].read_text()
    assert ast.get_docstring(ast.parse(source)).count(robot.name) == 1


def test_urdf_robot_name_does_not_run_either(tmp_path):
    marker = tmp_path / "pwned"
    from xml.sax.saxutils import quoteattr
    name = _payload(marker).replace("\n", " ")
    urdf = tmp_path / "r.urdf"
    urdf.write_text(f"""<robot name={quoteattr(name)}><link name="base"/>
      <joint name="j" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>
      <link name="a"><inertial><mass value="1"/>
        <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>""")
    robot = krondyn.load(urdf)
    assert robot.name == name
    krondyn.compile(robot, "numpy", cache=False, quiet=True)
    assert not marker.exists()


def test_export_with_hostile_name_and_source_compiles_and_imports_without_running_it(tmp_path, cc):
    from krondyn.codegen.export import export
    marker = tmp_path / "pwned"
    robot = krondyn.load(_robot_file(tmp_path, _payload(marker)))
    out = tmp_path / "out"
    ident = identifier(robot.name)
    files = {lang: export(robot, lang, out, free=["inertial"] if lang == "python" else None, quiet=True)
             for lang in ("c", "python", "octave", "julia")}
    # Python: imported, docstring = the header with the name verbatim
    import importlib.util
    spec = importlib.util.spec_from_file_location("hostile_export", out / f"{ident}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert robot.name in mod.__doc__
    # C: compiled strictly, linked with a driver and run
    driver = tmp_path / "main.c"
    driver.write_text(f'#include "{ident}.h"\n#include <stdio.h>\nint main(void) {{ double q[2] = {{0.1, 0.2}}, '
                      f'M[4]; {ident}_M(q, M); printf("%.17g\\n", M[0]); return 0; }}\n')
    subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-I", str(out), str(driver),
                    str(out / f"{ident}.c"), "-lm", "-o", str(tmp_path / "drv")], check=True, capture_output=True)
    got = float(subprocess.run([str(tmp_path / "drv")], capture_output=True, check=True, text=True).stdout)
    ref = krondyn.compile(robot, "numpy", cache=False, quiet=True).M(np.array([0.1, 0.2]))[0, 0]
    assert got == pytest.approx(ref, rel=1e-13)
    # Octave: every line of the leading comment block is a comment; no block-comment markers
    for f in files["octave"]:
        lines = f.read_text().splitlines()
        assert lines[0].startswith("function ")
        block = [ln for ln in lines[1:] if ln.strip().startswith("%")]
        assert block and all(ln.strip() not in ("%{", "%}") for ln in lines)
        assert all(ln.isascii() for ln in lines)
    # Julia: the docstring ends where the header ends
    jl = files["julia"][0].read_text()
    first, rest = jl[3:].split('"""', 1)
    assert rest.lstrip("\n").startswith("module ") and "$(" not in first.replace("\\$(", "")
    # JAX and CasADi modules: parsed (importing needs the packages); the module's only
    # expression statement is its docstring, which holds the escaped text
    for lang in ("jax", "casadi"):
        for f in export(robot, lang, out, quiet=True):
            tree = ast.parse(f.read_text())
            exprs = [node for node in tree.body if isinstance(node, ast.Expr)]
            assert exprs == [tree.body[0]] and isinstance(exprs[0].value, ast.Constant)
            assert {type(node).__name__ for node in tree.body} <= {"Expr", "Import", "ImportFrom", "Assign",
                                                                   "FunctionDef", "ClassDef"}
    if shutil.which("octave"):
        subprocess.run(["octave", "--no-gui", "--quiet", "--eval", f"addpath('{out}'); {ident}_M([0.1; 0.2]);"],
                       check=True, capture_output=True, timeout=120)
    if shutil.which("julia"):
        subprocess.run(["julia", "-e", f'include("{out / (ident + ".jl")}")'], check=True, capture_output=True,
                       timeout=300)
    assert not marker.exists()


# --------------------------------------------------------------------------- terminal and YAML output

def test_notes_and_names_reach_the_terminal_without_control_characters(tmp_path, capsys):
    path = _robot_file(tmp_path, "arm\x1b[2J", notes=["first\x1b[31m red", "two\nkrondyn: error: fake"])
    assert main(["eval", str(path), "--q", "0,0", "--backend", "numpy", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "\x1b" not in err
    notes = [ln for ln in err.splitlines() if ln.startswith("krondyn: note:")]
    assert len(notes) == 2 and not any(ln.startswith("krondyn: error") for ln in err.splitlines())


def test_convert_to_yaml_cannot_inject_keys(tmp_path, capsys):
    import yaml
    name = "arm\nlinks: []\nparameters: {evil: 1}"
    path = _robot_file(tmp_path, name, notes=["note\nname: other", "x\x1b[2J"])
    assert main(["convert", str(path), "--to", "yaml"]) == 0
    text = capsys.readouterr().out
    assert "\x1b" not in text
    data = yaml.safe_load(text)
    assert data["name"] == name and "parameters" not in data and len(data["links"]) == 2
    again = krondyn.load(path)
    from krondyn.io.robotfile import robot_from_mapping
    assert robot_from_mapping(data).canonical().split("\n")[1:] == again.canonical().split("\n")[1:]


def test_convert_to_urdf_comment_cannot_close_early(tmp_path, capsys):
    path = _robot_file(tmp_path, "a--->b<!--", source="x --> <link name='evil'/>")
    assert main(["convert", str(path), "--to", "urdf"]) == 0
    text = capsys.readouterr().out
    from krondyn.io.urdf import read_urdf_tree
    tree = read_urdf_tree(text)
    assert "evil" not in tree.links and tree.name == "a--->b<!--"


# --------------------------------------------------------------------------- bounded work

def test_yaml_anchors_and_aliases_are_refused_before_expansion(tmp_path):
    laughs = ["a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for k in range(1, 9):
        laughs.append(f"{chr(97 + k)}: &{chr(97 + k)} [{', '.join([f'*{chr(96 + k)}'] * 9)}]")
    path = tmp_path / "laughs.yaml"
    path.write_text("name: x\nnotes:\n  - " + "\n  - ".join(laughs[-1:]) + "\n" + "\n".join(laughs) + "\n")
    with pytest.raises(RobotFileError, match="anchor|alias"):
        krondyn.load(path)
    path.write_text("name: x\nconvention: standard\nlinks:\n  - &l {joint: revolute, mass: 1}\n  - *l\n")
    with pytest.raises(RobotFileError, match="anchor"):
        krondyn.load(path)


def test_yaml_node_count_and_file_size_are_bounded(tmp_path):
    from krondyn.io import robotfile
    path = tmp_path / "many.yaml"
    path.write_text("name: x\nnotes:\n" + "  - [1, 2, 3, 4, 5, 6, 7, 8, 9]\n" * (robotfile.MAX_NODES // 10 + 10))
    with pytest.raises(RobotFileError, match="YAML nodes"):
        krondyn.load(path)
    path.write_text("name: x\nsource: '" + "x" * robotfile.MAX_BYTES + "'\n")
    with pytest.raises(RobotFileError, match="larger than"):
        krondyn.load(path)


def _urdf_chain(n_moving, n_fixed=0):
    parts = ['<robot name="big"><link name="l0"/>']
    k = 0
    for i in range(1, n_moving + n_fixed + 1):
        kind = "revolute" if i <= n_moving else "fixed"
        parts.append(f'<link name="l{i}"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" '
                     f'ixy="0" ixz="0" iyz="0"/></inertial></link>')
        parts.append(f'<joint name="j{i}" type="{kind}"><parent link="l{i - 1}"/><child link="l{i}"/>'
                     f'<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/></joint>')
        k += 1
    return "".join(parts) + "</robot>"


def test_urdf_loading_is_linear_and_the_link_limits_hold():
    from krondyn.io.urdf import MAX_ELEMENTS, robot_from_urdf_string
    # a 4000-link tree (took minutes with the quadratic checks); a generous budget, not a benchmark
    t0 = time.monotonic()
    robot = robot_from_urdf_string(_urdf_chain(2, 3998))
    assert robot.n == 2 and time.monotonic() - t0 < 60
    with pytest.raises(RobotFileError, match="more than 256"):
        robot_from_urdf_string(_urdf_chain(300))
    with pytest.raises(RobotFileError, match=f"more than {MAX_ELEMENTS}"):
        robot_from_urdf_string(_urdf_chain(1, MAX_ELEMENTS + 1))


def test_expression_bombs_are_refused_by_the_parser():
    from krondyn.io.expr import ExpressionError, parse_expression
    for text in ("((a+b)**64)**64", "(a+b)**64*(a+b)**64", "(a*b)**40"):
        with pytest.raises(ExpressionError, match="degree"):
            parse_expression(text)
    assert issubclass(ExpressionError, KrondynError)
    assert str(parse_expression("m*l**2/12")) == "(1/12)*l**2*m"


def test_simplification_and_symbolic_checks_have_a_budget(tmp_path, capsys):
    # degree 40 in ten symbols passes the parser; its expansion has C(49, 9) ~ 2e9 terms
    bomb = "(a+b+c+d+e+f+h+i+j+k)**40"
    path = _robot_file(tmp_path, "bomb")
    text = path.read_text().replace("mass: 1.0", f"mass: '{bomb}'", 1)
    path.write_text(text)
    robot = krondyn.load(path)
    assert main(["derive", str(path), "--simplify", "--quiet"]) == 2
    assert "more than" in capsys.readouterr().err
    from krondyn.symbolic.checks import symbolic_checks
    from krondyn.symbolic.model import derive
    res = symbolic_checks(derive(robot))
    assert set(res.values()) == {None}
    from krondyn.symbolic.simplify import expansion_terms
    import sympy as sp
    x, y, z = sp.symbols("x y z")
    assert expansion_terms((x + y + z) ** 3) == len(sp.Add.make_args(sp.expand((x + y + z) ** 3))) == 10
    with pytest.raises(LimitError):
        from krondyn.symbolic.simplify import simplify_entry
        simplify_entry(sp.sympify(bomb), [x])


def test_a_hanging_compiler_is_stopped_and_numpy_is_used(tmp_path, monkeypatch):
    from krondyn.codegen import CompilerWarning, c_backend
    script = tmp_path / "slowcc"
    script.write_text("#!/bin/sh\nexec sleep 60\n")
    script.chmod(0o755)
    monkeypatch.setenv("CC", str(script))
    monkeypatch.setattr(c_backend, "COMPILE_TIMEOUT", 1.0)
    t0 = time.monotonic()
    with pytest.warns(CompilerWarning, match="did not finish"):
        model = krondyn.compile(krondyn.load("planar2r"), "c", cache=False, quiet=True)
    assert model.backend == "numpy" and time.monotonic() - t0 < 40
    ref = krondyn.compile(krondyn.load("planar2r"), "numpy", cache=False, quiet=True)
    assert np.array_equal(model.M(np.array([0.3, 0.4])), ref.M(np.array([0.3, 0.4])))


def test_generated_source_size_is_bounded(monkeypatch):
    from krondyn.codegen import c_backend, limits
    monkeypatch.setattr(limits, "MAX_SOURCE_BYTES", 10_000)
    for backend in ("numpy", "c"):
        if backend == "c" and c_backend.find_compiler() is None:
            continue
        with pytest.raises(LimitError, match="method='spatial'.*fewer links"):
            krondyn.compile(krondyn.load("panda"), backend, cache=False, quiet=True)


def test_csv_bounds(tmp_path, monkeypatch, capsys):
    ref = tmp_path / "ref.csv"
    ref.write_text("t,q1,q2\n0,0,0\n1,1e308,0\n2,0,0\n")
    assert main(["simulate", "planar2r", "--controller", "computed-torque", "--reference", str(ref),
                 "--duration", "1", "--output", str(tmp_path / "o"), "--quiet"]) == 2
    assert "out of range" in capsys.readouterr().err
    from krondyn.io.runs import MAX_ROWS, RunFileError, read_run
    assert MAX_ROWS <= 1_000_000
    run = tmp_path / "run.csv"
    run.write_text("t,q1,q2,qd1,qd2,qdd1,qdd2,tau1,tau2\n" + "".join(f"{k},0,0,0,0,0,0,0,0\n" for k in range(10)))
    with pytest.raises(RunFileError, match="5"):
        read_run(run, n=2, max_rows=5)


# --------------------------------------------------------------------------- silent wrong answers

def _one_link_urdf(axis: str) -> str:
    return f"""<robot name="one"><link name="base"/>
      <joint name="j" type="revolute"><parent link="base"/><child link="a"/><axis xyz="{axis}"/></joint>
      <link name="a"><inertial><mass value="2"/>
        <inertia ixx="0.3" iyy="0.5" izz="0.7" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"""


def test_urdf_axis_is_scaled_before_normalising():
    from krondyn.io.urdf import robot_from_urdf_string
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        for axis in ("1e200 1e200 0", "1e-200 1e-200 0", "3 3 0"):
            robot = robot_from_urdf_string(_one_link_urdf(axis))
            M = krondyn.compile(robot, "numpy", cache=False, quiet=True).M(np.zeros(1))
            # com at the joint: M = u^T I u with u = (1, 1, 0)/sqrt(2): (Ixx + Iyy) / 2
            assert M[0, 0] == pytest.approx((0.3 + 0.5) / 2, rel=1e-14)


def test_axes_are_checked_after_parameter_substitution(tmp_path):
    path = tmp_path / "axis.yaml"
    body = ("name: ax\nparameters: {a: %s}\nlinks:\n  - {joint: revolute, origin: {xyz: [0, 0, 0]}, "
            "axis: [0, 0, a], mass: 1, com: [0.1, 0, 0], inertia: [1, 1, 1]}\n")
    path.write_text(body % 2)
    with pytest.raises(RobotFileError, match="unit vector.*substituted"):
        krondyn.load(path)
    path.write_text(body % 1)
    robot = krondyn.load(path)
    with pytest.raises(RobotFileError, match="unit vector"):
        krondyn.compile(robot.with_parameters(a=2.0), "numpy", cache=False, quiet=True)


@pytest.mark.parametrize("actuator,what", [
    ("{rotor_inertia: -1}", "negative rotor inertia"), ("{viscous: -0.1}", "negative viscous"),
    ("{gear_ratio: 0}", "gear ratio 0"), ("{coulomb: [-0.1, 0.1]}", "Tc\\+"), ("{coulomb: [0.1, 0.2]}", "Tc-"),
    ("{gear_ratio: G, rotor_inertia: J}", "negative rotor inertia")])
@pytest.mark.parametrize("strict", [False, True])
def test_impossible_actuators_are_errors_in_both_modes(tmp_path, actuator, what, strict):
    path = tmp_path / "act.yaml"
    path.write_text("name: act\nconvention: standard\nparameters: {G: 10, J: -1e-4}\nlinks:\n"
                    f"  - {{joint: revolute, a: 1, mass: 1, com: [-0.5, 0, 0], inertia: [1, 1, 1], "
                    f"actuator: {actuator}}}\n")
    with pytest.raises(RobotFileError, match=what):
        krondyn.load(path, strict=strict)


def test_actuator_values_set_later_are_checked_before_compiling():
    with pytest.raises(RobotFileError, match="gear ratio 0"):
        from krondyn.io.robotfile import robot_from_mapping
        robot = robot_from_mapping({"name": "p", "convention": "standard", "parameters": {"G": 5.0},
                                    "links": [{"joint": "revolute", "a": 1, "mass": 1, "com": [-0.5, 0, 0],
                                               "inertia": [1, 1, 1], "actuator": {"gear_ratio": "G"}}]})
        krondyn.compile(robot.with_parameters(G=0.0), "numpy", cache=False, quiet=True)


def test_overflow_and_complex_values_after_substitution_are_errors(tmp_path):
    path = tmp_path / "ov.yaml"
    path.write_text("name: ov\nconvention: standard\nparameters: {L: 1e200}\nlinks:\n"
                    "  - {joint: revolute, a: L*L, mass: 1, com: [0, 0, 0], inertia: [1, 1, 1]}\n")
    with pytest.raises(RobotFileError, match=r"links\[1\]\.a: not finite"):
        krondyn.load(path)
    path.write_text("name: sq\nconvention: standard\nparameters: {x: 2}\nlinks:\n"
                    "  - {joint: revolute, a: sqrt(-x), mass: 1, com: [0, 0, 0], inertia: [1, 1, 1]}\n")
    with pytest.raises(RobotFileError, match="not a real number"):
        krondyn.load(path)


def test_check_fails_on_overflow(tmp_path, capsys):
    path = tmp_path / "heavy.yaml"
    path.write_text("name: heavy\nconvention: standard\nlinks:\n"
                    "  - {joint: revolute, a: 1, mass: 1e308, com: [-3, 0, 0], inertia: [1, 1, 1]}\n")
    assert main(["check", str(path)]) == 1
    out = capsys.readouterr().out
    assert "FAILED" in out and "(ok)" not in out.split("\n")[1]


def _strict_json(text):
    def bad(c):
        raise AssertionError(f"invalid JSON constant {c}")
    return json.loads(text, parse_constant=bad)


def test_eval_json_is_valid_or_an_error(capsys):
    assert main(["eval", "planar2r", "--q", "0.1,0.2", "--qd", "1,2", "--format", "json", "--backend", "numpy",
                 "--quiet"]) == 0
    data = _strict_json(capsys.readouterr().out)
    assert np.shape(data["M"]) == (2, 2)
    assert main(["eval", "planar2r", "--q", "0.1,0.2", "--qd", "1e200,1e200", "--format", "json",
                 "--backend", "numpy", "--quiet"]) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and "not finite" in cap.err


def _write_run(path, model, q, qd, qdd, t):
    from krondyn.ident.identify import Run, write_run
    write_run(path, Run(t=t, q=q, qd=qd, qdd=qdd, tau=model.tau(q, qd, qdd), source=str(path)))


@pytest.fixture(scope="module")
def planar_runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("runs")
    model = krondyn.compile(krondyn.load("planar2r"), "numpy", cache=False, quiet=True)
    N = 200
    t = np.linspace(0, 2, N)
    z = np.zeros((N, 2))
    _write_run(tmp / "zeros.csv", model, z, z, z, t)
    _write_run(tmp / "const.csv", model, np.full((N, 2), 0.3), z, z, t)
    q = np.column_stack([np.sin(3 * t), np.cos(2 * t)])
    qd = np.column_stack([3 * np.cos(3 * t), -2 * np.sin(2 * t)])
    qdd = np.column_stack([-9 * np.sin(3 * t), -4 * np.cos(2 * t)])
    _write_run(tmp / "clean.csv", model, q, qd, qdd, t)
    return tmp


@pytest.mark.parametrize("data", ["zeros", "const"])
@pytest.mark.parametrize("extra", [[], ["--no-consistent"]])
def test_identify_on_rank_deficient_data_is_a_one_line_error(planar_runs, capsys, data, extra):
    assert main(["identify", "planar2r", "--data", str(planar_runs / f"{data}.csv")] + extra) == 2
    err = capsys.readouterr().err
    assert "excites only" in err and len(err.strip().splitlines()) == 1


def test_identify_exit_zero_only_when_the_consistent_fit_meets_its_constraints(planar_runs, capsys):
    rc = main(["identify", "planar2r", "--data", str(planar_runs / "clean.csv"), "--format", "json"])
    cap = capsys.readouterr()
    rep = _strict_json(cap.out)
    eig_ok = all(min(link["inertia_eigenvalues"]) >= -1e-9 * max(map(abs, link["inertia_eigenvalues"]))
                 and link["mass"] > 0 for link in rep["consistent"]["links"])
    assert (rc == 0) == (rep["consistent"]["fit"]["success"] and eig_ok)
    if rc:
        assert rc == 1 and "consistent fit failed" in cap.err
    # the fit's own check of its result
    from krondyn.ident.identify import _violations, link_lmi
    from krondyn.ident.regressor import regressor
    reg = regressor(krondyn.load("planar2r"))
    blocks = [(np.arange(10 * i, 10 * i + 10), np.array([link_lmi(e) for e in np.eye(10)])) for i in range(2)]
    x = np.zeros(reg.p)
    x[0] = 1.0                                         # link 1: mass 1, zero inertia: not positive definite
    assert _violations(reg, blocks, [], x)


# --------------------------------------------------------------------------- tracebacks → one line

def test_output_to_bad_places_is_one_line(tmp_path, planar_runs, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    adir = tmp_path / "adir"
    adir.mkdir()
    cases = [
        ["export", "planar2r", "--lang", "python", "--output", "/proc/nope", "--quiet"],
        ["export", "planar2r", "--lang", "c", "--output", str(blocker), "--quiet"],
        ["export", "planar2r", "--lang", "c", "--output", str(blocker / "sub"), "--quiet"],
        ["identify", "planar2r", "--data", str(planar_runs / "clean.csv"), "--no-consistent",
         "--output", str(blocker)],
        ["identify", "planar2r", "--data", str(planar_runs / "clean.csv"), "--no-consistent",
         "--output", "/proc/nope/x"],
        ["simulate", "planar2r", "--controller", "pd-gravity", "--duration", "0.01", "--output", str(blocker),
         "--quiet"],
        ["simulate", "planar2r", "--controller", "pd-gravity", "--duration", "0.01", "--output", "/proc/nope",
         "--quiet"],
    ]
    for argv in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.startswith("krondyn: error: --output") and len(err.strip().splitlines()) == 1, (argv, err)
    # an existing directory and an existing report in it are fine: the report is replaced (atomically)
    (adir / "report.json").write_text("old")
    assert main(["identify", "planar2r", "--data", str(planar_runs / "clean.csv"), "--no-consistent",
                 "--output", str(adir)]) == 0
    capsys.readouterr()
    assert _strict_json((adir / "report.json").read_text())["robot"] == "planar2r"


def test_the_cli_boundary_catches_os_errors(monkeypatch, capsys):
    import krondyn.cli.robots as robots_cmd

    def boom(args):
        raise PermissionError(errno.EACCES, "Permission denied", "/some/where")
    monkeypatch.setattr(robots_cmd, "run", boom)
    assert main(["robots"]) == 2
    assert capsys.readouterr().err == "krondyn: error: /some/where: Permission denied\n"


def test_unknown_xml_encoding_is_one_line(tmp_path):
    path = tmp_path / "enc.urdf"
    path.write_bytes(b'<?xml version="1.0" encoding="klingon"?><robot name="x"><link name="a"/></robot>')
    with pytest.raises(RobotFileError, match="unknown XML encoding"):
        krondyn.load(path)


def test_simulate_massless_tip_on_pinocchio_and_radau_overflow_report_failure(tmp_path, capsys):
    pytest.importorskip("pinocchio")
    path = tmp_path / "massless.yaml"
    path.write_text("name: massless-tip\nconvention: standard\nlinks:\n"
                    "  - {joint: revolute, a: 0.5, mass: 1, com: [-0.25, 0, 0], inertia: [0.01, 0.01, 0.01]}\n"
                    "  - {joint: revolute, a: 0.5, mass: 0, com: [0, 0, 0], inertia: [0, 0, 0]}\n")
    assert main(["simulate", str(path), "--controller", "pd-gravity", "--plant", "pinocchio", "--duration", "0.1",
                 "--output", str(tmp_path / "o1"), "--quiet"]) == 1
    assert "simulation stopped" in capsys.readouterr().err
    # the command line now refuses such a start before any work (|q0| <= 1e6, cli/bounds.py); the
    # integrator's overflow is still reported as a stopped run through the Python API
    assert main(["simulate", "planar2r", "--controller", "computed-torque", "--method", "Radau", "--q0",
                 "1e200,0", "--duration", "0.1", "--output", str(tmp_path / "o2"), "--quiet"]) == 2
    assert "--q0: value 1 (1e+200) is beyond +-1e+06" in capsys.readouterr().err
    model = krondyn.compile(krondyn.load("planar2r"), quiet=True)
    res = krondyn.simulate(model, lambda t, q, qd: -400.0 * q - 40.0 * qd, (0, 0.1), [1e200, 0], [0, 0],
                           method="Radau")
    assert not res.success and res.message.startswith("simulation stopped")


@pytest.mark.parametrize("argv", [
    ["simulate", "planar2r", "--controller", "pd-gravity", "--sample", "1e-9", "--output", "x"],
    ["simulate", "planar2r", "--controller", "pd-gravity", "--duration", "1e300", "--output", "x"],
    ["regressor", "planar2r", "--q", "0,0", "--seed", "-1"],
    ["regressor", "planar2r", "--q", "0,0", "--samples", "1e9"],
    ["check", "planar2r", "--states", "1000000000"],
    ["identify", "planar2r", "--data", "x.csv", "--samples", "1000000000"],
])
def test_out_of_range_options_are_one_line_errors(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        rc = main(argv)
    except SystemExit as exc:           # argparse's usage error
        rc = exc.code
    assert rc == 2
    err = capsys.readouterr().err
    assert err.startswith("krondyn: error:")
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "x").exists()


def test_a_manifest_without_a_key_is_rebuilt(tmp_path):
    robot = krondyn.load("planar2r")
    m1 = krondyn.compile(robot, "numpy", cache_dir=tmp_path, quiet=True)
    manifest = Path(m1.info["path"]) / "manifest.json"
    data = json.loads(manifest.read_text())
    del data["module"]
    manifest.write_text(json.dumps(data))
    m2 = krondyn.compile(robot, "numpy", cache_dir=tmp_path, quiet=True)
    assert m2.info["cache"] == "built"
    assert np.array_equal(m1.M(np.array([0.1, 0.2])), m2.M(np.array([0.1, 0.2])))


@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EROFS])
def test_an_unwritable_cache_builds_in_a_temporary_directory(tmp_path, monkeypatch, code):
    from krondyn.codegen import CacheWarning, cache

    real = cache.new_build_dir

    def full(root):
        if Path(root) == tmp_path:
            raise OSError(code, os.strerror(code), str(root))
        return real(root)
    monkeypatch.setattr(cache, "new_build_dir", full)
    robot = krondyn.load("planar2r")
    with pytest.warns(CacheWarning, match=os.strerror(code)):
        model = krondyn.compile(robot, "numpy", cache_dir=tmp_path, quiet=True)
    assert model.info["cache"] == "off"
    ref = krondyn.compile(robot, "numpy", cache=False, quiet=True)
    assert np.array_equal(model.M(np.array([0.1, 0.2])), ref.M(np.array([0.1, 0.2])))


# --------------------------------------------------------------------------- files

def test_export_does_not_follow_a_planted_symlink(tmp_path):
    from krondyn.codegen.export import export
    victim = tmp_path / "victim"
    victim.write_text("precious")
    out = tmp_path / "out"
    out.mkdir()
    for name in ("planar2r.py.tmp", ".planar2r.py.tmp"):
        (out / name).symlink_to(victim)
    export(krondyn.load("planar2r"), "python", out, quiet=True)
    assert victim.read_text() == "precious"
    assert (out / "planar2r.py").is_file() and not (out / "planar2r.py").is_symlink()
    # a symlink at the target itself is replaced, not written through
    (out / "planar2r.py").unlink()
    (out / "planar2r.py").symlink_to(victim)
    export(krondyn.load("planar2r"), "python", out, quiet=True)
    assert victim.read_text() == "precious" and not (out / "planar2r.py").is_symlink()


def test_cache_counts_and_clears_leftovers_and_reports_failures(tmp_path, monkeypatch, capsys):
    krondyn.compile(krondyn.load("planar2r"), "numpy", cache_dir=tmp_path, quiet=True)
    left = tmp_path / "tmp-killedbuild"
    left.mkdir()
    (left / "kd_kernels_0.c").write_bytes(b"x" * 50_000)
    assert main(["cache", "info", "--cache-dir", str(tmp_path), "--format", "json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["leftovers"] == 1 and info["leftover_size"] == 50_000 and info["size"] >= 50_000
    from krondyn.codegen import cache
    monkeypatch.setattr(cache.shutil, "rmtree", lambda *a, **k: None)     # as on a read-only cache
    assert main(["cache", "clear", "--cache-dir", str(tmp_path), "--format", "json"]) == 1
    res = json.loads(capsys.readouterr().out)
    assert res["removed"] == 0 and res["leftovers_removed"] == 0 and res["failed"] == 2
    monkeypatch.undo()
    assert main(["cache", "clear", "--cache-dir", str(tmp_path), "--format", "json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["leftovers_removed"] >= 1 and res["failed"] == 0
    assert not any(tmp_path.iterdir())


def test_every_krondyn_exception_is_a_krondyn_error():
    import importlib
    import inspect
    import pkgutil
    found = []
    for info in pkgutil.walk_packages(krondyn.__path__, "krondyn."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if (inspect.isclass(obj) and issubclass(obj, Exception) and not issubclass(obj, Warning)
                    and obj.__module__ == module.__name__
                    and not name.startswith("_")):
                found.append(obj)
                assert issubclass(obj, KrondynError), obj
    assert len(found) >= 10
    from krondyn.errors import OptionError
    with pytest.raises(OptionError, match="method"):
        krondyn.kinematics(krondyn.load("planar2r"), method="magic")
    model = krondyn.compile(krondyn.load("paper-3link"), "numpy", free=["g"], cache=False, quiet=True)
    with pytest.raises(KrondynError, match="params"):
        model.with_params([1.0, 2.0])
