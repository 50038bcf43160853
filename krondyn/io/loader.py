"""Load a robot from a file path or a built-in's name, with parameter and gravity
overrides (``krondyn.load(..., parameters={...}, gravity=...)``, the CLI's ``--set``
and ``--gravity``)."""
from __future__ import annotations

import difflib
import functools
import math
import os
import warnings
import shlex
from collections.abc import Mapping, Sequence
from pathlib import Path

from ..errors import BuiltinNameWarning, KrondynError, OverrideError, PhysicalWarning, RobotFileError, warn_user
from ..robot import Robot
from ..robots import builtin_names, builtin_path
from .expr import ExpressionError, to_expression
from .robotfile import check_physical, load_robot_file

from ..robot import require_robot  # noqa: F401  (re-exported: its old home)

__all__ = ["load", "require_robot", "with_overrides", "OverrideError", "BuiltinNameWarning", "is_builtin_name"]


def is_builtin_name(text: str) -> bool:
    """Whether *text* names a built-in robot: a built-in's name with no path separator.

    A bare name is always the built-in, even where a file of that name exists in the
    working directory (which could have been planted there); a file is loaded by a
    path: ``./planar2r``, ``robots/planar2r``, or a name with a suffix (``arm.yaml``).
    """
    seps = [s for s in (os.sep, os.altsep) if s]
    return builtin_path(text) is not None and not any(s in text for s in seps)


def load(path_or_name: str | os.PathLike, *, strict: bool = False, base: str | None = None,
         tip: str | None = None, massless_ok: bool = False, parameters: Mapping | None = None,
         gravity: Sequence | None = None, xacro: bool = False, tree: bool | None = None,
         mimic: bool = True, floating: bool = False) -> Robot:
    """Load a robot description.

    Parameters
    ----------
    path_or_name : str or path-like
        A YAML robot file, a URDF file (``.urdf``), or the name of a built-in
        robot (see :func:`krondyn.robots.builtin_names`). A built-in's name without a
        path separator is always the built-in (:func:`is_builtin_name`), even if a file
        of that name is in the working directory (then a :class:`BuiltinNameWarning`
        says so); ``./planar2r`` loads the file.
    strict : bool, keyword-only
        Make the physical warnings (zero mass, semi-definite inertia, broken
        triangle inequality) errors.
    base, tip : str, optional, keyword-only
        URDF only: the base link (default the root) and the tip link of one chain cut out
        of the tree (without *tip*: the whole tree below *base*).
    massless_ok : bool, keyword-only
        URDF only: allow moving links without ``<inertial>``.
    tree : bool or None, keyword-only
        URDF only. None (the default): the whole kinematic tree (every moving joint, in
        Pinocchio's order, ``docs/urdf.md``) without *tip*, one chain with it; True: the
        whole tree (not with *tip*); False without *tip*: one chain, so the file must be
        a single chain once fixed joints are merged (the error lists candidate tips).
    mimic : bool, keyword-only
        Honour mimic joints (default): a URDF ``<mimic>`` or a robot file's ``mimic:`` makes a
        joint follow its leader, q = a·q_leader + b, with no coordinate of its own
        (:class:`~krondyn.robot.Mimic`, ``docs/urdf.md``). False: they are independent joints.
    floating : bool, keyword-only
        URDF: a floating base at the root link (Pinocchio's free-flyer; the root link and the
        links fixed to it form the base body, :class:`~krondyn.robot.Base`). A robot file says
        ``base: floating`` itself; there *floating* only confirms it (an error on a fixed-base
        file). Conventions: ``docs/conventions.md``, "Floating bases".
    parameters : mapping of str to float or str, optional, keyword-only
        New values for the robot's parameters (a number, or a constant
        expression such as ``"pi/2"`` read by the whitelist parser), applied
        before the physical checks. A name the robot does not have is an
        :class:`OverrideError` listing the ones it has. A URDF robot has one
        parameter, ``g`` (9.80665 unless the file says otherwise).
    gravity : sequence of 3 float or str, optional, keyword-only
        The gravity vector in the base frame (m/s²), replacing the robot's;
        entries may use the robot's parameters (``(0, 0, "-g")``).
    xacro : bool, keyword-only
        A ``.xacro`` file: expand it with the xacro tool first
        (:func:`krondyn.io.xacro.expand_xacro`). xacro evaluates the file's
        expressions as Python: use it on files you trust. Without it a
        ``.xacro`` file is an error saying to run xacro first.

    Returns
    -------
    Robot
        A frozen description.

    Warns
    -----
    PhysicalWarning
        Once per load for each questionable link (zero mass, semi-definite
        inertia, broken triangle inequality), attributed to the caller's line.
    ParameterWarning
        A parameter of the file that no field uses.

    Examples
    --------
    >>> import krondyn
    >>> krondyn.load("paper-3link").n
    3
    >>> krondyn.load("planar2r", parameters={"g": 9.80665, "m2": "2*0.4"}).values["m2"]
    0.8
    """
    for option, value in (("mimic", mimic), ("floating", floating)):
        if not isinstance(value, bool):
            from ..errors import OptionError
            raise OptionError(f"{option}: expected True or False, got {_kind(value)}")
    if not isinstance(path_or_name, (str, os.PathLike)) or isinstance(path_or_name, bytes):
        raise KrondynError(f"path_or_name: expected a robot file's path or a built-in's name (a str or path), "
                           f"got {_kind(path_or_name)}")
    text = os.fspath(path_or_name)
    if not isinstance(text, str):
        raise KrondynError(f"path_or_name: expected a str path, got {_kind(text)}")
    if not text.strip():
        raise KrondynError("path_or_name: empty (expected a robot file's path or a built-in's name)")
    path = Path(text)
    if path.suffix.lower() == ".xacro":
        if not xacro:
            raise RobotFileError(text, "", f"a xacro file is a URDF template; run xacro first: "
                                 f"xacro {shlex.quote(text)} > robot.urdf (or pass --xacro / xacro=True: "
                                 "it evaluates the file's expressions, so only for files you trust)")
        from .urdf import robot_from_urdf_string
        from .xacro import expand_xacro
        robot = robot_from_urdf_string(expand_xacro(path), source=text, strict=strict, base=base, tip=tip,
                                       massless_ok=massless_ok, tree=tree, mimic=mimic,
                                       floating=floating)
        return with_overrides(robot, parameters, gravity)
    if path.suffix.lower() == ".urdf":
        from .urdf import load_urdf
        robot = load_urdf(path, strict=strict, base=base, tip=tip, massless_ok=massless_ok, tree=tree, mimic=mimic,
                          floating=floating)
        return with_overrides(robot, parameters, gravity)
    if base is not None or tip is not None:
        raise RobotFileError(text, "--base/--tip", "only URDF files take a base or tip link")
    if tree:
        raise RobotFileError(text, "--tree", "only URDF files take --tree (a robot file gives its "
                             "tree by the links' parent: keys)")
    if is_builtin_name(text):
        if os.path.lexists(text):
            from ..errors import printable, warn_user
            warn_user(BuiltinNameWarning(
                f"{printable(text)}: loaded the built-in robot {printable(text)}, not the file ./{printable(text)} "
                f"in the working directory (write ./{printable(text)} to load the file)"))
        robot = load_robot_file(builtin_path(text), strict=strict, display=text, check=False)
        _check_floating(robot, floating)
        robot = with_overrides(robot if mimic else robot.without_mimic(), parameters, gravity)
        _check_builtin(robot, text, strict=strict)
        return robot
    elif not path.exists() and path.suffix == "" and os.sep not in text:
        close = difflib.get_close_matches(text, builtin_names(), n=1, cutoff=0.6)
        hint = f"did you mean {close[0]}? " if close else ""
        raise RobotFileError(text, "", f"no such file or built-in robot ({hint}built-ins: {', '.join(builtin_names())})")
    else:
        robot = load_robot_file(path, strict=strict, check=False)
    _check_floating(robot, floating)
    robot = with_overrides(robot if mimic else robot.without_mimic(), parameters, gravity)
    check_physical(robot, strict=strict)
    return robot


def _check_floating(robot: Robot, floating: bool) -> None:
    """``floating=True`` (``--floating``) on a robot file: it must say ``base: floating`` itself (the
    base body's inertial data has no other place in a robot file)."""
    if floating and not robot.floating:
        raise RobotFileError(robot.source, "--floating", "a robot file gives its base itself: write "
                             "'base: floating' (or base: {type: floating, mass: ..., com: ..., inertia: ...}) "
                             "in the file; --floating is for URDF files")


def _kind(value) -> str:
    if value is None:
        return "None"
    name = type(value).__name__
    return f"{'an' if name[:1].lower() in 'aeiou' else 'a'} {name}"


@functools.lru_cache(maxsize=None)
def _known_quirks(name: str) -> frozenset:
    """The physical warnings of built-in *name* with its own values: documented in its file and
    in docs/robots.md, so loading it does not repeat them."""
    robot = load_robot_file(builtin_path(name), display=name, check=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_physical(robot)
    return frozenset(str(w.message) for w in caught if issubclass(w.category, PhysicalWarning))


def _check_builtin(robot: Robot, name: str, *, strict: bool) -> None:
    """:func:`check_physical` of a built-in, without its known quirks (``strict`` still refuses them);
    a problem that overrides bring in still warns."""
    if strict:
        check_physical(robot, strict=True)
        return
    known = _known_quirks(name)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_physical(robot)
    for w in caught:
        if not (issubclass(w.category, PhysicalWarning) and str(w.message) in known):
            warn_user(w.message if isinstance(w.message, Warning) else w.category(str(w.message)))


def with_overrides(robot: Robot, parameters: Mapping | None = None, gravity: Sequence | None = None, *,
                   parameters_option: str = "parameters", gravity_option: str = "gravity") -> Robot:
    """A copy of *robot* with parameter values and the gravity vector replaced.

    Parameters
    ----------
    robot : Robot
    parameters : mapping of str to float or str, optional
        Name → number or constant expression (whitelist parser).
    gravity : sequence of 3 float or str, optional
        The new gravity vector; entries may use the robot's parameters.
    parameters_option, gravity_option : str, keyword-only
        How the arguments are named in messages (the CLI passes ``--set``, ``--gravity``).

    Raises
    ------
    OverrideError
        An unknown name (the message lists the robot's parameters), a value that is
        not a finite number, a gravity vector that is not three entries.
    """
    from dataclasses import replace

    if parameters:
        known = sorted(set(robot.symbols) | set(robot.values))
        values = {}
        for name, value in parameters.items():
            if name not in known:
                close = difflib.get_close_matches(str(name), known, n=1)
                hint = f" (did you mean {close[0]}?)" if close else ""
                raise OverrideError(parameters_option, f"{name!r} is not a parameter of {robot.name}{hint}; "
                                    f"its parameters: {', '.join(known) or 'none'}")
            values[name] = _number(value, parameters_option, name)
        robot = robot.with_parameters(**values)
    if gravity is not None:
        if isinstance(gravity, (str, bytes)) or not isinstance(gravity, Sequence) or len(gravity) != 3:
            raise OverrideError(gravity_option, f"expected three values X, Y, Z, got {gravity!r}")
        exprs = []
        known = set(robot.symbols) | set(robot.values)
        for k, item in enumerate(gravity):
            try:
                e = to_expression(item)
            except ExpressionError as exc:
                raise OverrideError(gravity_option, f"value {k + 1} ({item!r}): {exc}") from None
            unknown = sorted(str(s) for s in e.free_symbols if str(s) not in known)
            if unknown:
                raise OverrideError(gravity_option, f"value {k + 1} uses {', '.join(unknown)}, "
                                    f"not a parameter of {robot.name}")
            exprs.append(e)
        robot = replace(robot, gravity=tuple(exprs))
    return robot


def _number(value, option: str, name: str) -> float:
    try:
        e = to_expression(value)
    except ExpressionError as exc:
        raise OverrideError(option, f"{name}: {exc}") from None
    if e.free_symbols:
        raise OverrideError(option, f"{name}: {value!r} is not a number "
                                    f"(it uses {', '.join(map(str, e.free_symbols))})")
    x = float(e)
    if not math.isfinite(x):
        raise OverrideError(option, f"{name}: {value!r} is not finite")
    return x
