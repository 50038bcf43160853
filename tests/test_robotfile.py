"""Robot files: the schema, clear one-line errors, physical warnings and --strict,
and a hypothesis fuzz test of malformed files."""
import functools
import io
import subprocess
import sys
import warnings
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import krondyn
from krondyn.cli import main
from krondyn.errors import PhysicalWarning, RobotFileError
from krondyn.io.expr import ExpressionError, parse_expression
from krondyn.io.robotfile import robot_from_mapping
from krondyn.robots import builtin_names, builtin_path

GOOD = dict(name="two", convention="standard", gravity=[0, 0, "-g"], parameters={"g": 9.81, "l1": 0.5},
            links=[dict(joint="revolute", a="l1", alpha="pi/2", mass=1.0, com=[-0.25, 0, 0],
                        inertia=[0.01, 0.02, 0.02]),
                   dict(joint="prismatic", mass=0.5, com=[0, 0, -0.1], inertia=[0.01, 0.01, 0.005])])


def write(tmp_path, data, name="robot.yaml"):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def run_cli(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def mutate(**changes):
    import copy
    data = copy.deepcopy(GOOD)
    for key, value in changes.items():
        if key.startswith("link0_"):
            data["links"][0][key[6:]] = value
        else:
            data[key] = value
    return data


BAD = [
    ("yaml syntax", "name: [unclosed\n", "YAML syntax error at line"),
    ("not a mapping", "- 1\n- 2\n", "must be a mapping"),
    ("missing name", {k: v for k, v in GOOD.items() if k != "name"}, "name: missing"),
    ("unknown top key", mutate(colour="red"), "colour: unknown key"),
    ("unknown link key", mutate(link0_lenght=1), "links[1].lenght: unknown key"),
    ("missing links", {k: v for k, v in GOOD.items() if k != "links"}, "links: missing"),
    ("gravity length", mutate(gravity=[0, -9.81]), "gravity: expected 3 values, got 2"),
    ("com length", mutate(link0_com=[0, 0]), "links[1].com: expected 3 values, got 2"),
    ("inertia length", mutate(link0_inertia=[1, 2, 3, 4]), "links[1].inertia: expected 3 or 6 values"),
    ("negative mass", mutate(link0_mass=-1.0), "links[1].mass: negative mass -1"),
    ("non-symmetric tensor", mutate(link0_inertia=[[1, 0.1, 0], [0.2, 1, 0], [0, 0, 1]]), "not symmetric"),
    ("negative eigenvalue", mutate(link0_inertia=[1, 1, 1, 2, 0, 0]), "negative eigenvalue"),
    ("joint type", mutate(link0_joint="spherical"), "links[1].joint: unknown joint type 'spherical'"),
    ("convention", mutate(convention="craig"), "convention: unknown convention 'craig'"),
    ("missing convention", {k: v for k, v in GOOD.items() if k != "convention"}, "convention: missing"),
    ("expression outside whitelist", mutate(link0_a="__import__('os').system('true')"), "links[1].a: calling anything but cos, sin, sqrt is not allowed"),
    ("import", mutate(link0_a="__import__('os')"), "links[1].a: function '__import__' is not allowed"),
    ("attribute access", mutate(link0_d="l1.real"), "links[1].d: attribute access is not allowed"),
    ("invalid name", mutate(parameters={"_x": 1.0}), "parameters._x: invalid or reserved parameter name"),
    ("reserved name", mutate(parameters={"q1": 1.0}), "parameters.q1: invalid or reserved"),
    ("non-finite", mutate(parameters={"g": ".inf"}), "parameters.g"),
    ("non-finite float", mutate(link0_mass=float("nan")), "links[1].mass: non-finite number"),
    ("huge exponent", mutate(link0_a="10**10**10"), "exponent"),
    ("deep nesting", mutate(link0_a="(" * 200 + "1" + ")" * 200), "nested deeper"),
    ("bool", mutate(link0_mass=True), "links[1].mass: expected a number"),
    ("string literal", mutate(link0_a="'abc'"), "string literal is not allowed"),
]


@pytest.mark.parametrize("case,data,message", BAD, ids=[b[0] for b in BAD])
def test_bad_input_gives_one_line_error_naming_file_and_field(tmp_path, case, data, message):
    path = write(tmp_path, data)
    with pytest.raises(RobotFileError) as exc:
        krondyn.load(path)
    assert str(path) in str(exc.value) and message in str(exc.value)
    code, out, err = run_cli(["eval", str(path), "--q", "0,0"])
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("krondyn: error: ") and message in err
    assert "Traceback" not in err


def test_missing_file_and_unknown_builtin():
    code, _, err = run_cli(["derive", "/nonexistent/robot.yaml"])
    assert code == 2 and "/nonexistent/robot.yaml: no such file" in err
    code, _, err = run_cli(["derive", "no-such-robot"])
    assert code == 2 and "no such file or built-in robot" in err


@pytest.mark.parametrize("q,message", [("0", "--q: expected 2 comma-separated values, got 1"),
                                       ("0,abc", "--q: value 2 ('abc') is not a number"),
                                       ("0,inf", "not a number"),
                                       ("0,__import__('os')", "not a number")])
def test_bad_state(tmp_path, q, message):
    code, out, err = run_cli(["eval", str(write(tmp_path, GOOD)), "--q", q])
    assert code == 2 and message in err and err.count("\n") == 1


def test_name_without_value_is_an_error_naming_it(tmp_path):
    data = mutate(parameters={"g": 9.81})  # l1 has no value
    code, _, err = run_cli(["eval", str(write(tmp_path, data)), "--q", "0,0"])
    assert code == 2 and "no value for l1" in err


def test_zero_mass_semidefinite_and_triangle_are_warnings_and_strict_errors(tmp_path):
    data = mutate(link0_mass=0, link0_inertia=[0, 0.35, 0])    # Corke's PUMA link 1
    path = write(tmp_path, data)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = krondyn.load(path)
    msgs = [str(w.message) for w in caught if issubclass(w.category, PhysicalWarning)]
    assert robot.n == 2
    assert any("links[1]: zero mass" in m and str(path) in m for m in msgs)
    assert any("positive semi-definite" in m and "0.35" in m for m in msgs)
    assert any("triangle inequality" in m for m in msgs)
    code, out, err = run_cli(["eval", str(path), "--q", "0,0", "--format", "json"])
    assert code == 0 and err.count("krondyn: warning: ") == 3 and out.startswith("{")
    with pytest.raises(RobotFileError, match="strict"):
        krondyn.load(path, strict=True)
    code, _, err = run_cli(["eval", str(path), "--q", "0,0", "--strict"])
    assert code == 2 and "zero mass (strict)" in err


def test_schema_example_loads_and_keeps_names_symbolic(tmp_path):
    data = mutate(parameters={})
    robot = krondyn.load(write(tmp_path, data))
    assert set(robot.free_symbols) == {"g", "l1"}
    model = krondyn.derive(robot)
    assert {str(s) for s in model.M.free_symbols} >= {"l1", "q2"}


def test_general_origin_axis_links(tmp_path):
    data = dict(name="gen", links=[dict(joint="revolute", origin={"xyz": [0, 0, 0.3], "rpy": [0, 0, 0]},
                                        axis=[0, 1, 0], mass=1.0, com=[0.1, 0, 0], inertia=[0.01, 0.01, 0.01])])
    robot = krondyn.load(write(tmp_path, data))
    assert robot.n == 1 and robot.convention is None
    bad = dict(data, links=[dict(data["links"][0], axis=[0, 0, 0])])
    with pytest.raises(RobotFileError, match="zero axis"):
        krondyn.load(write(tmp_path, bad))


def test_expression_parser_whitelist():
    assert str(parse_expression("l0 - r0")) == "l0 - r0"
    assert parse_expression("cos(-pi/2)") == 0          # exact trigonometry
    for text in ["__import__('os')", "open('x')", "lambda: 1", "[1, 2]", "x if y else z", "a and b",
                 "f(x)", "x.y", "x[0]", "1 < 2", "x @ y", "sin(x, y)", "sin(x=1)", "", "   ", "*x",
                 "2**1000", "q1", "qd3", "_a", "pi.x", "1j"]:
        with pytest.raises(ExpressionError):
            parse_expression(text)


# --- fuzz -----------------------------------------------------------------------------

HOSTILE = ["__import__('os').system('touch /tmp/krondyn-pwned')", "().__class__.__bases__[0]",
           "9**9**9**9", "1e309", "-1e309", "(" * 100 + "x" + ")" * 100, "sqrt(-1)", "1/0", "0**-1",
           "x" * 5000, "exec('1')", "eval", "pi(", "1 +", "\x00", "💥", "--1", "1e-400", "~1", "not x",
           "x // 2", "x % 2", "{1: 2}", "(yield)", "b'x'", "f'{x}'", "...", "None", "True"]
SCALARS = st.one_of(st.sampled_from(HOSTILE), st.integers(-10**80, 10**80),
                    st.floats(allow_nan=True, allow_infinity=True), st.booleans(), st.none(),
                    st.text(max_size=30), st.lists(st.integers(), max_size=4),
                    st.dictionaries(st.text(max_size=5), st.integers(), max_size=3))


@functools.lru_cache(maxsize=None)
def _builtin_data():
    return tuple(yaml.safe_load(builtin_path(n).read_text()) for n in builtin_names())


@st.composite
def mutated_robot(draw):
    import copy
    data = copy.deepcopy(draw(st.sampled_from(_builtin_data())))
    for _ in range(draw(st.integers(1, 4))):
        target = data
        path = []
        while isinstance(target, (dict, list)) and target and draw(st.booleans()):
            key = draw(st.sampled_from(sorted(target.keys(), key=str) if isinstance(target, dict)
                                       else list(range(len(target)))))
            if not isinstance(target[key], (dict, list)):
                break
            path.append(key)
            target = target[key]
        if isinstance(target, dict) and target:
            key = draw(st.sampled_from(sorted(target.keys(), key=str)))
            action = draw(st.sampled_from(["replace", "delete", "add"]))
            if action == "replace":
                target[key] = draw(SCALARS)
            elif action == "delete":
                del target[key]
            else:
                target[draw(st.text(min_size=1, max_size=8))] = draw(SCALARS)
        elif isinstance(target, list) and target:
            idx = draw(st.integers(0, len(target) - 1))
            action = draw(st.sampled_from(["replace", "delete", "dup"]))
            if action == "replace":
                target[idx] = draw(SCALARS)
            elif action == "delete":
                del target[idx]
            else:
                target.append(copy.deepcopy(target[idx]))
    return data


@pytest.mark.filterwarnings("ignore::krondyn.ParameterWarning")   # mutated files drop fields
@settings(max_examples=2000, deadline=None, suppress_health_check=list(HealthCheck))
@given(data=mutated_robot())
def test_fuzz_malformed_files_give_clear_error_or_valid_robot(data):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PhysicalWarning)
        try:
            robot = robot_from_mapping(data, source="fuzz.yaml")
        except RobotFileError as exc:
            text = str(exc)
            assert text.startswith("fuzz.yaml") and "\n" not in text
            return
    assert robot.n >= 1
    assert not Path("/tmp/krondyn-pwned").exists()


@settings(max_examples=300, deadline=None)
@given(text=st.one_of(st.sampled_from(HOSTILE), st.text(max_size=60),
                      st.from_regex(r"[a-z0-9+\-*/() .*]{0,40}", fullmatch=True)))
def test_fuzz_expressions(text):
    try:
        expr = parse_expression(text)
    except ExpressionError as exc:
        assert "\n" not in str(exc)
    else:
        assert expr is not None
    assert not Path("/tmp/krondyn-pwned").exists()


def test_console_script_error_has_no_traceback(tmp_path):
    path = write(tmp_path, "links: [\n")
    proc = subprocess.run([sys.executable, "-m", "krondyn", "derive", str(path)], capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.startswith("krondyn: error: ") and "Traceback" not in proc.stderr
