r"""Read URDF files into a frozen :class:`~krondyn.robot.Robot`.

A URDF joint is a fixed ``<origin>`` (xyz, rpy) followed by a motion about or
along its ``<axis>``; the link it moves has its frame at the joint frame. That
is krondyn's general link with ``origin = (xyz, rpy)`` and ``tip = 1`` (see
``docs/architecture.md`` and ``docs/urdf.md``), so the kinematics stage never
knows the robot came from a URDF.

What the reader does to the URDF tree:

* ``revolute`` and ``continuous`` joints become revolute links, ``prismatic``
  joints prismatic links; ``<limit>`` lower, upper and velocity become the link's ``limits``; ``<dynamics>``, visuals, collisions,
  meshes, ``<gazebo>`` and ``<transmission>`` elements are ignored.
* without *tip* (the default, ``tree=None``) every moving joint below *base* (default:
  the root link) is read, as a tree (:attr:`~krondyn.robot.Link.parent`; a chain file
  gives the same chain), numbered as Pinocchio numbers them: depth-first, the joints
  below one link in the byte order of their names (urdfdom keeps joints in a
  ``std::map``). With *tip* one chain runs from *base* to *tip*; ``tree=False`` without
  *tip* asks for one chain too, so the tree must be a single chain once fixed joints are
  merged (the error lists the candidate tips).
* a ``fixed`` joint's child is merged into its parent: the child's inertial
  data is carried into the parent's link frame exactly (com by the fixed
  transform, tensor rotated :math:`R I R^T`, then the parallel-axis theorem
  about the combined centre of mass). Moving joints off the base→tip chain
  are held at zero and merged the same way (as Pinocchio's
  ``buildReducedModel`` does); the robot's ``notes`` say which.
* the tool frame (:attr:`Robot.tool`) is the *tip* link's frame, which may
  sit behind fixed joints (the Panda's ``panda_hand``); without *tip*, the
  end of an unbranched run of fixed joints below the last moving joint;
* links before the first moving joint are fixed to the world: their
  inertia plays no part and is dropped; their transforms are composed into
  the first moving joint's origin. Gravity is :math:`(0, 0, -g)` in the
  root link's frame, turned into the base link's frame, with ``g`` a
  parameter (9.80665 m/s²; change it with ``robot.with_parameters(g=...)``).

The XML is parsed with :mod:`defusedxml` (no entity expansion, no DTD entities,
no external references); numbers are read with :func:`float` after a regular
expression has checked them, never with ``eval``.

>>> robot = robot_from_urdf_string('''<robot name="pendulum">
...   <link name="base"/>
...   <joint name="hinge" type="continuous">
...     <parent link="base"/> <child link="rod"/> <axis xyz="0 1 0"/>
...   </joint>
...   <link name="rod">
...     <inertial><origin xyz="0 0 -0.5"/><mass value="2"/>
...       <inertia ixx="0.1" iyy="0.1" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
...   </link>
... </robot>''')
>>> robot.n, robot.links[0].name, robot.links[0].axis
(1, 'rod', (0, 1, 0))
"""
from __future__ import annotations

import math
import os
import re
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import symengine as se

from ..errors import PhysicalWarning, RobotFileError, warn_user
from ..robot import IDENTITY, MAX_MIMIC, Base, BaseType, Frame, Inertial, JointType, Limits, Link, Mimic, Robot
from ..symbolic.transforms import matmul4, rpy_transform
from .files import read_limited
from .numbers import NUMBER_RE
from .robotfile import MAX_LINKS, axis_norm, check_inertial

__all__ = ["load_urdf", "robot_from_urdf_string", "read_urdf_tree", "URDFTree", "URDFLink", "URDFJoint",
           "URDFInertial", "STANDARD_GRAVITY"]

#: m/s², the value of the gravity parameter ``g`` of a robot read from a URDF without
#: a ``<krondyn:gravity>`` element (standard gravity, ISO 80000-3; Pinocchio, MuJoCo and
#: Drake use 9.81).
STANDARD_GRAVITY = 9.80665
#: The XML namespace of krondyn's URDF extension element ``<krondyn:gravity g="9.81"/>``
#: (other URDF readers ignore elements they do not know).
KRONDYN_NS = "urn:krondyn:urdf"
#: largest URDF read (bytes)
MAX_BYTES = 8_000_000
_NUMBER_RE = NUMBER_RE       # ASCII digits only (io/numbers.py)
_MOVING = {"revolute": JointType.REVOLUTE, "continuous": JointType.REVOLUTE, "prismatic": JointType.PRISMATIC}
_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
_MAX_LISTED = 12
#: at most this many ``<link>`` (and as many ``<joint>``) elements in a file
MAX_ELEMENTS = 4096


# ---------------------------------------------------------------------------
# the parsed tree (plain numbers, exactly as the file gives them)

@dataclass(frozen=True)
class URDFInertial:
    """An ``<inertial>`` element: origin (xyz, rpy), mass, tensor entries (xx, yy, zz, xy, xz, yz)."""
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    mass: float
    inertia: tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class URDFLink:
    """A ``<link>``: its name and inertial data (None without ``<inertial>``)."""
    name: str
    inertial: URDFInertial | None


@dataclass(frozen=True)
class URDFJoint:
    """A ``<joint>``: type, parent and child link, origin, axis, mimicked joint."""
    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    mimic: str | None = None
    limits: Limits | None = None
    #: the ``<mimic multiplier= offset=>`` of a mimic joint: q = multiplier · q_mimic + offset
    mimic_multiplier: float = 1.0
    mimic_offset: float = 0.0


@dataclass(frozen=True)
class URDFTree:
    """The links and joints of a URDF file, checked to form one tree."""
    name: str
    source: str
    links: dict[str, URDFLink]
    joints: dict[str, URDFJoint]
    root: str
    gravity: float | None = None     # from <krondyn:gravity g="..."/>, if the file has one

    @cached_property
    def _by_parent(self) -> dict[str, list[URDFJoint]]:
        out: dict[str, list[URDFJoint]] = {}
        for j in self.joints.values():
            out.setdefault(j.parent, []).append(j)
        return out

    @cached_property
    def _by_child(self) -> dict[str, URDFJoint]:
        return {j.child: j for j in self.joints.values()}

    def children(self, link: str) -> list[URDFJoint]:
        """The joints whose parent is *link*, in file order."""
        return list(self._by_parent.get(link, ()))

    def parent_joint(self, link: str) -> URDFJoint | None:
        """The joint whose child is *link* (None for the root)."""
        return self._by_child.get(link)

    def tips(self, below: str) -> list[tuple[str, int, bool, bool]]:
        """Every link of the subtree of *below* as ``(link, moving, usable, leaf)``, depth first.

        *moving* counts the moving joints from *below* to the link; *usable* says whether the
        path could end a chain: no mimic joint on it, no joint on it that another joint mimics,
        no floating or planar joint; *leaf*: the link has no children."""
        led = {j.mimic for j in self.joints.values() if j.mimic is not None}
        out, stack = [], [(below, 0, True)]
        while stack:
            link, moving, usable = stack.pop()
            kids = self.children(link)
            out.append((link, moving, usable, not kids))
            for j in reversed(kids):
                ok = usable and j.mimic is None and j.name not in led and j.type not in ("floating", "planar")
                stack.append((j.child, moving + (j.type != "fixed"), ok))
        return out

    def candidate_tips(self, at: str, branches, *, here: bool = False) -> list[str]:
        """Where a chain that branches at link *at* could end, most moving joints first.

        Below each branching joint: the end of every usable path (:meth:`tips`), i.e. each link
        moved by a joint with no usable moving joint below it, followed along an unbranched run
        of fixed joints (as the tool frame is); a branch without a usable path gives its deepest
        leaf, after the usable tips. With *here*, first the first leaf fixed to *at* (the chain
        ends at the branch point)."""
        found = []                               # (usable, moving joints below at, link)
        if here:
            fixed = [t for t in self.tips(at) if t[1] == 0 and t[3] and t[0] != at]
            if fixed:
                found.append((True, 0, fixed[0][0]))
        led = {j.mimic for j in self.joints.values() if j.mimic is not None}
        for joint in branches:
            ok = joint.mimic is None and joint.name not in led and joint.type not in ("floating", "planar")
            links = self.tips(joint.child)
            if ok:
                bodies = [t for t in links if t[2] and (t[0] == joint.child or self.parent_joint(t[0]).type != "fixed")]
                has_below = {self._body_above(t[0]) for t in bodies if t[0] != joint.child}
                for link, moving, _, _ in bodies:
                    if link not in has_below:
                        found.append((True, moving + 1, self._fixed_run_end(link)))
            else:
                best = max((t for t in links if t[3]), key=lambda t: t[1])
                found.append((False, best[1] + 1, best[0]))
        found.sort(key=lambda f: (not f[0], -f[1]))
        out = []
        for _, _, link in found:
            if link not in out:
                out.append(link)
        return out

    def _body_above(self, link: str) -> str:
        """The link moved by the nearest moving joint above *link*'s own joint."""
        here = self.parent_joint(link).parent
        while True:
            pj = self.parent_joint(here)
            if pj is None or pj.type != "fixed":
                return here
            here = pj.parent

    def _fixed_run_end(self, link: str) -> str:
        """The end of the unbranched run of fixed joints below *link* (*link* itself if none)."""
        kids = self.children(link)
        while len(kids) == 1 and kids[0].type == "fixed":
            link = kids[0].child
            kids = self.children(link)
        return link

    def leaves(self, below: str) -> list[str]:
        """The links without children in the subtree of *below*, in depth-first order."""
        out, stack = [], [below]
        while stack:
            link = stack.pop()
            kids = self.children(link)
            if not kids:
                out.append(link)
            stack.extend(j.child for j in reversed(kids))
        return out


# ---------------------------------------------------------------------------
# public entry points

def load_urdf(path: str | os.PathLike, *, strict: bool = False, base: str | None = None,
              tip: str | None = None, massless_ok: bool = False, tree: bool | None = None,
              mimic: bool = True, floating: bool = False) -> Robot:
    """Read a URDF file into a :class:`~krondyn.robot.Robot`: the whole tree, or with *tip* one chain.

    Parameters
    ----------
    path : path-like
        The ``.urdf`` file (xacro files must be expanded first).
    strict : bool, keyword-only
        Turn the physical warnings (zero mass, semi-definite inertia, broken
        triangle inequality, a non-unit axis) into errors.
    base : str, optional, keyword-only
        The link the chain starts from (frame 0); default the root link.
    tip : str, optional, keyword-only
        The link one chain ends at. Moving joints off the base→tip chain are
        held at zero and their links merged (as Pinocchio's ``buildReducedModel``).
        Without it the whole tree is read (unless ``tree=False``).
    massless_ok : bool, keyword-only
        Let a moving link without any ``<inertial>`` be massless instead of
        an error.
    tree : bool or None, keyword-only
        None (the default): the whole tree without *tip*, one chain with it. True:
        every moving joint below *base* (not with *tip*): the links in Pinocchio's joint
        order (depth-first; the joints below one link in byte order of their names, as
        urdfdom sorts them), each with its :attr:`~krondyn.robot.Link.parent`. False
        without *tip*: one chain, so the file must be a single chain once fixed joints are
        merged (the error lists the candidate tips).
    mimic : bool, keyword-only
        Honour ``<mimic joint= multiplier= offset=>`` (default): the joint follows its leader,
        q = multiplier · q_leader + offset, and has no coordinate of its own
        (:class:`~krondyn.robot.Mimic`; Pinocchio's ``mimic=True``). False: every mimic joint is
        an independent joint. The leader must be a moving joint of the loaded chain or tree and
        not a mimic joint itself.
    floating : bool, keyword-only
        A floating base (:class:`~krondyn.robot.Base`, Pinocchio's free-flyer at the root
        link): the root link and every link fixed to it (or held at zero on it) form the base
        body, whose inertial data the robot keeps; gravity (0, 0, −g) is in the world frame.
        Not with *base* other than the root link.

    Returns
    -------
    Robot
        Links named after the child link of each moving joint, base to tip;
        ``notes`` say which joints were held at zero.

    Raises
    ------
    RobotFileError
        Naming the file, the link or joint, and what is wrong.
    """
    source = str(path)
    raw = read_limited(path, source, "URDF file", MAX_BYTES)
    return robot_from_urdf_string(raw, source=source, strict=strict, base=base, tip=tip,
                                  massless_ok=massless_ok, tree=tree, mimic=mimic, floating=floating)


def robot_from_urdf_string(text: str | bytes, *, source: str = "<string>", strict: bool = False,
                           base: str | None = None, tip: str | None = None,
                           massless_ok: bool = False, tree: bool | None = None,
                           mimic: bool = True, floating: bool = False) -> Robot:
    """Like :func:`load_urdf`, from the URDF text itself (*source* names it in messages)."""
    parsed = read_urdf_tree(text, source=source)
    float_link = _floating_link(parsed) if floating else None
    if floating and base is not None and base != float_link:
        raise RobotFileError(source, "--base", f"a floating robot floats from its root link '{float_link}'; "
                             f"--base '{base}' cannot be given with --floating")
    if float_link is not None and float_link != parsed.root:
        base = float_link
    if tree is None:
        tree = tip is None
    if tree:
        if tip is not None:
            raise RobotFileError(source, "--tip", "a tip link cuts out one chain; it cannot be given with --tree")
        robot = _whole_tree(parsed, strict=strict, base=base, massless_ok=massless_ok)
    else:
        robot = _reduce(parsed, strict=strict, base=base, tip=tip, massless_ok=massless_ok, mimic=mimic)
    robot = _with_mimics(parsed, robot) if mimic else robot
    return _floating(parsed, robot, float_link, strict=strict) if floating else robot


def _with_mimics(tree: URDFTree, robot: Robot) -> Robot:
    """*robot* with each link moved by a ``<mimic>`` joint following its leader
    (:class:`~krondyn.robot.Mimic`), or a one-line error naming the joint: a leader that is
    not in the file, not a moving joint of the loaded chain or tree (held at zero, fixed, or
    cut off by --base/--tip), or a mimic joint itself (a mimic chain)."""
    from dataclasses import replace
    index = {}                                   # URDF joint name → link index
    for i, link in enumerate(robot.links):
        index[tree.parent_joint(link.name).name] = i
    links = list(robot.links)
    for i, link in enumerate(robot.links):
        j = tree.parent_joint(link.name)
        if j.mimic is None:
            continue
        field = f"joint '{j.name}' <mimic>"
        leader = tree.joints.get(j.mimic)
        if leader is None:
            raise RobotFileError(tree.source, field, f"joint={j.mimic!r}: no joint of that name")
        if leader.type == "fixed":
            raise RobotFileError(tree.source, field, f"follows joint '{leader.name}', a fixed joint")
        if leader.name not in index:
            raise RobotFileError(tree.source, field, f"follows joint '{leader.name}', which is not on the loaded "
                                 "chain or tree (held at zero or cut off by --base/--tip); choose a chain that "
                                 "holds both, or load with --no-mimic (mimic=False)")
        if leader.mimic is not None:
            raise RobotFileError(tree.source, field, f"follows joint '{leader.name}', which is itself a mimic "
                                 f"joint (of '{leader.mimic}'); a mimic chain is not supported: make both "
                                 "follow the same independent joint")
        if j.mimic_multiplier == 0:
            raise RobotFileError(tree.source, field, "multiplier 0 makes the joint fixed; make it a fixed joint")
        for what, v in (("multiplier", j.mimic_multiplier), ("offset", j.mimic_offset)):
            if not math.isfinite(v) or abs(v) > MAX_MIMIC:
                raise RobotFileError(tree.source, field, f"{what} {v:g}: expected a finite number of magnitude "
                                     f"at most {MAX_MIMIC:g} (docs/security.md)")
        links[i] = replace(link, mimic=Mimic(index[leader.name], j.mimic_multiplier, j.mimic_offset))
    return replace(robot, links=tuple(links))


def _floating_link(tree: URDFTree) -> str:
    """The link a floating robot floats from: the root link, or — where the file already says so, a
    massless root (``world``) whose one joint is a ``floating`` joint — that joint's child (its
    ``<origin>`` must be the identity: q is the base's pose in the world, as Pinocchio's)."""
    kids = tree.children(tree.root)
    inertial = tree.links[tree.root].inertial
    if len(kids) == 1 and kids[0].type == "floating" and (inertial is None or _is_empty(inertial)):
        j = kids[0]
        if any(j.xyz) or any(j.rpy):
            raise RobotFileError(tree.source, f"joint '{j.name}' <origin>", "the floating joint of a floating "
                                 "robot must have the identity origin (q is the base's pose in the world frame)")
        return j.child
    return tree.root


def _floating(tree: URDFTree, robot: Robot, base: str, *, strict: bool) -> Robot:
    """*robot* on a floating base at link *base* (:func:`_floating_link`): the base body is that link
    with every link below it up to the robot's moving joints (fixed joints, and joints held at zero),
    merged into its frame as a moving body's links are."""
    from dataclasses import replace
    moving = {link.name for link in robot.links}
    parts, stack = [], [(base, IDENTITY)]
    while stack:
        link, X = stack.pop()
        parts.append((link, X))
        for j in reversed(tree.children(link)):
            if j.child not in moving:
                stack.append((j.child, _compose(X, _transform(j))))
    notes = [n.replace("fixed to the world with the base, so they play no part", "merged into the floating base body")
             for n in robot.notes if not n.startswith("the links above the base link")]
    if base != tree.root:
        notes.append(f"floats from '{base}', the child of the floating joint '{tree.children(tree.root)[0].name}' "
                     f"of the massless root link '{tree.root}'")
    inertial = None
    if any(tree.links[name].inertial is not None for name, _ in parts):
        root = URDFJoint(name="(floating base)", type="floating", parent="", child=base,
                         xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0), axis=(0.0, 0.0, 1.0))
        inertial = _body_inertial(tree.source, tree, root, parts, strict=strict, massless_ok=True, notes=notes)
    else:
        notes.append(f"the floating base body '{base}' has no <inertial>: taken as massless")
    return replace(robot, base=Base(BaseType.FLOATING, base, inertial), notes=tuple(notes))


def read_urdf_tree(text: str | bytes, *, source: str = "<string>") -> URDFTree:
    """Parse URDF text safely and check that its links and joints form one tree.

    Raises
    ------
    RobotFileError
        Malformed XML, entity declarations, unknown joint types, non-numeric
        values, a missing parent or child link, a closed loop or cycle.
    """
    root = _parse_xml(text, source)
    if root.tag != "robot":
        raise RobotFileError(source, f"<{_local(root.tag)}>", "the root element of a URDF file must be <robot>")
    for el in root.iter():
        if isinstance(el.tag, str) and el.tag.startswith("{") and "xacro" in el.tag:
            raise RobotFileError(source, f"<xacro:{_local(el.tag)}>",
                                 "an unexpanded xacro element; run xacro on the file first")
    links: dict[str, URDFLink] = {}
    for tag in ("link", "joint"):
        count = sum(1 for _ in root.iterfind(tag))
        if count > MAX_ELEMENTS:
            raise RobotFileError(source, f"<{tag}>", f"{count} elements, more than {MAX_ELEMENTS} "
                                 "(see docs/security.md)")
    for el in root.findall("link"):
        link = _read_link(source, el)
        if link.name in links:
            raise RobotFileError(source, f"link '{link.name}'", "defined twice")
        links[link.name] = link
    if not links:
        raise RobotFileError(source, "<robot>", "no <link> elements")
    joints: dict[str, URDFJoint] = {}
    for el in root.findall("joint"):
        joint = _read_joint(source, el)
        if joint.name in joints:
            raise RobotFileError(source, f"joint '{joint.name}'", "defined twice")
        joints[joint.name] = joint
    if len(root.findall("loop_joint")) or len(root.findall("loop")):
        raise RobotFileError(source, "<loop_joint>", "closed kinematic loops are not supported (open trees only)")
    root_link = _check_tree(source, links, joints)
    # urdfdom requires a name; it is harmless to lack one, so use the file's
    name = (root.get("name") or "").strip() or (os.path.splitext(os.path.basename(source))[0] or "robot")
    gravity = None
    found = root.findall(f"{{{KRONDYN_NS}}}gravity")
    if len(found) > 1:
        raise RobotFileError(source, "<krondyn:gravity>", "given more than once")
    if found:
        text = found[0].get("g")
        if text is None:
            raise RobotFileError(source, "<krondyn:gravity>", "missing attribute g (the magnitude in m/s^2)")
        gravity = _number(source, "<krondyn:gravity>", "g", text)
        if gravity < 0:
            raise RobotFileError(source, "<krondyn:gravity>", f"g: must not be negative, got {text!r}")
    return URDFTree(name=name, source=source, links=links, joints=joints, root=root_link, gravity=gravity)


# ---------------------------------------------------------------------------
# XML and values

def _parse_xml(text, source) -> ET.Element:
    import defusedxml
    import defusedxml.ElementTree as DET

    try:
        return DET.fromstring(text, forbid_dtd=False, forbid_entities=True, forbid_external=True)
    except defusedxml.EntitiesForbidden:
        raise RobotFileError(source, "<!ENTITY>", "XML entity declarations are not allowed "
                             "(they can expand without bound or read other files)") from None
    except defusedxml.ExternalReferenceForbidden:
        raise RobotFileError(source, "<!DOCTYPE>", "external references in the XML are not allowed") from None
    except defusedxml.DTDForbidden:  # pragma: no cover - forbid_dtd is False
        raise RobotFileError(source, "<!DOCTYPE>", "a DTD is not allowed") from None
    except defusedxml.DefusedXmlException as exc:
        raise RobotFileError(source, "", f"unsafe XML: {type(exc).__name__}") from None
    except ET.ParseError as exc:
        raise RobotFileError(source, "", f"malformed XML: {exc}") from None
    except LookupError as exc:  # an encoding declaration Python does not know
        raise RobotFileError(source, "<?xml encoding?>", f"unknown XML encoding ({exc})") from None
    except (ValueError, RecursionError) as exc:  # e.g. a bad encoding declaration
        raise RobotFileError(source, "", f"malformed XML: {exc}") from None


def _local(tag) -> str:
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else "?"


def _number(source, field, attr, text) -> float:
    word = text.strip()
    if not _NUMBER_RE.fullmatch(word):
        hint = " (an unexpanded xacro expression? run xacro first)" if "$" in word else ""
        raise RobotFileError(source, field, f"{attr}: {word!r} is not a number{hint}")
    value = float(word)
    if not math.isfinite(value):
        raise RobotFileError(source, field, f"{attr}: {word!r} is not finite")
    return 0.0 if value == 0 else value


def _numbers(source, field, el, attr, count, default):
    text = el.get(attr) if el is not None else None
    if text is None:
        return default
    words = text.split()
    if len(words) != count:
        raise RobotFileError(source, field, f"{attr}={text!r}: expected {count} numbers, got {len(words)}")
    return tuple(_number(source, field, attr, w) for w in words)


def _single(source, field, el, tag):
    found = el.findall(tag)
    if len(found) > 1:
        raise RobotFileError(source, field, f"more than one <{tag}>")
    return found[0] if found else None


def _origin(source, field, el):
    origin = _single(source, field, el, "origin")
    xyz = _numbers(source, f"{field} <origin>", origin, "xyz", 3, (0.0, 0.0, 0.0))
    rpy = _numbers(source, f"{field} <origin>", origin, "rpy", 3, (0.0, 0.0, 0.0))
    return xyz, rpy


def _read_link(source, el) -> URDFLink:
    name = (el.get("name") or "").strip()
    if not name:
        raise RobotFileError(source, "<link>", "missing name attribute")
    field = f"link '{name}' <inertial>"
    inertial_el = _single(source, f"link '{name}'", el, "inertial")
    if inertial_el is None:
        return URDFLink(name, None)
    xyz, rpy = _origin(source, field, inertial_el)
    mass_el = _single(source, field, inertial_el, "mass")
    if mass_el is None or mass_el.get("value") is None:
        raise RobotFileError(source, field, "missing <mass value=...>")
    mass = _number(source, f"{field} <mass>", "value", mass_el.get("value"))
    inertia_el = _single(source, field, inertial_el, "inertia")
    if inertia_el is None:
        raise RobotFileError(source, field, "missing <inertia ixx=... iyy=... izz=... ixy=... ixz=... iyz=...>")
    entries = []
    for attr in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
        value = inertia_el.get(attr)
        if value is None:
            raise RobotFileError(source, f"{field} <inertia>", f"missing attribute {attr}")
        entries.append(_number(source, f"{field} <inertia>", attr, value))
    return URDFLink(name, URDFInertial(xyz, rpy, mass, tuple(entries)))


def _read_joint(source, el) -> URDFJoint:
    name = (el.get("name") or "").strip()
    if not name:
        raise RobotFileError(source, "<joint>", "missing name attribute")
    field = f"joint '{name}'"
    kind = (el.get("type") or "").strip()
    if not kind:
        raise RobotFileError(source, field, "missing type attribute")
    if kind not in _JOINT_TYPES:
        raise RobotFileError(source, field, f"unknown joint type {kind!r} (allowed: {', '.join(_JOINT_TYPES)})")
    ends = {}
    for end in ("parent", "child"):
        e = _single(source, field, el, end)
        link = (e.get("link") or "").strip() if e is not None else ""
        if not link:
            raise RobotFileError(source, f"{field} <{end}>", "missing (expected <%s link=\"...\"/>)" % end)
        ends[end] = link
    xyz, rpy = _origin(source, field, el)
    axis_el = _single(source, field, el, "axis")
    axis = _numbers(source, f"{field} <axis>", axis_el, "xyz", 3, (1.0, 0.0, 0.0))
    mimic_el = _single(source, field, el, "mimic")
    mimic, factor, offset = None, 1.0, 0.0
    if mimic_el is not None:
        mimic = (mimic_el.get("joint") or "").strip() or "?"
        factor = _numbers(source, f"{field} <mimic>", mimic_el, "multiplier", 1, (1.0,))[0]
        offset = _numbers(source, f"{field} <mimic>", mimic_el, "offset", 1, (0.0,))[0]
    return URDFJoint(name, kind, ends["parent"], ends["child"], xyz, rpy, axis, mimic,
                     _limits(source, field, _single(source, field, el, "limit"), kind), factor, offset)


def _limits(source, field, el, kind) -> Limits | None:
    """``<limit lower upper velocity>`` (URDF has no acceleration limit; continuous joints no position limit)."""
    if el is None:
        return None
    where = f"{field} <limit>"
    lower, upper, velocity = (el.get(a) for a in ("lower", "upper", "velocity"))
    position = None
    if kind in ("revolute", "prismatic") and lower is not None and upper is not None:
        lo, hi = _number(source, where, "lower", lower), _number(source, where, "upper", upper)
        if lo < hi:
            position = (lo, hi)
    vel = _number(source, where, "velocity", velocity) if velocity is not None else None
    vel = vel if vel is not None and vel > 0 else None
    return Limits(position=position, velocity=vel) if position or vel else None


def _check_tree(source, links, joints) -> str:
    parent_of: dict[str, URDFJoint] = {}
    second: list[tuple[URDFJoint, URDFJoint]] = []
    for j in joints.values():
        for end, link in (("parent", j.parent), ("child", j.child)):
            if link not in links:
                raise RobotFileError(source, f"joint '{j.name}' <{end}>", f"no link named '{link}'")
        if j.parent == j.child:
            raise RobotFileError(source, f"joint '{j.name}'", f"link '{j.child}' is its own parent (a cycle)")
        if j.child in parent_of:
            second.append((parent_of[j.child], j))
            continue
        parent_of[j.child] = j
    if second:
        first, other = second[0]
        raise RobotFileError(source, f"link '{first.child}'",
                             f"is the child of two joints, '{first.name}' and '{other.name}' (a closed loop: "
                             f"{_loop_text(parent_of, first, other, len(links))}; krondyn handles open trees only)")
    # every link must reach a root by following parents; a repeat is a cycle.
    # Linear in the number of links: a link known to reach a root is not walked again.
    reaches_root: set[str] = set()
    for start in links:
        path = [start]
        on_path = {start}
        link = start
        while link in parent_of and link not in reaches_root:
            link = parent_of[link].parent
            if link in on_path:
                loop = path[path.index(link):]
                down = [loop[0], *reversed(loop[1:]), loop[0]]
                raise RobotFileError(source, f"link '{link}'", "the joints form a cycle: "
                                     + " -> ".join(f"'{k}'" for k in down) + " (no link is the root)")
            path.append(link)
            on_path.add(link)
        reaches_root.update(path)
    roots = [k for k in links if k not in parent_of]
    if len(roots) > 1:
        raise RobotFileError(source, "<robot>", f"more than one root link ({_listing(roots)}): "
                             "every link but one must be the child of a joint")
    return roots[0]


def _loop_text(parent_of, first: URDFJoint, other: URDFJoint, bound: int) -> str:
    """The closed loop through the two joints *first* and *other* that share a child:
    ``'c' <-j1- 'a' <- 'base' -> 'b' -j2-> 'c'`` (up from each joint's parent to the first
    link both reach; at most *bound* steps each)."""
    def up(link):
        path = [link]
        while link in parent_of and len(path) <= bound:
            link = parent_of[link].parent
            path.append(link)
        return path

    a, b = up(first.parent), up(other.parent)
    in_b = set(b)
    k = next((i for i, link in enumerate(a) if link in in_b), None)
    if k is None:        # two separate roots: show both ways up
        left, right = a, b
    else:
        left, right = a[:k + 1], b[:b.index(a[k])]
    down = " -> ".join(f"'{x}'" for x in reversed(right))
    text = f"'{first.child}' <-{first.name}- " + " <- ".join(f"'{x}'" for x in left)
    if k is None:
        text += " | "
    return text + (" -> " if down and k is not None else "") + down + f" -{other.name}-> '{first.child}'"


def _listing(names) -> str:
    names = list(names)
    shown = ", ".join(f"'{k}'" for k in names[:_MAX_LISTED])
    return shown + (f", ... ({len(names)} in all)" if len(names) > _MAX_LISTED else "")


#: the length a one-line error message is cut to (krondyn.errors)
_MESSAGE = 300


def _tips(names, room: int) -> str:
    """As many candidate tips as fit in *room* characters (at least one), then "and N more"."""
    names = list(names)
    for k in range(len(names), 0, -1):
        text = ", ".join(f"'{t}'" for t in names[:k]) + (f" and {len(names) - k} more" if k < len(names) else "")
        if len(text) <= room or k == 1:
            return text
    return ""


# ---------------------------------------------------------------------------
# the chain: base → tip, fixed and held joints merged

def _num(v: float) -> se.Basic:
    """An exact SymEngine number: integers stay integers, other floats RealDouble."""
    v = float(v)
    if v == 0:
        return se.Integer(0)
    if v.is_integer() and abs(v) < 2**53:
        return se.Integer(int(v))
    return se.RealDouble(v)


def _transform(joint_or_inertial) -> tuple:
    """The fixed transform (xyz, rpy) of a joint origin or an inertial origin."""
    xyz, rpy = joint_or_inertial.xyz, joint_or_inertial.rpy
    if not any(xyz) and not any(rpy):
        return IDENTITY
    return rpy_transform(tuple(map(_num, xyz)), tuple(map(_num, rpy)))


def _compose(a, b):
    if a is IDENTITY:
        return b
    if b is IDENTITY:
        return a
    return matmul4(a, b)


def _floats(t) -> np.ndarray:
    return np.array([[float(e) for e in row] for row in t], dtype=float)


def _path(tree: URDFTree, base: str, tip: str) -> list[URDFJoint]:
    """The joints from *base* down to *tip*."""
    path, link = [], tip
    while link != base:
        j = tree.parent_joint(link)
        if j is None:
            raise RobotFileError(tree.source, "--tip", f"link '{tip}' is not below the base link '{base}'")
        path.append(j)
        link = j.parent
    return path[::-1]


def _single_chain(tree: URDFTree, base: str) -> list[URDFJoint]:
    """The base→tip path of a tree that is a single chain once fixed joints are merged."""
    path, link = [], base
    while True:
        moving = []          # (joint, fixed joints leading to it), in depth-first file order
        stack = [(link, [])]
        while stack:
            here, fixed = stack.pop()
            kids = tree.children(here)
            moving += [(j, fixed) for j in kids if j.type != "fixed"]
            stack += [(j.child, fixed + [j]) for j in reversed(kids) if j.type == "fixed"]
        if not moving:
            return path
        if len(moving) > 1:
            parents = {j.parent for j, _ in moving}
            where = f"at link '{moving[0][0].parent}'" if len(parents) == 1 else f"below link '{link}'"
            text = (f"the robot is not a single chain: {where} the joints "
                    f"{_listing(j.name for j, _ in moving)} branch; pass --tip LINK (the others are held at "
                    f"zero; krondyn info: the tree). Candidate tips: ")
            raise RobotFileError(tree.source, "--tip", text + _tips(
                tree.candidate_tips(link, [j for j, _ in moving], here=bool(path)), room=_MESSAGE - len(text)))
        joint, fixed = moving[0]
        path += fixed + [joint]
        link = joint.child


def _base_link(tree: URDFTree, base: str | None) -> str:
    """The base link: *base* (``--base``), checked, or the tree's root."""
    if base is None:
        return tree.root
    if base not in tree.links:
        raise RobotFileError(tree.source, "--base", f"no link named '{base}' (links: {_listing(tree.links)})")
    return base


def _reduce(tree: URDFTree, *, strict: bool, base: str | None, tip: str | None,
            massless_ok: bool, mimic: bool = True) -> Robot:
    source = tree.source
    notes: list[str] = []
    base = _base_link(tree, base)
    if tip is not None and tip not in tree.links:
        raise RobotFileError(source, "--tip", f"no link named '{tip}' (links: {_listing(tree.links)})")
    path = _single_chain(tree, base) if tip is None else _path(tree, base, tip)
    chain = [j for j in path if j.type != "fixed"]
    for j in chain:
        if j.type in ("floating", "planar"):
            hint = (f"; start the chain after it with --base {j.child}"
                    + ("" if j.type != "floating" else ", or read it as a floating base with --floating")
                    if j is chain[0] else "")
            raise RobotFileError(source, f"joint '{j.name}'",
                                 f"{j.type} joints are not supported (one degree of freedom per joint){hint}")
    if len(chain) > MAX_LINKS:
        raise RobotFileError(source, "<robot>", f"the chain has {len(chain)} moving joints, more than "
                             f"{MAX_LINKS} (the limit of robot files too; see docs/security.md)")
    if not chain:
        end = f"'{tip}'" if tip is not None else "any link"
        raise RobotFileError(source, "--tip" if tip else "<robot>",
                             f"no moving joint between the base link '{base}' and {end}")
    chain_names = {j.name for j in chain}

    # gravity: (0, 0, -g) in the root link's frame, expressed in the base link's frame
    gravity = _gravity_below(tree, base, notes)

    held: list[str] = []

    def members(body_link: str):
        """The links rigidly attached to *body_link*: (name, transform) pairs, held joints at zero."""
        out, stack = [], [(body_link, IDENTITY)]
        while stack:
            link, X = stack.pop()
            out.append((link, X))
            for j in reversed(tree.children(link)):
                if j.name in chain_names:
                    continue
                if j.type != "fixed":
                    held.append(j.name)
                stack.append((j.child, _compose(X, _transform(j))))
        return out

    # composition of fixed transforms along the path from each body's link to the next moving joint
    links: list[Link] = []
    X = IDENTITY
    world = members(base)                    # world-fixed: their frames, and the held joints
    world_held = list(held)
    body_of: dict[str, str] = {}
    bodies: list[list[tuple[str, tuple]]] = []
    for j in path:
        if j.type == "fixed":
            X = _compose(X, _transform(j))
            continue
        origin = _compose(X, _transform(j))
        kind = _MOVING[j.type]
        axis = _axis(source, j, strict)
        parts = members(j.child)
        bodies.append(parts)
        for name, _ in parts:
            body_of[name] = j.child
        inertial = _body_inertial(source, tree, j, parts, strict=strict, massless_ok=massless_ok, notes=notes)
        links.append(Link(name=j.child, joint=kind, origin=origin, axis=axis, tip=IDENTITY, inertial=inertial,
                          limits=j.limits))
        X = IDENTITY
    # the tool frame: the --tip link behind fixed joints (X holds them), or without
    # --tip the end of an unbranched run of fixed joints below the last moving joint
    tool_link = tip if tip is not None else links[-1].name
    if tip is None:
        kids = tree.children(tool_link)
        while len(kids) == 1 and kids[0].type == "fixed":
            X = _compose(X, _transform(kids[0]))
            tool_link = kids[0].child
            kids = tree.children(tool_link)
    if held:
        order = {k: i for i, k in enumerate(tree.joints)}
        held.sort(key=order.__getitem__)
        text = f"held at zero (not on the chain '{base}' -> '{links[-1].name if tip is None else tip}'): "
        groups: dict[str, list[str]] = {}         # chain link (or "" for the world) → held joints
        for k in held:
            groups.setdefault("" if k in world_held else body_of.get(tree.joints[k].child, "?"), []).append(k)
        parts = []
        for body, names in groups.items():
            where = ("fixed to the world with the base, so they play no part" if body == ""
                     else f"merged into '{body}'")
            parts.append(f"joints {_listing(names)}; their links are {where}")
        notes.append(text + "; ".join(parts))
    for k in held:
        jt = tree.joints[k]
        if mimic and jt.mimic is not None and jt.mimic in chain_names:
            raise RobotFileError(source, f"joint '{k}' <mimic>",
                                 f"follows joint '{jt.mimic}' on the chain, so it cannot be held at zero; "
                                 "choose a chain that holds it too (--tip), or cut the chain before "
                                 f"'{jt.mimic}'")
    return Robot(name=tree.name, links=tuple(links), gravity=gravity,
                 parameters=(("g", STANDARD_GRAVITY if tree.gravity is None else tree.gravity),), convention=None, source=source, tool=X,
                 notes=tuple(notes), frames=_merged_frames(world, bodies))


def _merged_frames(world, bodies) -> tuple[Frame, ...]:
    """The frames of the URDF links merged into a body through fixed (or held) joints:
    *world* the links fixed to the base (their transforms from the base link's frame),
    *bodies* per link of the robot its members, (URDF link, transform from the body's frame),
    the body's own link first. A link named ``tool`` is left out: that name is the tool
    frame's (which ``krondyn convert`` writes as such a link)."""
    out = [Frame(name, None, X) for name, X in world if name != "tool"]
    for i, parts in enumerate(bodies):
        out += [Frame(name, i, X) for name, X in parts[1:] if name != "tool"]
    return tuple(out)


def _gravity_below(tree: URDFTree, base: str, notes: list[str]):
    """(0, 0, -g) in the root link's frame, expressed in the frame of link *base*."""
    g = se.Symbol("g")
    gravity = (se.Integer(0), se.Integer(0), -g)
    if base != tree.root:
        T = IDENTITY
        for j in _path(tree, tree.root, base):
            T = _compose(T, _transform(j))
        gravity = tuple(-g * T[2][c] for c in range(3))
        notes.append(f"the links above the base link '{base}' are fixed to the world and left out; "
                     "gravity is (0, 0, -g) in the root link's frame, turned into the base link's frame")
    return gravity


def _whole_tree(tree: URDFTree, *, strict: bool, base: str | None, massless_ok: bool) -> Robot:
    """Every moving joint below *base* (default the root), as a tree: depth-first, the joints
    below a link in byte order of their names (Pinocchio's joint order: urdfdom keeps joints in a
    std::map), fixed joints merged into their parent body."""
    source = tree.source
    notes: list[str] = []
    base = _base_link(tree, base)
    gravity = _gravity_below(tree, base, notes)
    # pre-order walk: (URDF link, index of the body it is fixed to (None: the world), transform
    # from that body's frame to the link's frame)
    moving: list[tuple[URDFJoint, int | None, tuple]] = []     # joint, parent body, origin
    members: list[list[tuple[str, tuple]]] = []                # per body: (URDF link, transform)
    world: list[tuple[str, tuple]] = []                        # fixed to the base: (URDF link, transform)
    stack: list[tuple[URDFJoint | None, str, int | None, tuple]] = [(None, base, None, IDENTITY)]
    while stack:
        joint, link, body, X = stack.pop()
        if joint is not None and joint.type != "fixed":       # a new body, numbered when reached
            if len(moving) >= MAX_LINKS:
                raise RobotFileError(source, "<robot>", f"the tree has more than {MAX_LINKS} moving joints "
                                     "(the limit of robot files too; see docs/security.md)")
            moving.append((joint, body, X))
            members.append([])
            body, X = len(moving) - 1, IDENTITY
        if body is not None:
            members[body].append((link, X))
        else:
            world.append((link, X))
        todo = []
        # children by joint name, as Pinocchio takes them from urdfdom (a std::map of joints)
        for j in sorted(tree.children(link), key=lambda j: j.name.encode()):
            if j.type in ("floating", "planar"):
                hint = (", or read it as a floating base with --floating"
                        if j.type == "floating" and j.parent == tree.root else "")
                raise RobotFileError(source, f"joint '{j.name}'",
                                     f"{j.type} joints are not supported (one degree of freedom per joint){hint}")
            todo.append((j, j.child, body, _compose(X, _transform(j))))
        stack.extend(reversed(todo))
    if not moving:
        raise RobotFileError(source, "<robot>", f"no moving joint below the base link '{base}'")
    links = []
    for (j, parent, origin), parts in zip(moving, members):
        inertial = _body_inertial(source, tree, j, parts, strict=strict, massless_ok=massless_ok, notes=notes)
        links.append(Link(name=j.child, joint=_MOVING[j.type], origin=origin, axis=_axis(source, j, strict),
                          tip=IDENTITY, inertial=inertial, limits=j.limits, parent=parent))
    # the tool frame, as for a chain: the end of an unbranched run of fixed joints below link n
    tool, kids = IDENTITY, tree.children(links[-1].name)
    while len(kids) == 1 and kids[0].type == "fixed":
        tool = _compose(tool, _transform(kids[0]))
        kids = tree.children(kids[0].child)
    return Robot(name=tree.name, links=tuple(links), gravity=gravity,
                 parameters=(("g", STANDARD_GRAVITY if tree.gravity is None else tree.gravity),), convention=None,
                 source=source, tool=tool, notes=tuple(notes), frames=_merged_frames(world, members))


def _axis(source, j: URDFJoint, strict: bool):
    field = f"joint '{j.name}' <axis>"
    norm = axis_norm(j.axis)           # scaled: 1e200 1e200 0 is fine, its square is not
    if norm == 0:
        raise RobotFileError(source, field, f"zero axis xyz=\"{_show(j.axis)}\"")
    axis = j.axis
    if abs(norm - 1) > 1e-9:
        msg = f"axis xyz=\"{_show(j.axis)}\" is not a unit vector (norm {norm:.9g}); normalised"
        if strict:
            raise RobotFileError(source, field, msg.replace("; normalised", "") + " (strict)")
        warn_user(PhysicalWarning(f"{source}: {field}: {msg}"))
        big = max(abs(a) for a in axis)
        axis = tuple((a / big) / (norm / big) for a in axis)
    return tuple(_num(a) for a in axis)


def _show(values) -> str:
    return " ".join(f"{v:.17g}" for v in values)


def _inertial_expr(m, c, I) -> Inertial:
    return Inertial(mass=_num(m), com=tuple(_num(x) for x in c),
                    inertia=tuple(_num(x) for x in (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])))


def _is_empty(inertial: URDFInertial) -> bool:
    return inertial.mass == 0 and not any(inertial.inertia)


def _body_inertial(source, tree: URDFTree, joint: URDFJoint, parts, *, strict, massless_ok, notes) -> Inertial:
    """Mass, com and inertia of the rigid body moved by *joint*, in the joint frame."""
    with_data = [(name, X, tree.links[name].inertial) for name, X in parts if tree.links[name].inertial is not None]
    body = joint.child
    merged = [name for name, _ in parts if name != body]
    label = f"link '{body}'" + (f" (with {_listing(merged)} merged)" if merged else "")
    if not with_data:
        if not massless_ok:
            raise RobotFileError(source, f"link '{body}' <inertial>",
                                 f"missing: the link moved by joint '{joint.name}' has no inertial data"
                                 + (f" (nor have {_listing(merged)})" if merged else "")
                                 + "; pass --massless-ok (massless_ok=True) to treat it as massless")
        notes.append(f"link '{body}' (moved by joint '{joint.name}') has no <inertial>: taken as massless")
        zero = se.Integer(0)
        return Inertial(zero, (zero, zero, zero), (zero,) * 6)
    for name, _, ui in with_data:
        # every link's own data is checked; all-zero data (a massless frame) is not a warning
        _check(source, f"link '{name}' <inertial>", ui, strict=strict, warn=not _is_empty(ui))
    if len(with_data) == 1 and with_data[0][1] is IDENTITY:
        name, _, ui = with_data[0]
        if not any(ui.rpy):
            inertial = Inertial(mass=_num(ui.mass), com=tuple(map(_num, ui.xyz)), inertia=tuple(map(_num, ui.inertia)))
            if _is_empty(ui):
                check_inertial(source, label, inertial, {}, strict=strict)
            return inertial
    masses, coms, tensors = [], [], []
    for name, X, ui in with_data:
        F = _floats(_compose(X, _transform(ui)))       # inertial frame in the body frame
        R, p = F[:3, :3], F[:3, 3]
        xx, yy, zz, xy, xz, yz = ui.inertia
        I = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        masses.append(ui.mass)
        coms.append(p)
        tensors.append(R @ I @ R.T)
    m = float(sum(masses))
    if len(with_data) == 1:
        com, I = coms[0], tensors[0]
    else:
        com = sum(mk * ck for mk, ck in zip(masses, coms)) / m if m > 0 else np.zeros(3)
        I = np.zeros((3, 3))
        for mk, ck, Ik in zip(masses, coms, tensors):
            d = ck - com
            I = I + Ik + mk * (float(d @ d) * np.eye(3) - np.outer(d, d))    # parallel-axis theorem
    I = (I + I.T) / 2
    inertial = _inertial_expr(m, com, I)
    if len(with_data) > 1 or all(_is_empty(ui) for _, _, ui in with_data):
        check_inertial(source, label, inertial, {}, strict=strict)
    return inertial


def _check(source, field, ui: URDFInertial, *, strict, warn):
    inertial = Inertial(mass=_num(ui.mass), com=tuple(map(_num, ui.xyz)), inertia=tuple(map(_num, ui.inertia)))
    if warn:
        check_inertial(source, field, inertial, {}, strict=strict)
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PhysicalWarning)
        check_inertial(source, field, inertial, {}, strict=False)
