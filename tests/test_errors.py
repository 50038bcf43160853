"""One exception hierarchy and one warning hierarchy, all in errors.py; library calls leave
global state (matplotlib's backend) alone; the description does not import the drawing code."""
from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import krondyn
from krondyn import errors

PACKAGE = Path(krondyn.__file__).parent


def _modules():
    for info in pkgutil.walk_packages([str(PACKAGE)], prefix="krondyn."):
        if not info.name.endswith("__main__"):
            yield info.name


def _exception_classes():
    seen = {}
    for name in _modules():
        module = importlib.import_module(name)
        for attr, obj in vars(module).items():
            if inspect.isclass(obj) and issubclass(obj, BaseException) and obj.__module__.startswith("krondyn"):
                seen[obj] = obj.__module__
    return seen


def test_every_exception_and_warning_class_is_in_errors_and_has_one_root():
    classes = _exception_classes()
    public = {c for c in classes if not c.__name__.startswith("_")}
    assert public, "no krondyn exception classes found"
    for cls in public:
        assert cls.__module__ == "krondyn.errors", f"{cls.__name__} is defined in {cls.__module__}, not errors.py"
        assert cls.__name__ in errors.__all__, f"{cls.__name__} is not listed in errors.__all__"
        if issubclass(cls, Warning):
            assert issubclass(cls, errors.KrondynWarning), cls
        else:
            assert issubclass(cls, errors.KrondynError), cls
    # the private control-flow signals never leave the function that raises them
    for cls in set(classes) - public:
        assert cls.__name__ in ("_Stop", "_Halt"), cls


def test_every_listed_class_is_documented_in_the_errors_table():
    for name in errors.__all__:
        obj = getattr(errors, name)
        if inspect.isclass(obj):
            assert f"``{name}``" in errors.__doc__, f"{name} missing from the table in errors.py"


def test_option_errors_are_one_class():
    assert issubclass(errors.SimulationError, errors.OptionError)
    assert issubclass(errors.OverrideError, errors.OptionError)
    robot = krondyn.load("planar2r")
    for kwargs in ({"backend": "fortran"}, {"method": "fast"}, {"threads": 0}, {"free": 3}):
        with pytest.raises(errors.OptionError):
            krondyn.compile(robot, cache=False, quiet=True, **kwargs)
    with pytest.raises(errors.OptionError, match="parameters"):
        krondyn.load("planar2r", parameters={"nope": 1.0})


def test_the_old_homes_still_export_the_classes():
    from krondyn.codegen import CacheWarning, CompilerWarning
    from krondyn.codegen.c_backend import CompileError
    from krondyn.codegen.cache import CacheError
    from krondyn.io.expr import ExpressionError
    from krondyn.io.loader import OverrideError
    from krondyn.io.runs import RunFileError
    from krondyn.sim.integrate import SimulationError
    from krondyn.validate import PlantError
    from krondyn.io.files import OutputPathError
    from krondyn.io.loader import BuiltinNameWarning
    for cls in (CacheWarning, CompilerWarning, CompileError, CacheError, ExpressionError, OverrideError,
                RunFileError, SimulationError, PlantError, OutputPathError, BuiltinNameWarning):
        assert getattr(errors, cls.__name__) is cls


def test_matplotlib_use_is_called_only_by_the_command_line_helper():
    calls = []
    for path in PACKAGE.rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for func in [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)]:
            for node in ast.walk(func):
                if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "use"
                        and isinstance(node.func.value, ast.Name) and node.func.value.id == "matplotlib"):
                    calls.append((path.relative_to(PACKAGE).as_posix(), func.name))
    assert sorted(set(calls)) == [("experiments/paper.py", "pyplot")]


def test_the_identification_report_leaves_the_matplotlib_backend_alone(tmp_path):
    pytest.importorskip("matplotlib")
    code = (
        "import matplotlib, numpy as np\n"
        "matplotlib.use('svg')\n"
        "from krondyn.ident.report import _torque_plot\n"
        "t = np.linspace(0, 1, 20); tau = np.c_[np.sin(t), np.cos(t)]\n"
        f"_torque_plot({str(tmp_path / 'p.png')!r}, t, tau, {{'ls': tau + 0.01}}, 'x')\n"
        "print(matplotlib.get_backend())\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "svg"
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_description_imports_no_later_stage():
    """robot.py imports only errors and description (no viz/, io/, codegen/)."""
    for name in ("robot.py", "description.py"):
        tree = ast.parse((PACKAGE / name).read_text(encoding="utf-8"))
        local = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level}
        assert local <= {"errors", "description"}, (name, local)


def test_a_robot_still_shows_as_its_picture_in_jupyter():
    pytest.importorskip("matplotlib")
    png = krondyn.load("planar2r")._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


def test_with_parameters_checks_the_new_values():
    robot = krondyn.load("planar2r")
    with pytest.raises(errors.RobotFileError, match="negative mass"):
        robot.with_parameters(m2=-1.0)
    assert dict(robot.with_parameters(m2=2.0).parameters)["m2"] == 2.0
    assert np.isfinite(dict(robot.parameters)["m2"])
