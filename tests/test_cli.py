"""The command line: derive formats, robots, check, and the examples run."""
import io
import json
import runpy
import subprocess
import sys
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import sympy as sp

import krondyn
from krondyn.cli import main
from engines import PinocchioRef, assert_close, dh_numbers, pinocchio_from_dh

ROOT = Path(__file__).parents[1]


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def test_derive_json_entries_are_parsable_expressions_with_file_names():
    code, out, _ = run(["derive", "paper-3link", "--format", "json"])
    assert code == 0
    data = json.loads(out)
    assert set(data) == {"M", "C", "g"}
    assert len(data["M"]) == 3 and all(len(r) == 3 for r in data["M"]) and len(data["g"]) == 3
    M22 = sp.sympify(data["M"][1][1])   # the test may parse its own output; krondyn never does
    assert {str(s) for s in M22.free_symbols} >= {"l1", "m3", "r2", "I3zz", "q3"}
    assert "**" in data["M"][0][0]


def test_derive_numeric_json_matches_pinocchio():
    code, out, _ = run(["derive", "paper-3link", "--format", "json", "--numeric"])
    data = json.loads(out)
    q = np.array([0.3, -0.5, 1.1])
    qd = np.array([0.7, -0.2, 0.4])
    subs = {**{f"q{i + 1}": q[i] for i in range(3)}, **{f"qd{i + 1}": qd[i] for i in range(3)}}
    M = np.array([[float(sp.sympify(e).subs(subs)) for e in row] for row in data["M"]])
    C = np.array([[float(sp.sympify(e).subs(subs)) for e in row] for row in data["C"]])
    g = np.array([float(sp.sympify(e).subs(subs)) for e in data["g"]])
    ref = PinocchioRef(pinocchio_from_dh(*dh_numbers(krondyn.load("paper-3link"))))
    assert_close(M, ref.M(q), what="M")
    assert_close(C, ref.C(q, qd), what="C")
    assert_close(g, ref.g(q), what="g")


def test_derive_latex_and_extras():
    code, out, _ = run(["derive", "planar2r", "--format", "latex", "--include", "J_T,J_R,omega,dM_dq"])
    assert code == 0
    for name in [r"\mathbf{M} =", r"\mathbf{J}_{T_{1}}^{0}", r"\mathbf{J}_{R_{2}}", r"\boldsymbol{\omega}_{2}",
                 r"\frac{\partial \mathbf{M}}{\partial \mathbf{q}}"]:
        assert name in out
    code, _, err = run(["derive", "planar2r", "--include", "bogus"])
    assert code == 2 and "--include: unknown item 'bogus'" in err


def test_eval_json_matches_pinocchio():
    q, qd, qdd = [0.1, -0.4, 0.9], [0.5, 0.2, -1.0], [1.0, -2.0, 0.5]
    code, out, _ = run(["eval", "paper-3link", "--q", ",".join(map(str, q)), "--qd", ",".join(map(str, qd)),
                        "--qdd", ",".join(map(str, qdd)), "--format", "json"])
    assert code == 0
    data = json.loads(out)
    ref = PinocchioRef(pinocchio_from_dh(*dh_numbers(krondyn.load("paper-3link"))))
    q, qd, qdd = map(np.array, (q, qd, qdd))
    assert_close(data["M"], ref.M(q), what="M")
    assert_close(data["C"], ref.C(q, qd), what="C")
    assert_close(data["g"], ref.g(q), what="g")
    assert_close(data["tau"], ref.tau(q, qd, qdd), what="tau")


def test_eval_accepts_constant_expressions_in_states():
    code, out, _ = run(["eval", "planar2r", "--q", "pi/2,-pi/4", "--format", "json"])
    assert code == 0 and len(json.loads(out)["g"]) == 2


def test_robots_lists_every_builtin():
    code, out, _ = run(["robots", "--format", "json"])
    rows = json.loads(out)
    assert {r["name"] for r in rows} >= {"paper-3link", "planar2r", "puma560", "stanford", "panda"}
    stanford = next(r for r in rows if r["name"] == "stanford")
    assert stanford["joints"][2] == "P" and stanford["dof"] == 6


def test_check_command():
    code, out, _ = run(["check", "paper-3link", "--states", "5"])
    assert code == 0 and "Mdot - 2C skew (eq. 55;" in out and "FAILED" not in out


def test_console_script_and_module_entry_point():
    proc = subprocess.run([sys.executable, "-m", "krondyn", "robots"], capture_output=True, text=True)
    assert proc.returncode == 0 and "paper-3link" in proc.stdout


def test_examples_run(capsys, monkeypatch):
    # the optimal-control examples (casadi_*, jax_*) run in tests/test_casadi_backend.py
    # and tests/test_jax_backend.py (shortened, and in full as slow tests)
    for path in sorted((ROOT / "examples").glob("*.py")):
        if path.name.startswith(("casadi_", "jax_")):
            continue
        monkeypatch.setattr(sys, "argv", [str(path)])      # as run from a shell, without arguments
        runpy.run_path(str(path), run_name="__main__")
    assert "M22 =" in capsys.readouterr().out


def test_import_is_cheap():
    code = "import sys, krondyn; bad = [m for m in ('scipy', 'matplotlib', 'pinocchio', 'mujoco', 'jax', 'casadi') if m in sys.modules]; print(bad)"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.stdout.strip() == "[]", proc.stdout + proc.stderr
