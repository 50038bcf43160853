"""Read robot files (YAML) into a frozen :class:`~krondyn.robot.Robot`.

The schema (see ``docs/robot-file.md``)::

    name: paper-3link
    convention: standard            # standard | modified (needed by DH links)
    gravity: [0, 0, -g]             # base frame (world frame on a floating base); default [0, 0, -9.80665]
    base: fixed                     # fixed (default) | floating | a mapping, the floating base body:
                                    # {type: floating, name: trunk, mass: 5, com: [..], inertia: [..]}
    parameters: {g: 9.807, l0: 0.294}
    source: "where the numbers come from"
    tool: {xyz: [0, 0, 0.1], rpy: [0, 0, 0]}   # tool frame from link frame n (default identity)
    frames:                         # named frames: a link's name (null: the base) and (xyz, rpy)
      flange: {link: link3, xyz: [0, 0, 0.05], rpy: [0, 0, 0]}
    links:
      - joint: revolute             # revolute | prismatic
        theta: 0                    # DH row: theta, d, a, alpha (default 0)
        d: l0
        alpha: -pi/2
        mass: m1
        com: [0, l0 - r0, 0]
        inertia: [I1xx, I1yy, I1zz] # or [xx, yy, zz, xy, xz, yz] or a 3×3 list
        actuator: {gear_ratio: G, rotor_inertia: Jm, viscous: B, coulomb: [Tc+, Tc-],
                   sigmoid: [phi1, phi2, phi3]}   # sigmoid: joint-side friction (Gaz et al. 2019)
        limits: {position: [-pi, pi], velocity: 2, acceleration: 10}   # optional, numbers
      - joint: revolute             # or a general joint, as URDF has it:
        origin: {xyz: [0, 0, 0.3], rpy: [0, 0, 0]}
        axis: [0, 0, 1]
        parent: link1               # a tree: the name of an earlier link, null for the base;
                                    # default the link before it (a chain)
        mimic: {joint: link1, multiplier: 1, offset: 0}   # optional: q = a q_link1 + b, no coordinate of its own

The file is read with a :class:`yaml.SafeLoader` that refuses anchors and
aliases (``&x`` / ``*x``: "billion laughs" expansion) and stops after
:data:`MAX_NODES` nodes, and every expression with the whitelist parser of
:mod:`krondyn.io.expr`. Limits: :data:`MAX_BYTES`, :data:`MAX_NODES`,
:data:`MAX_LINKS` (``docs/security.md``).
"""
from __future__ import annotations

import math
import os

import symengine as se
import yaml

from ..description import axis_norm, check_description, check_inertial
from ..errors import ParameterWarning, RobotFileError, warn_user
from ..robot import DH, FIXED_BASE, IDENTITY, MAX_MIMIC, Actuator, Base, BaseType, Convention, Frame, Inertial, JointType, Limits, Link, Mimic, Robot
from ..symbolic.transforms import dh_modified, dh_standard, rpy_transform
from .expr import ExpressionError, to_expression, valid_name
from .files import read_limited

__all__ = ["load_robot_file", "robot_from_mapping", "check_inertial", "check_physical", "check_description",
           "axis_norm"]

_TOP_KEYS = {"name", "convention", "gravity", "parameters", "links", "source", "description", "notes", "tool",
             "frames", "base"}
_BASE_KEYS = {"type", "name", "mass", "com", "inertia"}
_DH_KEYS = {"theta", "d", "a", "alpha"}
_LINK_KEYS = {"name", "joint", "mass", "com", "inertia", "actuator", "origin", "axis", "limits",
              "parent", "mimic"} | _DH_KEYS
_MIMIC_KEYS = {"joint", "multiplier", "offset"}
_LIMIT_KEYS = {"position", "velocity", "acceleration"}
_ACTUATOR_KEYS = {"gear_ratio", "rotor_inertia", "viscous", "coulomb", "sigmoid"}
#: largest robot file read (bytes); a 256-link file is about 30 kB
MAX_BYTES = 1_000_000
#: most YAML nodes (scalars, lists, mappings) composed; a 256-link file has about 6000
MAX_NODES = 50_000
#: at most this many links (URDF chains: the same; see docs/security.md)
MAX_LINKS = 256
#: named frames of a robot file (``frames:``)
MAX_FRAMES = 1024
DEFAULT_GRAVITY = (0, 0, -9.80665)


def load_robot_file(path: str | os.PathLike, *, strict: bool = False, display: str | None = None,
                    check: bool = True) -> Robot:
    """Read a YAML robot file.

    Parameters
    ----------
    path : path-like
        The file.
    strict : bool, keyword-only
        Turn the physical warnings (zero mass, semi-definite inertia, broken
        triangle inequality) into errors.
    display : str, optional
        The name used for the file in messages (default: *path*).
    check : bool, keyword-only
        Run the physical checks (:func:`check_physical`) now (default); the
        loader defers them until parameter overrides are applied.

    Raises
    ------
    RobotFileError
        With a one-line message naming the file and the field.
    """
    source = display or str(path)
    raw = read_limited(path, source, "robot file", MAX_BYTES)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise RobotFileError(source, "", "not UTF-8 text") from None
    try:
        data = _load_yaml(text, source)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "?"
        raise RobotFileError(source, "", f"YAML syntax error at {where}: {exc.problem}") from None
    except (yaml.YAMLError, RecursionError) as exc:
        raise RobotFileError(source, "", f"YAML error: {type(exc).__name__}") from None
    return robot_from_mapping(data, source=source, strict=strict, check=check)


class _RobotFileLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses anchors and aliases and composes at most
    :data:`MAX_NODES` nodes, before anything is built from them."""

    def __init__(self, stream, source: str):
        super().__init__(stream)
        self._source = source
        self._nodes = 0

    def compose_node(self, parent, index):
        event = self.peek_event()
        where = ""
        if event.start_mark is not None:
            where = f" at line {event.start_mark.line + 1}, column {event.start_mark.column + 1}"
        if isinstance(event, yaml.AliasEvent):
            raise RobotFileError(self._source, "", f"YAML alias *{event.anchor}{where}: anchors and aliases "
                                 "are not allowed in robot files (they can expand without bound)")
        if getattr(event, "anchor", None) is not None:
            raise RobotFileError(self._source, "", f"YAML anchor &{event.anchor}{where}: anchors and aliases "
                                 "are not allowed in robot files (they can expand without bound)")
        if isinstance(event, yaml.ScalarEvent) and any(0xD800 <= ord(c) <= 0xDFFF for c in event.value):
            raise RobotFileError(self._source, "", f"a lone surrogate escape (\\uD800-\\uDFFF){where} is not "
                                 "a character (text must be valid Unicode)")
        self._nodes += 1
        if self._nodes > MAX_NODES:
            raise RobotFileError(self._source, "", f"more than {MAX_NODES} YAML nodes{where} "
                                 "(see docs/security.md)")
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        # a key given twice (two ``mass:`` in one link, a typo) is an error, not "the last wins"
        seen = {}
        for key_node, _ in node.value:
            key = key_node.value if isinstance(key_node, yaml.ScalarNode) else None
            if key is not None and key in seen:
                mark = key_node.start_mark
                raise RobotFileError(self._source, str(key), f"duplicate key at line {mark.line + 1}, column "
                                     f"{mark.column + 1} (first given at line {seen[key] + 1})")
            if key is not None:
                seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


def _load_yaml(text: str, source: str):
    loader = _RobotFileLoader(text, source)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()


def robot_from_mapping(data, *, source: str = "<robot>", strict: bool = False, check: bool = True) -> Robot:
    """Build a robot from the mapping a robot file holds (see module docs)."""
    if not isinstance(data, dict):
        raise RobotFileError(source, "", "a robot file must be a mapping with keys name, links, ...")
    _no_unknown(source, "", data, _TOP_KEYS)
    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        raise RobotFileError(source, "name", "missing or not a string")
    params = _parameters(source, data.get("parameters", {}))
    convention = None
    if "convention" in data:
        try:
            convention = Convention(data["convention"])
        except (ValueError, TypeError):
            raise RobotFileError(source, "convention",
                                 f"unknown convention {data['convention']!r} (standard or modified)") from None
    gravity = _vector(source, "gravity", data.get("gravity", list(DEFAULT_GRAVITY)), 3)
    links_data = data.get("links")
    if not isinstance(links_data, list) or not links_data:
        raise RobotFileError(source, "links", "missing, empty or not a list")
    if len(links_data) > MAX_LINKS:
        raise RobotFileError(source, "links", f"more than {MAX_LINKS} links")
    links = tuple(_link(source, i + 1, item, convention) for i, item in enumerate(links_data))
    names = [link.name for link in links]
    if len(set(names)) != len(names):
        raise RobotFileError(source, "links", "link names are not unique")
    links = _parents(source, links, links_data)
    links = _mimics(source, links, links_data)
    notes = data.get("notes", ())
    notes = tuple(str(n) for n in notes) if isinstance(notes, list) else ((str(notes),) if notes else ())
    tool = _origin(source, "tool", data["tool"]) if "tool" in data else IDENTITY
    frames = _frames(source, data["frames"], links) if "frames" in data else ()
    base = _base(source, data["base"]) if "base" in data else FIXED_BASE
    robot = Robot(name=name.strip(), links=links, gravity=gravity, parameters=params,
                  convention=convention, source=source, tool=tool, notes=notes, frames=frames, base=base)
    if check:
        check_physical(robot, strict=strict)
    return robot


def check_physical(robot: Robot, *, strict: bool = False) -> None:
    """The physical checks of a robot file's description, with its parameter values.

    Every link's inertial data (:func:`check_inertial`), and the parameters of the
    table that no expression uses (a :class:`~krondyn.errors.ParameterWarning`:
    a typo in a name leaves the intended parameter unused). Warnings go through
    :mod:`warnings`, attributed to the caller's line outside krondyn; errors (and,
    with *strict*, the physical warnings) raise :class:`RobotFileError`.
    """
    source = robot.source
    used = set(robot.symbols)
    unused = [k for k, _ in robot.parameters if k not in used]
    if unused:
        warn_user(ParameterWarning(f"{source}: parameters: {', '.join(unused)} "
                                   f"{'is' if len(unused) == 1 else 'are'} not used by any field"))
    check_description(robot, robot.values, strict=strict)


def _no_unknown(source, where, mapping, allowed):
    unknown = sorted(str(k) for k in mapping if k not in allowed)
    if unknown:
        prefix = f"{where}." if where else ""
        raise RobotFileError(source, f"{prefix}{unknown[0]}",
                             f"unknown key (allowed: {', '.join(sorted(allowed))})")


def _expr(source, field, value) -> se.Basic:
    try:
        return to_expression(value)
    except ExpressionError as exc:
        raise RobotFileError(source, field, str(exc)) from None


def _vector(source, field, value, length) -> tuple:
    if not isinstance(value, list):
        raise RobotFileError(source, field, f"expected a list of {length} values")
    if len(value) != length:
        raise RobotFileError(source, field, f"expected {length} values, got {len(value)}")
    return tuple(_expr(source, f"{field}[{k}]", v) for k, v in enumerate(value))


def _parameters(source, value) -> tuple[tuple[str, float], ...]:
    if value is None:
        return ()
    if not isinstance(value, dict):
        raise RobotFileError(source, "parameters", "expected a mapping of names to numbers")
    out = []
    for key, raw in value.items():
        field = f"parameters.{key}"
        if not isinstance(key, str) or not valid_name(key):
            raise RobotFileError(source, field, "invalid or reserved parameter name")
        out.append((key, _constant(source, field, raw, "a parameter value must be a number, not use other names")))
    return tuple(sorted(out))


def _constant(source, field, raw, message: str) -> float:
    """*raw* as a finite number: an expression without names (``pi/2``); else *message*."""
    expr = _expr(source, field, raw)
    if expr.free_symbols:
        raise RobotFileError(source, field, message)
    number = float(expr)
    if not math.isfinite(number):
        raise RobotFileError(source, field, f"non-finite value {number}")
    return number


def _parents(source, links, items) -> tuple[Link, ...]:
    """Each link's ``parent:`` (the name of an earlier link, or null for the base; default the
    link before it) as an index (:attr:`Link.parent`)."""
    from dataclasses import replace
    index = {link.name: i for i, link in enumerate(links)}
    out = []
    for i, (link, item) in enumerate(zip(links, items)):
        if "parent" in item:
            value = item["parent"]
            field = f"links[{i + 1}].parent"
            if value is None:
                parent = None
            elif not isinstance(value, str):
                raise RobotFileError(source, field, f"expected the name of an earlier link or null (the base), "
                                     f"got {value!r}")
            elif value not in index:
                raise RobotFileError(source, field, f"no link named {value!r}")
            elif index[value] >= i:
                raise RobotFileError(source, field, f"link {value!r} comes at or after this link; a parent "
                                     "must come before its children")
            else:
                parent = index[value]
            link = replace(link, parent=parent)
        out.append(link)
    return tuple(out)


def _frames(source, value, links) -> tuple[Frame, ...]:
    """``frames: {NAME: {link: LINK, xyz: [...], rpy: [...]}}``: named frames fixed to a link
    (its name, or null for the base), at the transform (xyz, rpy) from that link's frame."""
    if not isinstance(value, dict):
        raise RobotFileError(source, "frames", "expected a mapping: name → {link, xyz, rpy}")
    if len(value) > MAX_FRAMES:
        raise RobotFileError(source, "frames", f"more than {MAX_FRAMES} frames")
    index = {link.name: i for i, link in enumerate(links)}
    out = []
    for name, item in value.items():
        field = f"frames.{str(name)[:60]}"
        if not isinstance(name, str) or not name or len(name) > 200:
            raise RobotFileError(source, field, "a frame's name must be a string of 1 to 200 characters")
        if name == "tool" or name in index:
            raise RobotFileError(source, field, "the name of the tool frame or of a link; a frame needs its own")
        if not isinstance(item, dict):
            raise RobotFileError(source, field, "expected a mapping with link, xyz and rpy")
        _no_unknown(source, field, item, {"link", "xyz", "rpy"})
        if "link" not in item:
            raise RobotFileError(source, f"{field}.link", "missing (a link's name, or null for the base)")
        link = item["link"]
        if link is not None and (not isinstance(link, str) or link not in index):
            raise RobotFileError(source, f"{field}.link", f"no link named {str(link)[:60]!r}")
        X = _origin(source, field, {k: v for k, v in item.items() if k != "link"})
        out.append(Frame(name, None if link is None else index[link], X))
    return tuple(out)


def _mimics(source, links, items) -> tuple[Link, ...]:
    """Each link's ``mimic: {joint: NAME, multiplier: a, offset: b}`` (NAME another link's name;
    a, b numbers or constant expressions, default 1 and 0) as a :class:`~krondyn.robot.Mimic`."""
    from dataclasses import replace
    index = {link.name: i for i, link in enumerate(links)}
    out = list(links)
    for i, item in enumerate(items):
        if "mimic" not in item:
            continue
        value, field = item["mimic"], f"links[{i + 1}].mimic"
        if not isinstance(value, dict):
            raise RobotFileError(source, field, "expected a mapping {joint: NAME, multiplier: a, offset: b}")
        _no_unknown(source, field, value, _MIMIC_KEYS)
        leader = value.get("joint")
        if not isinstance(leader, str) or leader not in index:
            raise RobotFileError(source, f"{field}.joint",
                                 "missing" if leader is None else f"no link named {str(leader)[:80]!r}")
        k = index[leader]
        if k == i:
            raise RobotFileError(source, f"{field}.joint", "a joint cannot mimic itself")
        if "mimic" in items[k]:
            raise RobotFileError(source, f"{field}.joint", f"link {leader!r} is itself a mimic joint; a mimic "
                                 "chain is not supported: make both follow the same independent joint")
        numbers = {}
        for key, default in (("multiplier", 1.0), ("offset", 0.0)):
            raw = value.get(key, default)
            expr = _expr(source, f"{field}.{key}", raw)
            if expr.free_symbols:
                raise RobotFileError(source, f"{field}.{key}", "must be a number, not use parameter names")
            try:
                number = float(expr)
            except (TypeError, ValueError, RuntimeError, OverflowError):
                raise RobotFileError(source, f"{field}.{key}", "not a real number") from None
            if not math.isfinite(number):
                raise RobotFileError(source, f"{field}.{key}", f"non-finite value {number}")
            if abs(number) > MAX_MIMIC:
                raise RobotFileError(source, f"{field}.{key}", f"{number:g} is larger than {MAX_MIMIC:g} in "
                                     "magnitude (docs/security.md)")
            numbers[key] = number
        if numbers["multiplier"] == 0:
            raise RobotFileError(source, f"{field}.multiplier", "0 makes the joint fixed; make it a fixed joint")
        a = out[i].actuator
        if a is not None and a.sigmoid is not None:
            raise RobotFileError(source, field, "a mimic joint's actuator cannot have a sigmoid friction")
        out[i] = replace(out[i], mimic=Mimic(k, numbers["multiplier"], numbers["offset"]))
    return tuple(out)


def _link(source, i, item, convention) -> Link:
    where = f"links[{i}]"
    if not isinstance(item, dict):
        raise RobotFileError(source, where, "a link must be a mapping")
    _no_unknown(source, where, item, _LINK_KEYS)
    name = item.get("name", f"link{i}")
    if not isinstance(name, str) or not name:
        raise RobotFileError(source, f"{where}.name", "not a string")
    if "joint" not in item:
        raise RobotFileError(source, f"{where}.joint", "missing (revolute or prismatic)")
    try:
        joint = JointType(item["joint"])
    except (ValueError, TypeError):
        raise RobotFileError(source, f"{where}.joint",
                             f"unknown joint type {item['joint']!r} (revolute or prismatic)") from None
    if "mass" not in item:
        raise RobotFileError(source, f"{where}.mass", "missing")
    mass = _expr(source, f"{where}.mass", item["mass"])
    com = _vector(source, f"{where}.com", item.get("com", [0, 0, 0]), 3)
    inertia = _inertia(source, f"{where}.inertia", item.get("inertia", [0, 0, 0]))
    inertial = Inertial(mass=mass, com=com, inertia=inertia)
    actuator = _actuator(source, f"{where}.actuator", item["actuator"]) if "actuator" in item else None
    limits = _limits(source, f"{where}.limits", item["limits"]) if "limits" in item else None
    has_dh = bool(_DH_KEYS & item.keys())
    has_general = bool({"origin", "axis"} & item.keys())
    if has_dh and has_general:
        raise RobotFileError(source, where, "give either DH keys (theta, d, a, alpha) or origin/axis, not both")
    if has_general:
        origin = _origin(source, f"{where}.origin", item.get("origin", {}))
        axis = _vector(source, f"{where}.axis", item.get("axis", [0, 0, 1]), 3)
        _check_axis(source, f"{where}.axis", axis)
        return Link(name=name, joint=joint, origin=origin, axis=axis, tip=IDENTITY,
                    inertial=inertial, actuator=actuator, limits=limits)
    if convention is None:
        raise RobotFileError(source, "convention", "missing (standard or modified), needed by the DH links")
    dh = DH(*(_expr(source, f"{where}.{k}", item.get(k, 0)) for k in ("theta", "d", "a", "alpha")))
    z = (se.Integer(0), se.Integer(0), se.Integer(1))
    if convention is Convention.STANDARD:
        origin, tip = IDENTITY, dh_standard(dh.theta, dh.d, dh.a, dh.alpha)
    else:
        origin, tip = dh_modified(dh.alpha, dh.a, dh.theta, dh.d), IDENTITY
    return Link(name=name, joint=joint, origin=origin, axis=z, tip=tip, inertial=inertial,
                dh=dh, actuator=actuator, limits=limits)


def _base(source, value) -> Base:
    """``base: fixed`` (the default), ``base: floating`` (a massless base body) or a mapping
    ``{type: floating, name: trunk, mass: m, com: [..], inertia: [..]}`` (the base body's
    inertial data in the base frame, as a link's)."""
    kinds = ", ".join(t.value for t in BaseType)
    text = isinstance(value, str) or value is None
    if text:
        value = {"type": value}
    if not isinstance(value, dict):
        raise RobotFileError(source, "base", f"expected {kinds} or a mapping with type, name, mass, com, inertia")
    _no_unknown(source, "base", value, _BASE_KEYS)
    try:
        kind = BaseType(value.get("type"))
    except (ValueError, TypeError):
        raise RobotFileError(source, "base.type" if "type" in value and not text else "base",
                             f"unknown base type {value.get('type')!r} ({kinds})") from None
    name = value.get("name", "base")
    if not isinstance(name, str) or not name.strip():
        raise RobotFileError(source, "base.name", "not a string")
    has_inertial = bool({"mass", "com", "inertia"} & value.keys())
    if kind is BaseType.FIXED:
        if has_inertial:
            raise RobotFileError(source, "base", "a fixed base takes no mass, com or inertia (it does not move)")
        return Base(kind, name.strip())
    inertial = None
    if has_inertial:
        if "mass" not in value:
            raise RobotFileError(source, "base.mass", "missing (the floating base body's mass)")
        inertial = Inertial(mass=_expr(source, "base.mass", value["mass"]),
                            com=_vector(source, "base.com", value.get("com", [0, 0, 0]), 3),
                            inertia=_inertia(source, "base.inertia", value.get("inertia", [0, 0, 0])))
    return Base(kind, name.strip(), inertial)


def _origin(source, field, value):
    if not isinstance(value, dict):
        raise RobotFileError(source, field, "expected a mapping with xyz and rpy")
    _no_unknown(source, field, value, {"xyz", "rpy"})
    xyz = _vector(source, f"{field}.xyz", value.get("xyz", [0, 0, 0]), 3)
    rpy = _vector(source, f"{field}.rpy", value.get("rpy", [0, 0, 0]), 3)
    return rpy_transform(xyz, rpy)


def _check_axis(source, field, axis):
    if all(a.is_Number for a in axis):
        norm = axis_norm([float(a) for a in axis])
        if norm == 0:
            raise RobotFileError(source, field, "zero axis")
        if abs(norm - 1) > 1e-9:
            raise RobotFileError(source, field, f"axis is not a unit vector (norm {norm:.6g})")


def _inertia(source, field, value):
    if not isinstance(value, list):
        raise RobotFileError(source, field, "expected [xx, yy, zz], [xx, yy, zz, xy, xz, yz] or a 3×3 list")
    if len(value) == 3 and all(isinstance(row, list) for row in value):
        rows = [_vector(source, f"{field}[{r}]", row, 3) for r, row in enumerate(value)]
        for r, c in ((0, 1), (0, 2), (1, 2)):
            diff = rows[r][c] - rows[c][r]
            if diff != 0 and not (diff.is_Number and abs(float(diff)) <= 1e-12 * (1 + abs(float(rows[r][c])))):
                raise RobotFileError(source, field, f"not symmetric: entry [{r}][{c}] = {rows[r][c]} "
                                     f"but [{c}][{r}] = {rows[c][r]}")
        return (rows[0][0], rows[1][1], rows[2][2], rows[0][1], rows[0][2], rows[1][2])
    if len(value) == 3:
        xx, yy, zz = _vector(source, field, value, 3)
        return (xx, yy, zz, se.Integer(0), se.Integer(0), se.Integer(0))
    if len(value) == 6:
        return _vector(source, field, value, 6)
    raise RobotFileError(source, field, f"expected 3 or 6 values or a 3×3 list, got {len(value)} values")


def _limits(source, field, value) -> Limits:
    """``limits: {position: [lower, upper], velocity: v, acceleration: a}``: constant numbers."""
    if not isinstance(value, dict):
        raise RobotFileError(source, field, "expected a mapping with position, velocity, acceleration")
    _no_unknown(source, field, value, _LIMIT_KEYS)

    def number(f, v):
        return _constant(source, f, v, "a limit must be a number (or a constant such as pi/2)")

    position = None
    if "position" in value:
        pos = value["position"]
        if not isinstance(pos, list) or len(pos) != 2:
            raise RobotFileError(source, f"{field}.position", "expected [lower, upper]")
        position = (number(f"{field}.position[0]", pos[0]), number(f"{field}.position[1]", pos[1]))
        if not position[0] < position[1]:
            raise RobotFileError(source, f"{field}.position", f"lower {position[0]:g} is not below upper {position[1]:g}")
    out = {}
    for key in ("velocity", "acceleration"):
        if key in value:
            x = number(f"{field}.{key}", value[key])
            if x <= 0:
                raise RobotFileError(source, f"{field}.{key}", f"must be positive, got {x:g}")
            out[key] = x
    return Limits(position=position, **out)


def _actuator(source, field, value) -> Actuator:
    if not isinstance(value, dict):
        raise RobotFileError(source, field, "expected a mapping")
    _no_unknown(source, field, value, _ACTUATOR_KEYS)
    gear = _expr(source, f"{field}.gear_ratio", value.get("gear_ratio", 1))
    jm = _expr(source, f"{field}.rotor_inertia", value.get("rotor_inertia", 0))
    visc = _expr(source, f"{field}.viscous", value.get("viscous", 0))
    coulomb = value.get("coulomb", [0, 0])
    if not isinstance(coulomb, list):
        coulomb = [coulomb, -coulomb] if isinstance(coulomb, (int, float)) and not isinstance(coulomb, bool) else coulomb
    tc = _vector(source, f"{field}.coulomb", coulomb, 2)
    sigmoid = None
    if "sigmoid" in value:
        sigmoid = _vector(source, f"{field}.sigmoid", value["sigmoid"], 3)
    return Actuator(gear_ratio=gear, rotor_inertia=jm, viscous=visc, coulomb=tc, sigmoid=sigmoid)

