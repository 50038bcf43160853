"""The compact closed form of `derive` (krondyn/symbolic/printing.py, krondyn/cli/derive.py).

Exactness is checked without parsing any printed text: the compact form is built from
SymEngine expressions, its definitions are substituted back and the difference to the
model's entries expands to 0 (small arms, symbolic parameters); on the Panda the
definitions are evaluated in order by a small evaluator over SymEngine trees (written
here) and compared with the compiled model at random states. The printers are checked
against spellings worked out by hand, and the LaTeX is compiled by pdflatex.
"""
import io
import json
import math
import re
import shutil
import subprocess
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
import symengine as se

import krondyn
from krondyn.cli import main
from krondyn.cli.derive import COMPACT_ABOVE_CHARS, parse_entries
from krondyn.symbolic.printing import CompactForm, Entry, compact_form, latex_expr, latex_lines, text_expr


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def everything(n):
    return ([("M", (i, j)) for i in range(n) for j in range(n)] + [("C", (i, j)) for i in range(n) for j in range(n)]
            + [("g", (i,)) for i in range(n)])


def reference(dyn, quantity, index):
    m = getattr(dyn, quantity)
    return m[index[0], index[1] if len(index) == 2 else 0]


# -- exact: definitions substituted back give the model's entries -------------------------------

@pytest.mark.parametrize("name", ["planar2r", "paper-3link"])
def test_compact_form_substituted_back_is_the_model_exactly(name):
    model = krondyn.derive(krondyn.load(name))          # symbolic parameters: no floats anywhere
    dyn = model.dynamics
    form = compact_form(dyn, everything(model.n))
    assert form.subexpressions > 0 and form.derivatives
    # C goes through (52): its entries use only the dM names and the rates, no x and no q
    dnames = {s for s, _ in form.derivatives}
    for e in form.entries:
        if e.quantity == "C":
            assert e.expr.free_symbols <= dnames | {se.Symbol(f"qd{k + 1}") for k in range(model.n)}
    # each derivative is the model's dM/dq entry; each entry the model's
    back = form.substituted()
    values = {}
    for sym, expr in form.definitions:
        values[sym] = expr.xreplace(values)
    n = model.n
    for sym, (i, j, k) in form.derivatives:
        assert se.expand(values[sym] - dyn.dM_dq[i, j * n + k]) == 0
    for e in form.entries:
        assert se.expand(back[(e.quantity, e.index)] - reference(dyn, e.quantity, e.index)) == 0, (e.quantity, e.index)
    # and every nonzero derivative C needs is named
    for i in range(n):
        for j in range(i, n):
            for k in range(n):
                if dyn.dM_dq[i, j * n + k] != 0:
                    assert any(t == (i, j, k) for _, t in form.derivatives)


def test_compact_extras_and_christoffel_are_exact():
    model = krondyn.derive(krondyn.load("planar2r"))
    dyn = model.dynamics
    extras = [("J_T0_2", model.J_T0_i[1].se), ("T_0_tool", model.T_0_tool.se), ("P", dyn.P)]
    form = compact_form(dyn, [("M", (0, 1)), ("g", (1,))], extras=extras, christoffel=True, derivatives_all=True)
    back = form.substituted()
    assert se.expand(back[("M", (0, 1))] - dyn.M[0, 1]) == 0
    assert se.expand(back[("g", (1,))] - dyn.g[1, 0]) == 0
    for i in range(2):
        for j in range(2):
            assert se.expand(back[("C_christoffel", (i, j))] - dyn.C_christoffel[i, j]) == 0
    for r in range(3):
        for c in range(2):
            assert se.expand(back[("J_T0_2", (r, c))] - model.J_T0_i[1].se[r, c]) == 0
    for r in range(4):
        for c in range(4):
            assert se.expand(back[("T_0_tool", (r, c))] - model.T_0_tool.se[r, c]) == 0
    assert se.expand(back[("P", (0,))] - dyn.P) == 0
    assert len(form.derivatives) == sum(dyn.dM_dq[i, j * 2 + k] != 0 for i in range(2) for j in range(i, 2)
                                        for k in range(2))


def _evaluate(e, env, memo):
    """A numeric value of a SymEngine tree: numbers, symbols from *env*, +, *, **, sin, cos."""
    hit = memo.get(e)
    if hit is not None:
        return hit
    if e.is_Number:
        v = float(e)
    elif e.is_Symbol:
        v = env[e]
    elif isinstance(e, se.Add):
        v = math.fsum(_evaluate(a, env, memo) for a in e.args)
    elif isinstance(e, se.Mul):
        v = 1.0
        for a in e.args:
            v *= _evaluate(a, env, memo)
    elif isinstance(e, se.Pow):
        v = _evaluate(e.args[0], env, memo) ** _evaluate(e.args[1], env, memo)
    elif isinstance(e, se.sin):
        v = math.sin(_evaluate(e.args[0], env, memo))
    elif isinstance(e, se.cos):
        v = math.cos(_evaluate(e.args[0], env, memo))
    else:
        raise TypeError(f"unexpected node {type(e).__name__}")
    memo[e] = v
    return v


def _numbers(form, robot, q, qd):
    env = {se.Symbol(k): float(v) for k, v in robot.values.items()}
    env.update({se.Symbol(f"q{i + 1}"): q[i] for i in range(len(q))})
    env.update({se.Symbol(f"qd{i + 1}"): qd[i] for i in range(len(q))})
    memo = {}
    for sym, expr in form.definitions:
        env[sym] = _evaluate(expr, env, memo)
    n = len(q)
    out = {"M": np.zeros((n, n)), "C": np.zeros((n, n)), "g": np.zeros(n)}
    for e in form.entries:
        out[e.quantity][e.index] = _evaluate(e.expr, env, memo)
    return out


@pytest.mark.slow
def test_panda_compact_form_is_the_model_and_matches_the_compiled_model_at_random_states():
    robot = krondyn.load("panda")
    model = krondyn.derive(robot)
    dyn = model.dynamics
    form = compact_form(dyn, everything(7))
    # M, g and every named derivative substituted back are the model's own expression trees
    # (SymEngine's structural equality: the same floats, the same operations)
    back = form.substituted()
    for e in form.entries:
        if e.quantity in ("M", "g"):
            assert back[(e.quantity, e.index)] == reference(dyn, e.quantity, e.index), (e.quantity, e.index)
    names = [s for s, _ in form.derivatives]              # the dM names as entries of their own
    as_entries = CompactForm(form.n, form.definitions, form.derivatives,
                             tuple(Entry("D", (k,), s) for k, s in enumerate(names)), (("D", (len(names), 1)),))
    got = as_entries.substituted()
    for k, (s, (i, j, kk)) in enumerate(form.derivatives):
        assert got[("D", (k,))] == dyn.dM_dq[i, j * 7 + kk], s
    # C, through (52), numerically
    fast = krondyn.compile(robot)
    rng = np.random.default_rng(18)
    for _ in range(3):
        q, qd = rng.uniform(-2, 2, 7), rng.uniform(-2, 2, 7)
        got = _numbers(form, robot, q, qd)
        M, C, g = fast.MCg(q, qd)
        for key, ref in (("M", M), ("C", C), ("g", g)):
            scale = max(1.0, float(np.abs(ref).max()))
            assert np.abs(got[key] - ref).max() <= 1e-11 * scale, key


# -- the printers, against spellings worked out by hand ---------------------------------------------

def test_text_printer_is_exact_and_python_like():
    x, y, q2, qd1 = se.symbols("x y q2 qd1")
    assert text_expr(se.RealDouble(0.1 + 0.2) * x) == "0.30000000000000004*x"     # SymEngine's str: 0.3
    assert text_expr(se.RealDouble(1e-20) + x) == "1e-20 + x"
    assert text_expr(se.Rational(-2, 3) * x * y) == "-(2/3)*x*y"
    assert text_expr(x**-1 * (x + y)**2) == "x**(-1)*(x + y)**2"
    assert text_expr(x**se.Rational(1, 2)) == "x**(1/2)"
    assert text_expr(se.sin(q2)**2 - x) == "sin(q2)**2 - x"                      # natural order of the terms
    assert text_expr(-x * (y - 1)) == "-x*(-1 + y)"
    assert text_expr(qd1 * x) == "qd1*x"                                         # rates first
    assert text_expr(se.Integer(0)) == "0"
    # a term -1*(a sum) that substituting the x's left undistributed keeps its parentheses
    assert text_expr(y + se.Mul(-1, x - 2 * q2)) == "-(-2*q2 + x) + y"
    assert latex_expr(y + se.Mul(-1, x - 2 * q2)) == "-(-2 q_{2} + x) + y"


def test_latex_printer_hand_spellings():
    x1, x2, x10, q2, qd3, m2 = se.symbols("x1 x2 x10 q2 qd3 m2")
    d = se.Symbol("dM_1_2_3")
    assert latex_expr(x10 + x2) == "x_{2} + x_{10}"                               # natural order
    assert latex_expr(se.cos(q2)**2 * m2) == r"m_{2} \cos^{2}(q_{2})"
    assert latex_expr(se.Rational(1, 2) * qd3 * d) == r"\frac{1}{2} \dot{q}_{3} \partial_{3} M_{1,2}"
    assert latex_expr(x1 / (2 * x2)) == r"\frac{x_{1}}{2 x_{2}}"
    assert latex_expr(se.RealDouble(2.5e-7) * x1) == r"2.5 \cdot 10^{-7} x_{1}"
    assert latex_expr(se.Symbol("I3zz") - se.Symbol("alpha")) == r"I_{3zz} - \alpha"
    assert latex_expr(se.Symbol("m_link")) == r"\mathrm{m\_link}"
    # long sums break only outside braces
    long = sum((se.Symbol(f"x{k}") * se.Symbol(f"x{k + 1}") for k in range(1, 40)), se.Integer(0))
    lines = latex_lines(long / (1 + x1**2) + long, width=40)
    assert len(lines) > 3
    for line in lines:
        assert line.count("{") == line.count("}")


# -- the command line ---------------------------------------------------------------------------------

def test_small_arms_keep_the_full_form_and_big_ones_switch():
    code, out, err = run(["derive", "paper-3link"])
    assert code == 0 and "compact form" not in out and not re.search(r"^x1 = ", out, re.M)
    assert re.search(r"^M\[1,1\] = ", out, re.M) and re.search(r"^C\[3,3\] = ", out, re.M)
    code, out, err = run(["derive", "puma560"])
    assert "krondyn: note: the full closed form is over 200 k characters; printing the compact form" in err
    assert code == 0 and "# compact form:" in out and re.search(r"^x1 = ", out, re.M)
    assert re.search(r"^dM_1_1_2 = ", out, re.M) and "by eq. (52)" in out
    assert len(out) < 200_000
    code, out, err = run(["derive", "paper-3link", "--cse"])
    assert code == 0 and re.search(r"^x1 = ", out, re.M)
    assert COMPACT_ABOVE_CHARS < 4_000_000


def test_cli_text_and_json_print_the_compact_form_built_from_symengine():
    model = krondyn.derive(krondyn.load("planar2r"))
    form = compact_form(model.dynamics, everything(2))
    code, out, _ = run(["derive", "planar2r", "--cse"])
    assert code == 0
    lines = [line for line in out.splitlines() if not line.startswith("#")]
    expected = [f"{s} = {text_expr(e)}" for s, e in form.definitions]
    expected += [f"{e.quantity}[{','.join(str(i + 1) for i in e.index)}] = {text_expr(e.expr)}"
                 for e in form.entries if not (e.quantity == "M" and e.index[1] < e.index[0])]
    assert lines == expected
    code, out, _ = run(["derive", "planar2r", "--cse", "--format", "json"])
    data = json.loads(out)
    assert data["form"] == "compact" and data["definitions"] == [[str(s), text_expr(e)] for s, e in form.definitions]
    assert data["derivatives"] == {str(s): [i + 1, j + 1, k + 1] for s, (i, j, k) in form.derivatives}
    by = {(e.quantity, e.index): text_expr(e.expr) for e in form.entries}
    assert data["M"] == [[by[("M", (i, j))] for j in range(2)] for i in range(2)]
    assert data["C"] == [[by[("C", (i, j))] for j in range(2)] for i in range(2)]
    assert data["g"] == [by[("g", (i,))] for i in range(2)]
    assert "eq. (52)" in data["C_formula"]


def test_entries_prints_only_the_chosen_ones():
    code, out, _ = run(["derive", "paper-3link", "--entries", "M[2,3],g"])
    assert code == 0
    body = [line.split(" = ")[0] for line in out.splitlines() if not line.startswith("#")]
    assert body == ["M[2,3]", "g[1]", "g[2]", "g[3]"]
    code, out, _ = run(["derive", "panda", "--quiet", "--entries", "C[2,3], M[7,1]"])
    assert code == 0 and re.search(r"^C\[2,3\] = \(1/2\)\*", out, re.M) and re.search(r"^M\[7,1\] = ", out, re.M)
    assert not re.search(r"^(C\[1,1\]|g\[1\]|M\[1,1\]) = ", out, re.M)
    code, out, _ = run(["derive", "planar2r", "--entries", "g[2],M", "--format", "json"])
    data = json.loads(out)
    assert set(data) == {"g[2]", "M"} and len(data["M"]) == 2


@pytest.mark.parametrize("text,needle", [
    ("M[0,1]", "'M[0,1]' is out of range (M is 3x3, indices 1..3)"),
    ("M[4,1]", "'M[4,1]' is out of range"),
    ("X", "bad item 'X'"),
    ("M[1]", "bad item 'M[1]' (M takes two indices, M[i,j])"),
    ("g[1,2]", "bad item 'g[1,2]' (g takes one index, g[i])"),
    ("M[1,1],,g", "bad item ''"),
    ("M[1,1", "bad item 'M[1,1'"),
    ("", "bad item ''"),
])
def test_bad_entries_are_one_line_errors_naming_the_item(text, needle):
    code, out, err = run(["derive", "paper-3link", "--entries", text])
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "--entries" in err and needle in err, err


def test_parse_entries_is_bounded_and_one_based():
    assert parse_entries("C[3,1],g[2]", 3) == [("C", (2, 0)), ("g", (1,))]
    with pytest.raises(krondyn.KrondynError, match="more than 1000 items"):
        parse_entries(",".join(["g"] * 5000), 3)


def test_option_conflicts_and_the_full_form_limit():
    code, _, err = run(["derive", "planar2r", "--standalone"])
    assert code == 2 and "--standalone: only with --format latex" in err
    code, _, err = run(["derive", "planar2r", "--simplify", "--cse"])
    assert code == 2 and "--cse" in err
    code, out, err = run(["derive", "panda", "--quiet", "--no-cse"])
    assert code == 2 and out == "" and "over 4 M characters" in err and "--entries" in err
    assert len(err.strip().splitlines()) == 1


def test_names_that_collide_with_the_robot_parameters_get_another_prefix(tmp_path):
    from pathlib import Path
    text = (Path(krondyn.__file__).parent / "robots" / "planar2r.yaml").read_text()
    text = re.sub(r"\bw\b", "x1", text)                 # the bar width is now called x1
    path = tmp_path / "arm.yaml"
    path.write_text(text)
    robot = krondyn.load(str(path))
    model = krondyn.derive(robot)
    form = compact_form(model.dynamics, everything(2))
    names = {str(s) for s, _ in form.definitions}
    assert "x1" not in names and "x_1" in names
    from krondyn.symbolic.printing import latex_symbol
    assert latex_symbol("x1", x_prefix="x_") == "x_{1}" and latex_symbol("x_1", x_prefix="x_") == r"\bar{x}_{1}"
    code, out, _ = run(["derive", str(path), "--cse", "--format", "latex"])
    assert code == 0 and r"\bar{x}_{1} &= " in out and "x_{1}" in out
    back = form.substituted()
    for e in form.entries:
        assert se.expand(back[(e.quantity, e.index)] - reference(model.dynamics, e.quantity, e.index)) == 0


def test_progress_stages_cover_the_printing():
    stages = []
    model = krondyn.derive(krondyn.load("panda"))
    from krondyn.symbolic.printing import compact_text
    form = compact_form(model.dynamics, everything(7), progress=lambda s, f=None: stages.append(s))
    compact_text(["panda"], form, {"M", "C", "g"}, progress=lambda s, f=None: stages.append(s))
    assert "common subexpressions" in stages and any(s.startswith("printing definitions") for s in stages)
    assert sum(s.startswith("printing definitions") for s in stages) >= form.subexpressions // 256


# -- pdflatex -------------------------------------------------------------------------------------------

PDFLATEX = shutil.which("pdflatex")


@pytest.mark.skipif(PDFLATEX is None, reason="pdflatex missing (Debian: texlive-latex-base)")
@pytest.mark.parametrize("argv", [["planar2r", "--cse", "--include", "J_T,fk,P,dM_dq,Christoffel"],
                                  ["paper-3link"], ["paper-3link", "--simplify"],
                                  ["paper-3link", "--numeric", "--entries", "M[2,2],C[1,2],g"]])
def test_standalone_latex_compiles_with_pdflatex(tmp_path, argv):
    code, out, _ = run(["derive", *argv, "--quiet", "--format", "latex", "--standalone"])
    assert code == 0 and out.startswith("%") and "\\documentclass" in out and out.rstrip().endswith("\\end{document}")
    tex = tmp_path / "model.tex"
    tex.write_text(out)
    proc = subprocess.run([PDFLATEX, "-no-shell-escape", "-interaction=nonstopmode", "-halt-on-error", tex.name],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    log = (tmp_path / "model.log").read_text(errors="replace")
    assert proc.returncode == 0, log[-2000:]
    assert (tmp_path / "model.pdf").stat().st_size > 1000
    assert "Overfull \\hbox" not in log                  # long equations are broken over lines


def test_latex_fragment_names_its_needs_and_hostile_names_stay_in_comments(tmp_path):
    code, out, _ = run(["derive", "planar2r", "--cse", "--format", "latex"])
    assert code == 0 and "\\allowdisplaybreaks" in out.splitlines()[2] and "\\begin{align*}" in out
    from krondyn.symbolic.printing import latex_comment
    assert latex_comment("arm^^Jinput{x}\\end") == "arm****Jinputxend"
