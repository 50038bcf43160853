r"""Write a :class:`~krondyn.robot.Robot` as URDF text or as a robot file (YAML).

Both writers are exact: loading what they write gives the same M, C, g
(to the last bit or two of a float where a rotation becomes rpy angles).

**Robot → URDF** (:func:`robot_to_urdf`). URDF is numeric, so the robot's
parameter values are folded in first. Link i becomes a URDF joint ``joint{i}``
whose ``<origin>`` is the link's fixed ``origin`` transform and whose
``<axis>`` is the link's axis; its child link is the frame after the motion.
Where the link has a ``tip`` transform (standard DH: Rz(θ) Tz(d) Tx(a) Rx(α)
comes *after* the motion), the joint's child link ``{name}`` is the joint
frame (massless) and the tip becomes a fixed joint ``joint{i}_tip`` to a link
``{name}_dh``, which is DH frame i and carries link i's inertial data verbatim
(com and tensor as the robot gives them, no rotation). A revolute joint with a position
limit is written ``revolute`` with ``<limit lower upper velocity>``, one without
``continuous`` (with its velocity limit, if any); prismatic joints always get the
``<limit>`` urdfdom requires (``lower="0" upper="0"`` where the robot has no position limit,
which krondyn's reader takes for none). URDF has no acceleration limit and no effort limit
known to krondyn: ``effort="0"``, and an acceleration limit is left out (with a comment).
URDF has no gravity: if
the robot's gravity is not along −z of its base, a root link ``world`` is
added with a fixed joint that turns the base so that gravity points along −z;
the magnitude is in a ``<krondyn:gravity g="..."/>`` element, which krondyn's
reader takes and other URDF readers ignore (without it krondyn uses g = 9.80665; change it with
``robot.with_parameters(g=...)``). Actuator data (rotor inertia, friction) has
no exact URDF equivalent: it is an error unless ``drop_actuators=True``.

**Robot → robot file** (:func:`robot_to_mapping`, :func:`robot_to_yaml`). DH
links stay DH rows with their expressions; other links (from a URDF) become
general links ``origin: {xyz, rpy}`` + ``axis``, with the origin transform's
numbers. Inertial data, gravity and parameters keep their expressions.

**Trees** (:attr:`Robot.is_chain` false): the robot file gets ``parent: NAME`` on each link
whose parent is not the link before it (``null``: the base); the URDF's joints hang from their
parent links and are named ``joint01``, ``joint02``, … so that a URDF reader's joint order
(depth-first, the joints below a link in byte order of their names) is the links' order; a tree
whose links are not in that depth-first order is refused. ``krondyn.load(path, tree=True)``
reads it back exactly.

>>> import krondyn
>>> text = robot_to_urdf(krondyn.load("planar2r"))
>>> "<joint name=\"joint1\" type=\"continuous\">" in text
True
"""
from __future__ import annotations

import yaml
import math
import re
from xml.sax.saxutils import quoteattr

import numpy as np
import symengine as se

from ..errors import RobotFileError
from ..robot import IDENTITY, JointType, Robot, substitute
from .expr import ExpressionError, parse_expression
from ..version import __version__

__all__ = ["robot_to_urdf", "robot_to_mapping", "robot_to_yaml", "rpy_from_rotation", "xyz_rpy"]


# ---------------------------------------------------------------------------
# numbers and transforms

def _fmt(v: float) -> str:
    """The shortest text that reads back as exactly *v*."""
    v = float(v)
    if v == 0:
        return "0"
    if v.is_integer() and abs(v) < 1e15:
        return str(int(v))
    return repr(v)


def _float(source, field, e) -> float:
    if e.free_symbols:
        raise RobotFileError(source, field, f"{e} has no numeric value (no value for "
                             f"{', '.join(sorted(str(s) for s in e.free_symbols))})")
    v = float(e)
    if not math.isfinite(v):
        raise RobotFileError(source, field, f"non-finite value {v}")
    return v


def rpy_from_rotation(R) -> tuple[float, float, float]:
    """Roll, pitch, yaw with R = Rz(yaw) Ry(pitch) Rx(roll) (URDF's convention).

    >>> import numpy as np
    >>> rpy_from_rotation(np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]))
    (1.5707963267948966, 0.0, 0.0)
    """
    R = np.asarray(R, dtype=float)
    cp = math.hypot(R[0, 0], R[1, 0])
    pitch = math.atan2(-R[2, 0], cp)
    if cp > 1e-12:
        roll = math.atan2(R[2, 1], R[2, 2])
        yaw = math.atan2(R[1, 0], R[0, 0])
    else:  # pitch = ±π/2: only yaw ∓ roll is defined; take roll = 0
        roll = 0.0
        yaw = math.atan2(-R[0, 1], R[1, 1])
    return tuple(0.0 if a == 0 else a for a in (roll, pitch, yaw))


def xyz_rpy(T, *, source="<robot>", field="origin") -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The URDF (xyz, rpy) of a numeric 4×4 transform given as a tuple of tuples: where angles
    within 2 ulps of :func:`rpy_from_rotation`'s give back the rotation bit for bit as the
    readers build it (:func:`~krondyn.symbolic.transforms.rpy_transform`), those angles, so
    that a conversion back and forth is exact."""
    F = np.array([[_float(source, field, e) for e in row] for row in T])
    return tuple(0.0 if x == 0 else float(x) for x in F[:3, 3]), exact_rpy(F[:3, :3])


def _rotation_of_rpy(rpy) -> np.ndarray:
    """R of (roll, pitch, yaw) as the URDF and robot-file readers compute it (SymEngine numbers)."""
    from ..symbolic.transforms import rpy_transform

    def number(v):
        return se.Integer(int(v)) if v == 0 or (v.is_integer() and abs(v) < 2**53) else se.RealDouble(v)
    T = rpy_transform((0, 0, 0), tuple(number(float(a)) for a in rpy))
    return np.array([[float(T[i][j]) for j in range(3)] for i in range(3)])


def exact_rpy(R) -> tuple[float, float, float]:
    """:func:`rpy_from_rotation`, moved by up to 2 ulps per angle where that reproduces *R*
    exactly (at most 125 trials; else the closed form's angles)."""
    import itertools
    R = np.asarray(R, dtype=float)
    rpy = rpy_from_rotation(R)
    if np.array_equal(_rotation_of_rpy(rpy), R):
        return rpy
    for steps in sorted(itertools.product(range(-2, 3), repeat=3), key=lambda s: sum(map(abs, s))):
        trial = []
        for a, k in zip(rpy, steps):
            for _ in range(abs(k)):
                a = math.nextafter(a, math.copysign(math.inf, k))
            trial.append(0.0 if a == 0 else a)
        if np.array_equal(_rotation_of_rpy(trial), R):
            return tuple(trial)
    return rpy


def _is_identity(T) -> bool:
    return T is IDENTITY or all(T[i][j] == IDENTITY[i][j] for i in range(4) for j in range(4))


# ---------------------------------------------------------------------------
# URDF

def robot_to_urdf(robot: Robot, *, drop_actuators: bool = False) -> str:
    """URDF text for *robot* (see the module docs for the layout).

    Parameters
    ----------
    robot : Robot
        Every parameter it uses needs a value.
    drop_actuators : bool, keyword-only
        Leave out actuator data (rotor inertia, friction) instead of raising.

    Raises
    ------
    RobotFileError
        A parameter without a value, or actuator data without *drop_actuators*.
    """

    source = robot.source
    _check_xml_names(robot)
    missing = robot.free_symbols
    if missing:
        raise RobotFileError(source, "parameters", f"URDF needs numbers: no value for {', '.join(missing)}")
    with_actuators = [link.name for link in robot.links if link.actuator is not None]
    if with_actuators and not drop_actuators:
        raise RobotFileError(source, f"links ({with_actuators[0]}).actuator",
                             "URDF cannot hold rotor inertia or motor friction exactly; "
                             "pass --drop-actuators (drop_actuators=True) to leave them out")
    num = substitute(robot)
    used_links: set[str] = set()

    def unique(name: str) -> str:
        out = name
        while out in used_links:
            out += "_"
        used_links.add(out)
        return out

    for link in robot.links:
        used_links.add(link.name)
    used_links.update(fr.name for fr in robot.frames)
    gravity = [_float(source, "gravity", e) for e in num.gravity]
    g_norm = math.sqrt(sum(x * x for x in gravity))
    out = ['<?xml version="1.0"?>',
           _comment(f"Written by krondyn {__version__} from {source} (robot {robot.name}"
                    + (f", {robot.convention.value} DH" if robot.convention else "") + ").")]
    for note in _layout_notes(robot):
        out.append(_comment(note))
    from .urdf import KRONDYN_NS
    out.append(f"<robot name={quoteattr(robot.name)} xmlns:krondyn={quoteattr(KRONDYN_NS)}>")
    # the root link: the robot's frame on the base at the identity (a URDF's root link read back
    # is one), so that URDF -> robot file -> URDF keeps its name; else "base"
    root = next((k for k, fr in enumerate(num.frames) if fr.link is None and _is_identity(fr.transform)), None)
    base = num.frames[root].name if root is not None else unique("base")
    out.append("  " + _comment(f"gravity {_fmt(g_norm)} m/s^2 along -z of the root link. URDF has no gravity "
                               "element: krondyn reads it from <krondyn:gravity>, which other readers ignore "
                               "(they use their own default, often 9.81)"))
    out.append(f'  <krondyn:gravity g="{_fmt(g_norm)}"/>')
    R_world = _gravity_rotation(gravity) if g_norm else None
    if robot.floating and R_world is not None:
        raise RobotFileError(source, "gravity", "a floating robot's gravity (in the world frame) must point along "
                             "-z to be written as URDF, which has no gravity direction")
    if robot.floating:
        out.append("  " + _comment("a floating base: load this file with floating=True (krondyn --floating; "
                                   "Pinocchio: JointModelFreeFlyer()); the root link is the base body"))
    if R_world is not None:
        world = unique("world")
        out.append(f"  <link name={quoteattr(world)}/>")
        out += _joint("world_to_base", "fixed", world, base, _origin_attrs(_xyz_rpy_of(R_world)), None)
    if robot.floating and robot.base.inertial is not None:
        from dataclasses import replace as _replace_link
        body = _replace_link(num.links[0], inertial=num.base.inertial)
        out.append(f"  <link name={quoteattr(base)}>")
        out += _inertial(source, "base", body)
        out.append("  </link>")
    else:
        out.append(f"  <link name={quoteattr(base)}/>")
    if not robot.is_chain and not _depth_first(robot):
        raise RobotFileError(source, "links", "the links of this tree are not in depth-first order (each "
                             "link's subtree right after it); a URDF reader would number its joints "
                             "differently, so reorder the links first")
    # a tree's joints are named so that their byte order is the links' order (URDF readers
    # take the joints below a link in that order); a chain's as they always were
    width = len(str(len(robot.links)))
    jnames = [f"joint{i}" if robot.is_chain else f"joint{i:0{width}d}" for i in range(1, len(robot.links) + 1)]
    frames: list[str] = []
    parent = base
    for i, (link, nlink) in enumerate(zip(robot.links, num.links), start=1):
        if not robot.is_chain:
            p = robot.parents[i - 1]
            parent = base if p is None else frames[p]
        field = f"links[{i}] ({link.name})"
        xyz, rpy = xyz_rpy(nlink.origin, source=source, field=f"{field}.origin")
        axis = [_float(source, f"{field}.axis", a) for a in nlink.axis]
        lim = link.limits
        if link.joint is JointType.REVOLUTE:
            kind = "revolute" if lim is not None and lim.position is not None else "continuous"
        else:
            kind = "prismatic"
        jname = jnames[i - 1]
        out += _joint(jname, kind, parent, link.name, _origin_attrs((xyz, rpy)), axis, lim,
                      _mimic_line(link.mimic, jnames))
        inertial = _inertial(source, field, nlink)
        frame = link.name                      # the link frame i of the robot
        if not _is_identity(nlink.tip):
            frame = unique(f"{link.name}_dh")
            out.append(f"  <link name={quoteattr(link.name)}/>")
            txyz, trpy = xyz_rpy(nlink.tip, source=source, field=f"{field}.tip")
            out += _joint(f"joint{i}_tip", "fixed", link.name, frame, _origin_attrs((txyz, trpy)), None)
        out.append(f"  <link name={quoteattr(frame)}>")
        out += inertial
        out.append("  </link>")
        frames.append(frame)
        parent = frame
    parent = frames[-1]
    if not _is_identity(num.tool):
        txyz, trpy = xyz_rpy(num.tool, source=source, field="tool")
        tool = unique("tool")
        out += _joint("tool_joint", "fixed", parent, tool, _origin_attrs((txyz, trpy)), None)
        out.append(f"  <link name={quoteattr(tool)}/>")
    for k, fr in enumerate(num.frames):           # named frames: fixed joints to links of their own
        if k == root:
            continue
        X = xyz_rpy(fr.transform, source=source, field=f"frames[{k + 1}] ({fr.name})")
        out += _joint(unique(f"{fr.name}_joint"), "fixed", base if fr.link is None else frames[fr.link], fr.name,
                      _origin_attrs(X), None)
        out.append(f"  <link name={quoteattr(fr.name)}/>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


def _depth_first(robot: Robot) -> bool:
    """Whether the links are in depth-first order with children in index order: the order in
    which a URDF reader numbers the joints of the tree :func:`robot_to_urdf` writes."""
    order, stack = [], list(reversed(robot.children(None)))
    while stack:
        i = stack.pop()
        order.append(i)
        stack.extend(reversed(robot.children(i)))
    return order == list(range(len(robot.links)))


def _comment(text: str) -> str:
    """An XML comment holding *text*: no control character, no ``--`` (so no ``-->``)."""
    from ..errors import printable
    text = printable(text, limit=2000)
    while "--" in text:
        text = text.replace("--", "- -")
    return "<!-- " + text + " -->"


_XML_BAD = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def _check_xml_names(robot: Robot) -> None:
    """Names a URDF can hold: XML 1.0 has no way to write most control characters."""
    for field, name in [("name", robot.name)] + [(f"links[{i}].name", link.name)
                                                 for i, link in enumerate(robot.links, 1)]:
        if _XML_BAD.search(name):
            raise RobotFileError(robot.source, field, "a control character cannot be written to a URDF (XML)")


def _layout_notes(robot: Robot) -> list[str]:
    notes = ["Link i of the chain is moved by joint{i} and named as in the robot; it carries link i's "
             "inertial data (com, inertia about the com, axes of link frame i)."]
    if any(not _is_identity(link.tip) for link in robot.links):
        notes.append("Standard DH: joint{i} turns about (slides along) z of frame i-1, and link '<name>' is the "
                     "joint frame; the fixed joint 'joint{i}_tip', Rz(theta) Tz(d) Tx(a) Rx(alpha), leads to "
                     "link '<name>_dh', which is DH frame i and carries the inertial data verbatim.")
    if any(link.limits is None or link.limits.position is None for link in robot.links
           if link.joint is JointType.REVOLUTE):
        notes.append("Revolute joints without a position limit are written continuous.")
    return notes


def _gravity_rotation(gravity):
    """R with R·ĝ = (0, 0, −1), or None if gravity already points along −z."""
    u = np.array(gravity, dtype=float) / math.sqrt(sum(x * x for x in gravity))
    if u[0] == 0 and u[1] == 0 and u[2] < 0:
        return None
    exact = {(0, -1, 0): (1, 0, 0, 0, 0, -1, 0, 1, 0),      # Rx(+90°)
             (0, 1, 0): (1, 0, 0, 0, 0, 1, 0, -1, 0),       # Rx(−90°)
             (1, 0, 0): (0, 0, 1, 0, 1, 0, -1, 0, 0),       # Ry(+90°)
             (-1, 0, 0): (0, 0, -1, 0, 1, 0, 1, 0, 0),      # Ry(−90°)
             (0, 0, 1): (1, 0, 0, 0, -1, 0, 0, 0, -1)}      # Rx(180°)
    key = tuple(int(x) for x in u) if all(x in (-1.0, 0.0, 1.0) for x in u) else None
    if key in exact:
        return np.array(exact[key], dtype=float).reshape(3, 3)
    v = np.array([0.0, 0.0, -1.0])
    k = np.cross(u, v)
    s, c = float(np.linalg.norm(k)), float(u @ v)
    k = k / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def _xyz_rpy_of(R):
    return (0.0, 0.0, 0.0), rpy_from_rotation(R)


def _origin_attrs(xyz_rpy_pair) -> str:
    xyz, rpy = xyz_rpy_pair
    if not any(xyz) and not any(rpy):
        return ""
    return f'    <origin xyz="{" ".join(map(_fmt, xyz))}" rpy="{" ".join(map(_fmt, rpy))}"/>'


def _mimic_line(mimic, jnames) -> list[str]:
    """The ``<mimic joint= multiplier= offset=>`` of a mimic joint (none for an independent one)."""
    if mimic is None:
        return []
    return [f"    <mimic joint={quoteattr(jnames[mimic.leader])} multiplier=\"{_fmt(mimic.multiplier)}\" "
            f"offset=\"{_fmt(mimic.offset)}\"/>"]


def _joint(name, kind, parent, child, origin, axis, limits=None, extra=()) -> list[str]:
    lines = [f"  <joint name={quoteattr(name)} type=\"{kind}\">",
             f"    <parent link={quoteattr(parent)}/>",
             f"    <child link={quoteattr(child)}/>"]
    if origin:
        lines.append(origin)
    if axis is not None:
        lines.append(f'    <axis xyz="{" ".join(map(_fmt, axis))}"/>')
    lines += _limit_lines(kind, limits)
    lines += extra
    lines.append("  </joint>")
    return lines


def _limit_lines(kind, limits) -> list[str]:
    """The ``<limit>`` of a joint: the robot's position and velocity limits; for a prismatic
    joint without them the placeholder urdfdom requires (lower = upper: no position limit)."""
    if kind == "fixed":
        return []
    pos = limits.position if limits is not None else None
    vel = limits.velocity if limits is not None else None
    acc = [] if limits is None or limits.acceleration is None else \
        ["    " + _comment(f"acceleration limit {_fmt(limits.acceleration)}: URDF has no such field")]
    if pos is None and vel is None and kind != "prismatic":
        return acc
    attrs = f'effort="0" velocity="{_fmt(vel) if vel is not None else "0"}"'
    if kind != "continuous":
        lo, hi = pos if pos is not None else (0.0, 0.0)
        attrs += f' lower="{_fmt(lo)}" upper="{_fmt(hi)}"'
    line = f"    <limit {attrs}/>"
    if pos is None and kind == "prismatic":
        line += "  " + _comment("placeholder: urdfdom requires a limit; this joint has no position limit")
    elif vel is None:
        line += "  " + _comment("velocity 0: placeholder, urdfdom requires it; this joint has no velocity limit")
    return [line] + acc


def _inertial(source, field, link) -> list[str]:
    ine = link.inertial
    m = _float(source, f"{field}.mass", ine.mass)
    com = [_float(source, f"{field}.com", c) for c in ine.com]
    xx, yy, zz, xy, xz, yz = (_float(source, f"{field}.inertia", e) for e in ine.inertia)
    lines = ["    <inertial>"]
    if any(com):
        lines.append(f'      <origin xyz="{" ".join(map(_fmt, com))}" rpy="0 0 0"/>')
    lines.append(f'      <mass value="{_fmt(m)}"/>')
    lines.append(f'      <inertia ixx="{_fmt(xx)}" ixy="{_fmt(xy)}" ixz="{_fmt(xz)}" '
                 f'iyy="{_fmt(yy)}" iyz="{_fmt(yz)}" izz="{_fmt(zz)}"/>')
    lines.append("    </inertial>")
    return lines


# ---------------------------------------------------------------------------
# robot file

def _text(e: se.Basic):
    """A number, or an expression text the robot-file parser reads back as exactly *e*."""
    if not e.free_symbols:
        if isinstance(e, se.Integer):
            return int(e)
        if isinstance(e, se.RealDouble):
            return float(e)                 # written with a decimal point: read back as the same float
    text = str(e)
    if _reads_back(text, e):
        return text
    text = _exact(e)
    if not _reads_back(text, e):  # pragma: no cover - every whitelisted form prints exactly
        raise RobotFileError("<robot>", "", f"cannot write the expression {e} exactly")
    return text


def _plain(v: float):
    """An integer where the float is one (0, 1), else the float."""
    return int(v) if v.is_integer() and abs(v) < 1e15 else v


def _reads_back(text, e) -> bool:
    try:
        return parse_expression(text) == e
    except ExpressionError:
        return False


def _exact(e: se.Basic) -> str:
    """Fully parenthesised text of *e* with floats written to the last bit."""
    if isinstance(e, se.Integer):
        return f"({int(e)})"
    if isinstance(e, se.Rational):
        p, q = e.get_num_den()
        return f"({int(p)}/{int(q)})"
    if isinstance(e, se.RealDouble):
        return f"({_fmt(float(e))})"
    if isinstance(e, se.Symbol):
        return str(e)
    if e == se.pi:
        return "pi"
    if isinstance(e, se.Add):
        return "(" + " + ".join(_exact(a) for a in e.args) + ")"
    if isinstance(e, se.Mul):
        return "(" + "*".join(_exact(a) for a in e.args) + ")"
    if isinstance(e, se.Pow):
        b, x = e.args
        if x == se.Rational(1, 2):
            return f"sqrt({_exact(b)})"
        return f"({_exact(b)}**{_exact(x)})"
    if isinstance(e, (se.sin, se.cos)):
        return f"{type(e).__name__}({_exact(e.args[0])})"
    raise RobotFileError("<robot>", "", f"the expression {e} uses a function robot files do not allow")


def robot_to_mapping(robot: Robot) -> dict:
    """The robot-file mapping of *robot* (what :func:`~krondyn.io.robotfile.robot_from_mapping` reads)."""
    source = robot.source
    data: dict = {"name": robot.name}
    if robot.convention is not None and any(link.dh is not None for link in robot.links):
        data["convention"] = robot.convention.value
    data["source"] = f"converted by krondyn from {source}"
    data["gravity"] = [_text(e) for e in robot.gravity]
    if robot.parameters:
        data["parameters"] = {k: v for k, v in robot.parameters}
    num = None
    links = []
    for i, link in enumerate(robot.links, start=1):
        item: dict = {"name": link.name, "joint": link.joint.value}
        if link.dh is not None and robot.convention is not None:
            for key in ("theta", "d", "a", "alpha"):
                value = getattr(link.dh, key)
                if not (isinstance(value, se.Integer) and value == 0):     # the default is exactly 0
                    item[key] = _text(value)
        else:
            if not _is_identity(link.tip):
                raise RobotFileError(source, f"links[{i}] ({link.name}).tip",
                                     "a general link with a tip transform has no robot-file form")
            if num is None:
                num = substitute(robot)
            xyz, rpy = xyz_rpy(num.links[i - 1].origin, source=source, field=f"links[{i}] ({link.name}).origin")
            item["origin"] = {"xyz": [_plain(x) for x in xyz], "rpy": [_plain(x) for x in rpy]}
            item["axis"] = [_text(a) for a in link.axis]
        ine = link.inertial
        item["mass"] = _text(ine.mass)
        item["com"] = [_text(c) for c in ine.com]
        item["inertia"] = [_text(e) for e in ine.inertia]
        if link.actuator is not None:
            a = link.actuator
            item["actuator"] = {"gear_ratio": _text(a.gear_ratio), "rotor_inertia": _text(a.rotor_inertia),
                                "viscous": _text(a.viscous), "coulomb": [_text(c) for c in a.coulomb]}
            if a.sigmoid is not None:
                item["actuator"]["sigmoid"] = [_text(c) for c in a.sigmoid]
        if link.limits is not None:
            lim = link.limits
            limits = {}
            if lim.position is not None:
                limits["position"] = [float(x) for x in lim.position]
            for key in ("velocity", "acceleration"):
                if getattr(lim, key) is not None:
                    limits[key] = float(getattr(lim, key))
            if limits:
                item["limits"] = limits
        p = robot.parents[i - 1]
        if p != (None if i == 1 else i - 2):          # a tree: written where not the previous link
            item["parent"] = None if p is None else robot.links[p].name
        if link.mimic is not None:
            item["mimic"] = {"joint": robot.links[link.mimic.leader].name,
                             "multiplier": float(link.mimic.multiplier), "offset": float(link.mimic.offset)}
        links.append(item)
    data["links"] = links
    if robot.floating:
        base: dict = {"type": "floating", "name": robot.base.name}
        if robot.base.inertial is not None:
            b = robot.base.inertial
            base.update(mass=_text(b.mass), com=[_text(c) for c in b.com], inertia=[_text(e) for e in b.inertia])
        data["base"] = base
    if not _is_identity(robot.tool):
        num = num or substitute(robot)
        xyz, rpy = xyz_rpy(num.tool, source=source, field="tool")
        data["tool"] = {"xyz": [_plain(x) for x in xyz], "rpy": [_plain(x) for x in rpy]}
    if robot.frames:
        num = num or substitute(robot)
        data["frames"] = {}
        for k, fr in enumerate(num.frames):
            xyz, rpy = xyz_rpy(fr.transform, source=source, field=f"frames[{k + 1}] ({fr.name})")
            data["frames"][fr.name] = {"link": None if fr.link is None else robot.links[fr.link].name,
                                       "xyz": [_plain(x) for x in xyz], "rpy": [_plain(x) for x in rpy]}
    return data


def robot_to_yaml(robot: Robot) -> str:
    """A robot file (YAML text) for *robot*; loading it gives the same model.

    >>> import krondyn
    >>> from krondyn.io.robotfile import robot_from_mapping
    >>> import yaml
    >>> text = robot_to_yaml(krondyn.load("paper-3link"))
    >>> robot_from_mapping(yaml.safe_load(text)).canonical() == krondyn.load("paper-3link").canonical()
    True
    """

    data = robot_to_mapping(robot)
    from ..errors import printable

    # every value goes through the YAML emitter (_y); comments hold no newline or control character
    out = [f"# Written by krondyn {__version__} from {printable(robot.source)}."]
    if any(link.dh is None for link in robot.links):
        out.append("# General links: link frame i = frame i-1 · origin (xyz, then R = Rz(yaw) Ry(pitch) Rx(roll))"
                   " · motion about/along axis" + (" (frame i-1: the parent link's)." if not robot.is_chain else "."))
    out += [f"# {printable(note, limit=2000)}" for note in robot.notes]
    out.append(f"name: {_y(data['name'])}")
    for key in ("convention", "source"):
        if key in data:
            out.append(f"{key}: {_y(data[key])}")
    out.append(f"gravity: {_y(data['gravity'])}")
    if "base" in data:
        out.append(f"base: {_y(data['base'])}")
    if "tool" in data:
        out.append(f"tool: {_y(data['tool'])}")
    if "frames" in data:
        out.append("frames:")
        out += [f"  {_y(k)}: {_y(v)}" for k, v in data["frames"].items()]
    if "parameters" in data:
        out.append("parameters:")
        out += [f"  {_y(k)}: {_y(v)}" for k, v in data["parameters"].items()]
    out.append("links:")
    for item in data["links"]:
        first = True
        for key, value in item.items():
            out.append(f"  {'- ' if first else '  '}{key}: {_y(value)}")
            first = False
    return "\n".join(out) + "\n"


_PLAIN = re.compile(r"^[A-Za-z_][A-Za-z0-9_.]*$")
_YAML_WORDS = {"true", "false", "yes", "no", "on", "off", "null", "y", "n", "nan", "inf"}


def _y(value) -> str:
    """YAML flow text for a scalar, list or mapping of numbers and strings."""
    if isinstance(value, bool):  # pragma: no cover - never produced
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return _fmt(value) if not value.is_integer() else f"{value!r}"
    if isinstance(value, str):
        if _PLAIN.match(value) and value.lower() not in _YAML_WORDS:
            return value
        # the YAML emitter, double-quoted: newlines, quotes, control and non-ASCII characters escaped
        text = yaml.safe_dump(value, default_style='"', width=1 << 30, allow_unicode=False).rstrip("\n")
        if "\n" in text or not text.startswith('"'):  # pragma: no cover - the emitter's contract
            raise RobotFileError("<robot>", "", "cannot write a string as one YAML line")
        return text
    if isinstance(value, list):
        return "[" + ", ".join(_y(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_y(str(k))}: {_y(v)}" for k, v in value.items()) + "}"
    raise TypeError(type(value))  # pragma: no cover
