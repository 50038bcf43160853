"""Bounded, validated inputs on the newer surfaces (docs/security.md, "Options, numbers and
text on the newer surfaces"): one test per class of hole.

The values asserted come from closed forms derived by hand (the eigenvalues of a 3×3
tensor, a one-link inertia), from Python's exact ``fractions``, from an independent
CommonMark renderer (markdown-it-py) and from matplotlib itself.
"""
import contextlib
import io
import json
import math
import time
import warnings
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import yaml

import krondyn
from krondyn.cli import main
from krondyn.errors import KrondynError, LimitError, NonFiniteError, RobotFileError

from hostile import HOSTILE


def cli(argv, cwd=None):
    """(exit status, stdout, stderr) of the command line, in-process; usage errors included."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            rc = main(argv)
        except SystemExit as exc:
            rc = exc.code
    return rc, out.getvalue(), err.getvalue()


def one_line_error(rc, err, *needles):
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("krondyn: error:"), err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


def two_link(tmp_path, name="arm", **extra) -> Path:
    doc = {"name": name, "convention": "standard",
           "links": [{"joint": "revolute", "a": 0.5, "mass": 1.0, "com": [-0.25, 0, 0], "inertia": [0.01, 0.02, 0.03]},
                     {"joint": "revolute", "a": 0.4, "mass": 0.5, "com": [-0.2, 0, 0], "inertia": [0.01, 0.02, 0.03]}]}
    doc.update(extra)
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(doc, allow_unicode=True), encoding="utf-8")
    return path


# --------------------------------------------------------------------------- excite (item 6)

@pytest.mark.parametrize("options,needle", [
    (["--seed", "-1"], "--seed: must be from 0 to 4294967295"),
    (["--harmonics", "20000"], "--harmonics: must be from 1 to 100"),
    (["--rate", "1e9"], "--rate: must be from"),
    (["--duration", "1e6"], "--rate: 1e+06 s at 100 Hz is more than 1000000 samples"),
    (["--duration", "1e-300"], "--duration: must be from 0.001"),
    (["--base-frequency", "1e300"], "--base-frequency: must be from"),
    (["--base-frequency", "1e-300"], "--base-frequency: must be from"),
    (["--random", "100000000"], "--random: must be from 1 to 100000"),
    (["--duration", "1000", "--base-frequency", "1000"], "--rate: 100 Hz does not resolve the trajectory"),
    (["--time-limit", "1e300"], "--time-limit: must be from"),
    (["--duration", "١"], "ASCII digits"),
])
def test_excite_options_are_bounded_before_any_work(tmp_path, options, needle):
    t0 = time.monotonic()
    argv = ["excite", "planar2r", "--duration", "2", "--output", str(tmp_path / "x.csv"), "--quiet"]
    rc, out, err = cli(argv + options)
    one_line_error(rc, err, needle)
    assert time.monotonic() - t0 < 5 and not (tmp_path / "x.csv").exists()


def test_excite_bounds_its_work_and_says_what_it_wrote(tmp_path):
    robot = krondyn.load("planar2r")
    # many random trajectories: the time limit covers them too
    t0 = time.monotonic()
    ex = krondyn.excite(robot, duration=2.0, harmonics=2, random=100_000, time_limit=1.0)
    assert time.monotonic() - t0 < 15 and len(ex.random_conditions) < 100_000
    # a long trajectory of a high base frequency: the limits are checked on one period only,
    # and they hold everywhere (sampled here over the whole duration)
    ex = krondyn.excite(robot, duration=1000.0, harmonics=2, base_frequency=10.0, random=2, time_limit=3.0)
    t = np.linspace(0, 1000.0, 200_001)
    q, qd, qdd = ex.trajectory.sample(t)
    lim = ex.limits
    assert np.all(q >= lim.lower - 1e-9) and np.all(q <= lim.upper + 1e-9)
    assert np.all(np.abs(qd) <= lim.velocity + 1e-9) and np.all(np.abs(qdd) <= lim.acceleration + 1e-9)
    # the constraint matrix has a bound, checked before it is built
    with pytest.raises(LimitError, match="constraint matrix"):
        krondyn.excite(krondyn.load("panda"), duration=100.0, harmonics=100, base_frequency=0.5, time_limit=1.0)
    # the command line says what it wrote (the plot too) and never calls a kept best point a failure
    rc, out, err = cli(["excite", "planar2r", "--duration", "2", "--harmonics", "2", "--random", "2", "--time-limit",
                        "2", "--output", str(tmp_path / "x.csv"), "--plot", str(tmp_path / "x.png"), "--quiet"])
    assert rc == 0, err
    assert f"wrote {tmp_path / 'x.csv'} and {tmp_path / 'x.png'}" in out
    assert (tmp_path / "x.png").read_bytes()[:4] == b"\x89PNG"
    assert "Inequality constraints incompatible," not in out


def test_excite_refuses_a_trajectory_that_excites_nothing(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text("name: tiny\nconvention: standard\nlinks:\n"
                    "  - {joint: revolute, a: 0.5, mass: 1, com: [-0.25, 0, 0], inertia: [0.01, 0.02, 0.03],\n"
                    "     limits: {position: [0, 5e-324]}}\n"
                    "  - {joint: revolute, a: 0.4, mass: 1, com: [-0.2, 0, 0], inertia: [0.01, 0.02, 0.03]}\n")
    rc, out, err = cli(["excite", str(path), "--duration", "2", "--random", "2", "--time-limit", "2",
                        "--output", str(tmp_path / "x.csv"), "--quiet"])
    one_line_error(rc, err, "joint 1's position limits [0, 4.94066e-324] leave no room to move")
    assert not (tmp_path / "x.csv").exists()


# --------------------------------------------------------------------------- simulate (item 7)

@pytest.mark.parametrize("options,needle", [
    (["--kp", "1e308", "--kd", "1e308"], "--kp: a gain of magnitude above 1e+09"),
    (["--kp", "1,2,3"], "--kp: expected one value or 2"),
    (["--rtol", "1e-300"], "--rtol: expected a number >= 1e-13"),
    (["--atol", "1e-300"], "--atol: expected a number >= 1e-16"),
    (["--sample", "1e-6", "--duration", "1"], "more than 100000 samples"),
    (["--max-seconds", "0"], "--max-seconds"),
    (["--duration", "٢"], "ASCII digits"),
    # found by the options fuzz: a start this far out overflowed the errors in summary.json (Infinity)
    (["--q0", "0,-4.45956e+248"], "--q0: value 2 (-4.45956e+248) is beyond +-1e+06"),
    (["--qd0", "1e7,0"], "--qd0: value 1 (1e+07) is beyond +-1e+06"),
])
def test_simulate_options_are_bounded_before_any_work(tmp_path, options, needle):
    t0 = time.monotonic()
    rc, out, err = cli(["simulate", "planar2r", "--controller", "computed-torque", "--output", str(tmp_path / "s"),
                        "--quiet", *options])
    one_line_error(rc, err, needle)
    assert time.monotonic() - t0 < 5
    assert not (tmp_path / "s").exists() or not any((tmp_path / "s").iterdir())


def test_summary_json_refuses_an_overflow():
    from krondyn.io.files import json_text
    assert json.loads(json_text({"e": [1.5, -2.0]}, "s.json")) == {"e": [1.5, -2.0]}
    for bad in (math.inf, -math.inf, math.nan):
        with pytest.raises(NonFiniteError, match="s.json: a result is not finite"):
            json_text({"e": [0.0, bad]}, "s.json")


def test_simulate_stops_at_its_wall_time_budget(tmp_path):
    # the stiffest gains allowed: DOP853 crawls; the budget ends the run with what was done, exit 1
    t0 = time.monotonic()
    rc, out, err = cli(["simulate", "planar2r", "--controller", "computed-torque", "--kp", "1e9", "--kd", "1e3",
                        "--duration", "2", "--output", str(tmp_path / "s"), "--quiet", "--max-seconds", "1"])
    assert rc == 1 and "gave up after 1 s of computing" in err, err
    assert time.monotonic() - t0 < 60
    assert (tmp_path / "s" / "summary.json").exists()


# --------------------------------------------------------------------------- overflow (item 8)

def test_results_that_overflow_are_errors_not_nan_or_oo(tmp_path):
    rc, out, err = cli(["regressor", "planar2r", "--q", "0.1,0.2", "--set", "m2=1e308", "--format", "json", "--quiet"])
    one_line_error(rc, err, "not finite")
    assert out == ""
    rc, out, err = cli(["regressor", "stanford", "--q", "0,0,1e300,0,0,0", "--qd", "1,1,1,1,1,1", "--format", "json",
                        "--quiet"])
    one_line_error(rc, err, "not finite")
    rc, out, err = cli(["derive", "planar2r", "--numeric", "--set", "m2=1e308", "--quiet"])
    one_line_error(rc, err, "C[1,1]", "overflow")
    assert "oo" not in out
    # just below the overflow the closed form prints (M11 of planar2r has the term m2 (a1² + ...))
    rc, out, err = cli(["derive", "planar2r", "--numeric", "--set", "m2=1e30", "--quiet"])
    assert rc == 0 and "1.0e+30" in out and "oo" not in out


def test_inertia_checks_do_not_overflow():
    # xx = yy = zz = 0, xy = xz = yz = 1e308: eigenvalues 2e308 (not representable), -1e308, -1e308
    bad = {"name": "x", "convention": "standard", "links": [
        {"joint": "revolute", "a": 1, "mass": 1, "inertia": [0, 0, 0, 1e308, 1e308, 1e308]}]}
    with pytest.raises(RobotFileError, match=r"negative eigenvalue -1e\+308"):
        krondyn.io.robotfile.robot_from_mapping(bad)
    # diag(1e308, 1e308, 1e308) is positive definite (and satisfies the triangle inequality)
    good = {"name": "x", "convention": "standard", "links": [
        {"joint": "revolute", "a": 1, "mass": 1, "inertia": [1e308, 1e308, 1e308]}]}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        krondyn.io.robotfile.robot_from_mapping(good)
    # eigenvalues 1, 1, -1e-3 at scale 1e300: negative beyond round-off
    R = np.array([[1, 1, 0], [-1, 1, 0], [0, 0, math.sqrt(2)]]) / math.sqrt(2)
    I = R @ np.diag([1.0, 1.0, -1e-3]) @ R.T * 1e300
    doc = {"name": "x", "convention": "standard", "links": [
        {"joint": "revolute", "a": 1, "mass": 1, "inertia": [float(I[0, 0]), float(I[1, 1]), float(I[2, 2]),
                                                            float(I[0, 1]), float(I[0, 2]), float(I[1, 2])]}]}
    with pytest.raises(RobotFileError, match=r"negative eigenvalue -1e\+297"):
        krondyn.io.robotfile.robot_from_mapping(doc)


# --------------------------------------------------------------------------- expressions (item 9)

def test_exact_rationals_are_bounded_before_they_are_computed():
    from krondyn.io.expr import ExpressionError, MAX_RATIONAL_BITS, parse_expression
    t0 = time.monotonic()
    for text in ("1 + ((((((1/3)**64)**64)**64)**64)**64)", "1 + (((((((1/3)**64)**64)**64)**64)**64)**64)",
                 "((1/7)**64)**64 + 1"):
        with pytest.raises(ExpressionError, match="exact number of about"):
            parse_expression(text)
    assert time.monotonic() - t0 < 2
    # below the bound the value is exact: 3^-512 (812 bits) against Python's fractions
    e = parse_expression("((1/3)**64)**8")
    p, q = (int(x) for x in e.get_num_den())
    assert Fraction(p, q) == Fraction(1, 3 ** 512) and (3 ** 512).bit_length() < MAX_RATIONAL_BITS


def test_expressions_are_ascii():
    from krondyn.io.expr import ExpressionError, parse_expression
    # Python's parser folds the fullwidth 'ｍ1' into the name m1 (NFKC): refused before parsing
    for text in ("ｍ1", "m1 + ｌ1", "١", "x²"):
        with pytest.raises(ExpressionError, match="non-ASCII character"):
            parse_expression(text)


# --------------------------------------------------------------------------- renderers (item 10)

def test_plot_text_is_shown_literally_by_matplotlib():
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure
    from krondyn.text import PLOT_TEXT_LIMIT, plot_text
    names = ["$\\undefinedmacro$", "$" + "{" * 200 + "x" + "}" * 200 + "$", "$^^$", "a $x$ b $", "\\$", "x" * 200_000,
             *HOSTILE]
    for name in names:
        fig = Figure()
        ax = fig.add_subplot()
        title = ax.set_title(plot_text(name))
        fig.canvas.draw()                                   # mathtext would raise here
        shown = title.get_text()
        # what matplotlib shows is the text itself (no mathtext), cut to the limit
        assert not title._preprocess_math(shown)[1], name
        assert len(shown) <= 2 * PLOT_TEXT_LIMIT


def test_hostile_robot_names_draw_in_every_plot(tmp_path):
    pytest.importorskip("matplotlib")
    for k, name in enumerate(["$\\undefinedmacro$", "$" + "{" * 200 + "x" + "}" * 200 + "$", "n" * 200_000]):
        path = two_link(tmp_path, name=name)
        t0 = time.monotonic()
        rc, out, err = cli(["show", str(path), "--output", str(tmp_path / f"show{k}.png"), "--quiet"])
        assert rc == 0, err
        assert time.monotonic() - t0 < 30
    rc, out, err = cli(["show", "planar2r", "--title", "$^^$", "--output", str(tmp_path / "t.png"), "--quiet"])
    assert rc == 0, err
    path = two_link(tmp_path, name="$\\undefinedmacro$")
    rc, out, err = cli(["simulate", str(path), "--controller", "computed-torque", "--duration", "0.1", "--sample", "0.01",
                        "--output", str(tmp_path / "sim"), "--animate", "--quiet"])
    assert rc == 0, err
    for f in ("q.png", "error.png", "torque.png", "animation.gif"):
        assert (tmp_path / "sim" / f).stat().st_size > 0
    rc, out, err = cli(["excite", str(path), "--duration", "2", "--random", "2", "--time-limit", "1", "--harmonics", "2",
                        "--output", str(tmp_path / "x.csv"), "--plot", str(tmp_path / "x.png"), "--quiet"])
    assert rc == 0, err
    assert (tmp_path / "x.png").read_bytes()[:4] == b"\x89PNG"


def _rendered_text(html: str) -> tuple[str, list[str]]:
    """The text and the tags of a CommonMark rendering."""
    from html.parser import HTMLParser

    class P(HTMLParser):
        def __init__(self):
            super().__init__(convert_charrefs=True)
            self.text, self.tags = [], []

        def handle_starttag(self, tag, attrs):
            self.tags.append(tag)

        def handle_data(self, data):
            self.text.append(data)
    p = P()
    p.feed(html)
    return "".join(p.text), p.tags


def test_markdown_text_renders_as_the_text_itself():
    from markdown_it import MarkdownIt
    from krondyn.errors import printable
    from krondyn.text import markdown_code, markdown_text
    md = MarkdownIt("commonmark").enable("table").enable("strikethrough")
    cases = ["<img src=x onerror=alert(1)>", "# heading", "- item", "1. item", "[link](http://x)", "![i](x.png)",
             "*em* _em_ **b**", "`code`", "| a | b |", "~~s~~", "a\\*b", "&amp; &lt;", "> quote", "=", "+ x",
             "<script>alert(1)</script>", "$x$", *HOSTILE]
    for text in cases:
        html = md.render(markdown_text(text))
        shown, tags = _rendered_text(html)
        assert tags == ["p"], (text, html)
        assert shown.strip() == printable(text, limit=2000).strip(), (text, html)
        html = md.render("Data: " + markdown_code(text))
        shown, tags = _rendered_text(html)
        assert tags == ["p", "code"], (text, html)


def test_report_md_escapes_the_robot_name(tmp_path):
    from markdown_it import MarkdownIt
    from krondyn.io.runs import run_for
    from krondyn.ident.report import report_markdown
    name = "<img src=x onerror=alert(1)> [x](http://evil) #"
    robot = krondyn.load(str(two_link(tmp_path, name=name)))
    t = np.linspace(0, 4, 400)
    q = np.column_stack([np.sin(t), np.cos(2 * t)])
    qd = np.column_stack([np.cos(t), -2 * np.sin(2 * t)])
    qdd = np.column_stack([-np.sin(t), -4 * np.cos(2 * t)])
    reg = krondyn.regressor(robot)
    run = run_for(robot, t, q, qd, qdd, reg.tau(q, qd, qdd))
    ident = krondyn.identify(robot, run, consistent=False)
    html = MarkdownIt("commonmark").enable("table").render(report_markdown(ident))
    import re
    assert [re.search(r'src="([^"]*)"', tag).group(1) for tag in re.findall(r"<img[^>]*>", html)] == ["torque_fit.png"]
    assert "<a " not in html and html.count("<h1>") == 1
    assert f"Identification of {name}".replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;") in html


# --------------------------------------------------------------------------- silent wrong answers (item 12b)

def test_the_tool_frame_is_checked(tmp_path):
    path = two_link(tmp_path, parameters={"L": -1}, tool={"xyz": ["sqrt(L)", 0, 0]})
    with pytest.raises(RobotFileError, match="tool: not a real number"):
        krondyn.load(str(path))
    rc, out, err = cli(["derive", str(path), "--include", "fk", "--numeric", "--quiet"])
    one_line_error(rc, err, "tool")
    rc, out, err = cli(["eval", str(path), "--q", "0,0", "--set", "L=1e300", "--include", "fk", "--quiet"])
    assert rc == 0, err                                        # sqrt(1e300) = 1e150 is finite
    rc, out, err = cli(["eval", str(path), "--q", "0,0", "--set", "L=-4", "--quiet"])
    one_line_error(rc, err, "tool")


def test_snapping_to_multiples_of_half_pi_is_absolute(tmp_path):
    from krondyn.codegen.prepare import _near_half_pi_multiple
    assert _near_half_pi_multiple(math.pi / 2) == 1 and _near_half_pi_multiple(3 * math.pi / 2) == 3
    assert _near_half_pi_multiple(1e16) is None and _near_half_pi_multiple(-1e16) is None
    # alpha = 1e16 written directly or through a parameter: the same model (one link, M = u^T I u + ...)
    def link(**extra):
        return {"joint": "revolute", "a": 0.5, "d": 0.1, "mass": 1.0, "com": [-0.25, 0.1, 0.05],
                "inertia": [0.01, 0.02, 0.03], **extra}
    direct = tmp_path / "direct.yaml"
    direct.write_text(yaml.safe_dump({"name": "d", "convention": "standard", "links": [
        link(alpha=1e16), link()]}))
    param = tmp_path / "param.yaml"
    param.write_text(yaml.safe_dump({"name": "p", "convention": "standard", "parameters": {"A": 1e16}, "links": [
        link(alpha="A"), link()]}))
    q = np.array([0.3, -0.4])
    Ms = [krondyn.compile(krondyn.load(str(p)), backend="numpy", cache=False, quiet=True).M(q) for p in (direct, param)]
    np.testing.assert_allclose(Ms[0], Ms[1], rtol=1e-12, atol=1e-15)


def test_duplicate_yaml_keys_are_errors(tmp_path):
    path = tmp_path / "dup.yaml"
    path.write_text("name: d\nconvention: standard\nlinks:\n"
                    "  - joint: revolute\n    a: 0.5\n    mass: 1\n    mass: 2\n")
    with pytest.raises(RobotFileError, match=r"mass: duplicate key at line 7.*first given at line 6"):
        krondyn.load(str(path))
    path.write_text("name: d\nname: e\nconvention: standard\nlinks: [{joint: revolute, a: 1, mass: 1}]\n")
    with pytest.raises(RobotFileError, match="name: duplicate key"):
        krondyn.load(str(path))


@pytest.mark.slow
def test_check_does_not_fail_by_chance_on_many_states():
    rc, out, err = cli(["check", "planar2r", "--states", "5000", "--quiet", "--no-symbolic"])
    assert rc == 0, out + err
    assert "FAILED" not in out


# --------------------------------------------------------------------------- ASCII numerals (item 13)

def test_numbers_are_ascii_numerals_everywhere(tmp_path):
    from krondyn.io.numbers import ascii_float, ascii_int
    from krondyn.io.runs import RunFileError, read_run
    for text in ("١", "１２", "1_000", "nan", "inf", "0x10", "١.٥", "", " "):
        with pytest.raises(ValueError):
            ascii_float(text)
    assert ascii_float("-1.5e3") == -1500.0 and ascii_int("+42") == 42
    # URDF
    urdf = tmp_path / "arm.urdf"
    urdf.write_text("""<robot name="r"><link name="base"/><link name="l1"><inertial><origin xyz="0 0 0"/>
      <mass value="\u0661"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>""", encoding="utf-8")
    with pytest.raises(RobotFileError, match="mass"):
        krondyn.load(str(urdf))
    # robot file
    path = two_link(tmp_path)
    path.write_text(path.read_text().replace("mass: 1.0", "mass: \"\u0661\""), encoding="utf-8")
    with pytest.raises(RobotFileError, match="non-ASCII"):
        krondyn.load(str(path))
    # run file
    run = tmp_path / "run.csv"
    run.write_text("t,q1,q2\n0,0,0\n0.1,\u0661,0\n0.2,0,0\n", encoding="utf-8")
    with pytest.raises(RunFileError, match="is not a number"):
        read_run(run, n=2)
    # options: a number option, an integer option, a state
    rc, out, err = cli(["check", "planar2r", "--states", "\u0661"])
    one_line_error(rc, err, "--states")
    rc, out, err = cli(["show", "planar2r", "--elev", "\uff11", "--output", str(tmp_path / "x.png")])
    one_line_error(rc, err, "--elev", "ASCII digits")
    rc, out, err = cli(["eval", "planar2r", "--q", "\u0661,0", "--quiet"])
    one_line_error(rc, err, "--q")


# --------------------------------------------------------------------------- the Python API (item 16)

def test_the_api_says_it_takes_a_robot():
    robot = krondyn.load("planar2r")
    model = krondyn.compile(robot, backend="numpy", quiet=True)
    calls = {
        "derive": lambda: krondyn.derive("planar2r"),
        "kinematics": lambda: krondyn.kinematics("planar2r"),
        "substitute": lambda: krondyn.substitute(None),
        "regressor": lambda: krondyn.regressor(model),
        "identify": lambda: krondyn.identify("planar2r", "x.csv"),
        "excite": lambda: krondyn.excite("planar2r", duration=2.0),
        "compile": lambda: krondyn.compile("planar2r"),
    }
    for name, call in calls.items():
        with pytest.raises(KrondynError, match=r"expected a krondyn Robot \(from krondyn.load\)") as info:
            call()
        assert type(info.value) is KrondynError, name
    with pytest.raises(KrondynError, match="load it first, krondyn.load\\('planar2r'\\)"):
        krondyn.derive("planar2r")
    with pytest.raises(KrondynError, match="NumericModel has one, pass its .robot"):
        krondyn.regressor(model)
    with pytest.raises(KrondynError, match="kin: expected the Kinematics"):
        krondyn.dynamics(robot)
    for bad in (None, 3, b"planar2r", ""):
        with pytest.raises(KrondynError, match="path_or_name"):
            krondyn.load(bad)
    # and what works keeps working: the same regressor from the Robot as from the model's
    np.testing.assert_array_equal(krondyn.regressor(model.robot).Y([0.1, 0.2], [0, 0], [0, 0]),
                                  krondyn.regressor(robot).Y([0.1, 0.2], [0, 0], [0, 0]))


def test_excite_refuses_a_motion_too_slow_to_excite_anything():
    # f = 1e-6 Hz over 2 s: q, q̇, q̈ are all but constant, the regressor rank-deficient
    with pytest.raises(KrondynError, match="does not excite every base parameter"):
        krondyn.excite(krondyn.load("planar2r"), duration=2.0, base_frequency=1e-6, harmonics=2, random=2, time_limit=2)
