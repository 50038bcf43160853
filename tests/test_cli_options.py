"""The options every command that loads a robot shares (krondyn.cli.robot_arguments):
values with a leading minus in the space-separated form, --set NAME=VALUE, --gravity,
--quiet; physical warnings once per command; krondyn.load(parameters=, gravity=).
Values are checked against Pinocchio models built in the test from the same numbers."""
import io
import json
import warnings
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pytest

import krondyn
from krondyn.cli import build_parser, main
from engines import PinocchioRef, assert_close, dh_numbers, pinocchio_from_dh

import pinocchio  # noqa: F401  a test dependency: never skipped

HERE = Path(__file__).resolve()


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def pin_ref(robot):
    return PinocchioRef(pinocchio_from_dh(*dh_numbers(robot)))


def robot_commands():
    """Every sub-command whose parser takes ROBOT, with its parser."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return {name: p for name, p in sub.choices.items() if any(a.dest == "robot" for a in p._actions)}


def test_every_command_that_loads_a_robot_takes_the_common_options():
    commands = robot_commands()
    assert {"derive", "eval", "check", "convert", "simulate", "export", "regressor", "identify"} <= set(commands)
    for name, p in commands.items():
        options = {s for a in p._actions for s in a.option_strings}
        missing = {"--quiet", "--set", "--gravity", "--strict", "--base", "--tip", "--massless-ok"} - options
        assert not missing, f"krondyn {name} lacks {sorted(missing)}"


# ------------------------------------------------------------------ negative numbers

def test_eval_negative_states_space_separated_match_pinocchio():
    q, qd, qdd = np.array([-0.3, 0.2]), np.array([-1.0, 0.5]), np.array([-0.25, -2.0])
    code, out, err = run(["eval", "planar2r", "--q", "-0.3,0.2", "--qd", "-1,0.5", "--qdd", "-.25,-2",
                          "--format", "json", "--quiet", "--backend", "numpy"])
    assert code == 0, err
    data = json.loads(out)
    ref = pin_ref(krondyn.load("planar2r"))
    assert_close(data["M"], ref.M(q), what="M")
    assert_close(data["tau"], ref.tau(q, qd, qdd), what="tau")
    # the --q=... form and a constant expression with a leading minus
    code2, out2, _ = run(["eval", "planar2r", "--q=-0.3,0.2", "--qd", "-1,0.5", "--qdd", "-pi/4*0+-.25,-2",
                          "--format", "json", "--quiet", "--backend", "numpy"])
    assert code2 == 0 and json.loads(out2)["tau"] == data["tau"]


def test_puma_eval_from_the_report():
    code, _, err = run(["eval", "puma560", "--q", "-0.3,0.2,0.1,0,0.5,-1", "--quiet", "--format", "json"])
    assert code == 0, err


def test_regressor_negative_states_give_pinocchio_torque():
    q, qd, qdd = np.array([-0.3, 0.7]), np.array([-0.2, -0.1]), np.array([-1.5, 0.4])
    code, out, err = run(["regressor", "planar2r", "--q", "-0.3,0.7", "--qd", "-0.2,-0.1", "--qdd", "-1.5,0.4",
                          "--format", "json", "--quiet", "--samples", "50"])
    assert code == 0, err
    tau = np.array(json.loads(out)["tau"])
    assert_close(tau, pin_ref(krondyn.load("planar2r")).tau(q, qd, qdd), what="Y theta")


def test_simulate_negative_initial_state_and_gains(tmp_path):
    code, _, err = run(["simulate", "planar2r", "--controller", "computed-torque", "--duration", "0.01",
                        "--q0", "-0.1,0.05", "--qd0", "-0.2,-0.3", "--kp", "50", "--kd", "10",
                        "--output", str(tmp_path), "--quiet", "--sample", "0.005"])
    assert code == 0, err
    lines = [l for l in (tmp_path / "run.csv").read_text().splitlines() if not l.startswith("#")]
    header, first = lines[0].split(","), [float(x) for x in lines[1].split(",")]
    row = dict(zip(header, first))
    assert (row["t"], row["q1"], row["q2"], row["qd1"], row["qd2"]) == (0.0, -0.1, 0.05, -0.2, -0.3)


def test_gravity_with_a_leading_minus_matches_pinocchio():
    q = np.array([0.4, -0.9])
    code, out, err = run(["eval", "planar2r", "--q", "0.4,-0.9", "--gravity", "-9.81,0,0", "--format", "json",
                          "--quiet", "--backend", "numpy"])
    assert code == 0, err
    robot = krondyn.load("planar2r", gravity=(-9.81, 0, 0))
    assert_close(json.loads(out)["g"], pin_ref(robot).g(q), what="g, gravity along -x")
    assert not np.allclose(json.loads(out)["g"], pin_ref(krondyn.load("planar2r")).g(q))


# ------------------------------------------------------------------ --set

def test_set_changes_the_model_as_pinocchio_with_the_same_numbers():
    q, qd = np.array([0.3, -1.2]), np.array([0.7, -0.4])
    code, out, err = run(["eval", "planar2r", "--q", "0.3,-1.2", "--qd", "0.7,-0.4", "--set", "m2=1.6",
                          "--set", "l1=2*0.6", "--format", "json", "--quiet", "--backend", "numpy"])
    assert code == 0, err
    data = json.loads(out)
    ref = pin_ref(krondyn.load("planar2r").with_parameters(m2=1.6, l1=1.2))
    assert_close(data["M"], ref.M(q), what="M")
    assert_close(data["C"], ref.C(q, qd), what="C")
    assert_close(data["g"], ref.g(q), what="g")


def test_set_on_derive_regressor_check_and_export(tmp_path):
    import sympy as sp
    code, out, err = run(["derive", "planar2r", "--numeric", "--set", "w=0", "--set", "g=10", "--format", "json",
                          "--quiet"])
    assert code == 0, err
    data = json.loads(out)
    q = np.array([0.3, -0.8])
    subs = {sp.Symbol("q1"): q[0], sp.Symbol("q2"): q[1]}
    M = np.array([[float(sp.sympify(e).subs(subs)) for e in row] for row in data["M"]])   # the test parses
    g = np.array([float(sp.sympify(e).subs(subs)) for e in data["g"]])                     # its own output
    ref = pin_ref(krondyn.load("planar2r").with_parameters(w=0, g=10))
    assert_close(M, ref.M(q), what="M, w = 0")
    assert_close(g, ref.g(q), what="g, g = 10")
    code, out, err = run(["regressor", "planar2r", "--q", "0,0", "--set", "m2=1.6", "--format", "json",
                          "--quiet", "--samples", "30"])
    assert code == 0, err
    data = json.loads(out)
    assert data["theta"][data["names"].index("m2")] == 1.6
    code, out, err = run(["check", "planar2r", "--set", "m1=2", "--states", "2", "--no-symbolic", "--quiet"])
    assert code == 0, err
    code, out, err = run(["export", "planar2r", "--set", "m1=2", "--lang", "python", "--output", str(tmp_path),
                          "--quiet"])
    assert code == 0, err


@pytest.mark.parametrize("command", ["derive", "eval", "check", "convert", "simulate", "export", "regressor",
                                     "identify"])
def test_unknown_set_name_is_one_line_listing_the_parameters(command, tmp_path):
    extra = {"eval": ["--q", "0,0"], "regressor": ["--q", "0,0"], "convert": ["--to", "yaml"],
             "simulate": ["--controller", "pd-gravity", "--output", str(tmp_path)],
             "export": ["--lang", "c", "--output", str(tmp_path)], "identify": ["--data", str(tmp_path / "x.csv")]}
    code, out, err = run([command, "planar2r", "--set", "m3=2", *extra.get(command, [])])
    assert code == 2
    assert err == ("krondyn: error: --set: 'm3' is not a parameter of planar2r; "
                   "its parameters: g, l1, l2, m1, m2, w\n")


@pytest.mark.parametrize("argv,message", [
    (["--set", "m1"], "--set: expected NAME=VALUE, got 'm1'"),
    (["--set", "m1=abc+"], "--set: m1:"),
    (["--set", "m1=l1"], "--set: m1: 'l1' is not a number"),
    (["--set", "1x=2"], "--set: '1x' is not a valid parameter name"),
    (["--gravity", "0,0"], "--gravity: expected three comma-separated values"),
    (["--gravity", "0,0,-h"], "--gravity: value 3 uses h, not a parameter of planar2r"),
])
def test_bad_set_and_gravity_are_one_line_errors(argv, message):
    code, out, err = run(["eval", "planar2r", "--q", "0,0", *argv])
    assert code == 2 and err.startswith("krondyn: error: " + message) and err.count("\n") == 1, err


def test_python_load_with_parameters_and_gravity():
    robot = krondyn.load("planar2r", parameters={"m2": 1.6, "l1": "pi/4"}, gravity=(0, 0, "-g"))
    assert robot.values["m2"] == 1.6 and robot.values["l1"] == np.pi / 4
    assert [str(e) for e in robot.gravity] == ["0", "0", "-g"]
    with pytest.raises(krondyn.KrondynError, match=r"parameters: 'mass2' is not a parameter of planar2r"):
        krondyn.load("planar2r", parameters={"mass2": 1})
    with pytest.raises(krondyn.KrondynError, match=r"'m22' is not a parameter of planar2r \(did you mean m2\?\)"):
        krondyn.load("planar2r", parameters={"m22": 1})
    with pytest.raises(krondyn.KrondynError, match=r"gravity: expected three values"):
        krondyn.load("planar2r", gravity=(0, 9.81))


def test_set_before_the_physical_checks():
    """Parameters are applied before the checks: a value that makes a link massless warns."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        krondyn.load("planar2r", parameters={"m2": 0})
    assert any("links[2]: zero mass" in str(w.message) for w in caught)
    with pytest.raises(krondyn.RobotFileError, match="zero mass"):
        krondyn.load("planar2r", parameters={"m2": 0}, strict=True)


# ------------------------------------------------------------------ gravity in the text output

def test_eval_and_derive_print_the_gravity_and_how_to_change_it():
    code, out, _ = run(["eval", "puma560", "--q", "0,0,0,0,0,0", "--quiet"])
    assert code == 0
    assert "# gravity = (0, 0, -g) m/s^2 in the base frame, g = 9.81; change it with --gravity X,Y,Z or " \
           "--set g=VALUE" in out
    code, out, _ = run(["derive", "paper-3link", "--quiet", "--set", "g=9.80665"])
    assert code == 0 and "g = 9.80665;" in out.splitlines()[1]


# ------------------------------------------------------------------ warnings

PUMA_WARNINGS = ["links[1]: zero mass", "links[1]: inertia only positive semi-definite",
                 "links[1]: inertia breaks the triangle inequality", "links[3]: inertia breaks the triangle"]


@pytest.fixture()
def puma_copy(tmp_path):
    """A user's copy of the built-in puma560.yaml: the same numbers, so the same four warnings (a
    built-in's own, documented quirks do not warn, test_builtin_quirks_do_not_warn)."""
    from krondyn.robots import builtin_path
    path = tmp_path / "puma560.yaml"
    path.write_text(builtin_path("puma560").read_text(encoding="utf-8"), encoding="utf-8")
    return path


@pytest.mark.parametrize("argv", [["eval", "ROBOT", "--q", "0,0,0,0,0,0", "--backend", "numpy"],
                                  ["convert", "ROBOT", "--to", "yaml"], ["check", "ROBOT", "--states", "1",
                                                                      "--no-symbolic"]])
def test_physical_warnings_once_per_command_and_quiet_silences_them(argv, puma_copy):
    argv = [str(puma_copy) if a == "ROBOT" else a for a in argv]
    code, _, err = run(argv)
    assert code in (0, 1)
    for w in PUMA_WARNINGS:
        assert err.count(w) == 1, err
    assert err.count("krondyn: warning:") == 4
    code, _, err = run(argv + ["--quiet"])
    assert "warning" not in err
    code, _, err = run(argv + ["--no-warnings"])
    assert "warning" not in err


def test_python_warnings_once_per_load_with_a_filterable_category(puma_copy):
    for _ in range(2):                                 # each load issues them again, once each
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            krondyn.load(puma_copy)
        physical = [w for w in caught if issubclass(w.category, krondyn.PhysicalWarning)]
        assert len(physical) == len(PUMA_WARNINGS)
        assert all(sum(str(w.message).startswith(f"{puma_copy}: " + s) for w in physical) == 1
                   for s in PUMA_WARNINGS)
        assert {w.filename for w in physical} == {str(HERE)}          # attributed to this line
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        krondyn.load(puma_copy)                                       # filtered by category


@pytest.mark.parametrize("name", ["puma560", "stanford"])
def test_builtin_quirks_do_not_warn(name):
    """The built-ins' published numbers that warn in a user's file (docs/robots.md) are known and
    documented: loading the built-in does not repeat them; --strict still refuses them."""
    code, _, err = run(["eval", name, "--q", "0,0,0,0,0,0", "--backend", "numpy"])
    assert code == 0 and "warning" not in err, err
    with warnings.catch_warnings():
        warnings.simplefilter("error", krondyn.PhysicalWarning)
        krondyn.load(name)
    with pytest.raises(krondyn.RobotFileError, match=r"\(strict\)"):
        krondyn.load(name, strict=True)
    # a problem an override brings in is not a known quirk: it warns, attributed to the caller
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        krondyn.load("planar2r", parameters={"m2": 0})
    assert [w.filename for w in caught if "links[2]: zero mass" in str(w.message)] == [str(HERE)]


def test_no_warnings_hides_warnings_but_not_notes(capsys):
    from krondyn.cli import main
    data = Path(__file__).parent / "data" / "urdf" / "branched.urdf"
    assert main(["eval", "planar2r", "--q", "0,0", "--set", "m2=0", "--no-warnings", "--backend", "numpy"]) == 0
    assert "warning" not in capsys.readouterr().err
    assert main(["eval", str(data), "--tip", "a_tip", "--q", "0,0,0", "--no-warnings", "--backend", "numpy"]) == 0
    assert "krondyn: note: held at zero" in capsys.readouterr().err


def test_unused_parameter_warns(tmp_path):
    f = tmp_path / "arm.yaml"
    f.write_text("name: arm\nconvention: standard\nparameters: {l1: 1.0, lenght2: 0.5}\n"
                 "links:\n  - {joint: revolute, a: l1, mass: 1, com: [0, 0, 0], inertia: [1, 1, 1]}\n")
    with pytest.warns(krondyn.ParameterWarning, match=r"arm.yaml: parameters: lenght2 is not used by any field"):
        krondyn.load(f)
    code, _, err = run(["derive", str(f)])
    assert code == 0 and err.count("lenght2 is not used") == 1


def _list_options():
    """(command, option, dest) for every option whose value is a comma-separated list."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, p in sorted(sub.choices.items()):
        for a in p._actions:
            if a.option_strings and a.nargs is None and a.metavar and "," in a.metavar:
                yield name, a.option_strings[-1], a.dest


LIST_OPTIONS = list(_list_options())


def test_the_list_options_are_found():
    found = {(c, o) for c, o, _ in LIST_OPTIONS}
    assert {("eval", "--q"), ("eval", "--qd"), ("eval", "--qdd"), ("regressor", "--q"), ("simulate", "--q0"),
            ("simulate", "--qd0"), ("simulate", "--kp"), ("simulate", "--gravity"), ("show", "--q"),
            ("derive", "--gravity")} <= found


@pytest.mark.parametrize("command,option,dest", LIST_OPTIONS, ids=[f"{c} {o}" for c, o, _ in LIST_OPTIONS])
def test_every_list_option_takes_a_leading_minus_space_separated(command, option, dest):
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    required = []
    for a in sub._actions:                       # the command's other required options, any value
        if a.required and a.option_strings and a.dest != dest:
            required += [a.option_strings[-1], (a.choices and sorted(a.choices)[0]) or "1"]
    args = parser.parse_args([command, "planar2r", *required, option, "-0.3,0.2,-1"])
    assert getattr(args, dest) == "-0.3,0.2,-1"
    args = parser.parse_args([command, "planar2r", *required, f"{option}=-pi/2,0,-1"])
    assert getattr(args, dest) == "-pi/2,0,-1"


def test_show_with_negative_joint_angles(tmp_path):
    out = tmp_path / "arm.png"
    code, _, err = run(["show", "planar2r", "--q", "-0.5,1.0", "--output", str(out), "--quiet"])
    assert code == 0, err
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
