"""The robot description: a kinematic tree of links (frozen dataclasses).

Conventions (see ``docs/conventions.md``):

* Each link has a parent: ``Link.parent`` is the index of the parent link (None: the
  base), by default the previous link, so that a serial chain needs no parents at all.
  Parents come before their children (depth-first order, as Pinocchio orders a
  URDF's joints).
* Link frame i is ``T_0_i = T_0_{λ(i)} · origin_i · motion_i(q_i) · tip_i``
  (paper eq. 15, with λ(i) the parent; i − 1 on a chain), where ``motion_i`` is a rotation about (revolute) or a
  translation along (prismatic) the unit vector ``axis_i`` of the frame after
  ``origin_i``. Standard DH puts the DH transform in ``tip``, modified DH in
  ``origin``, URDF the joint's ``<origin>`` in ``origin``.
* ``Inertial.com`` is r_Ci, the centre of mass in link frame i; the inertia
  tensor I_i is about the centre of mass with axes parallel to frame i
  (paper eq. 19), stored as its entries (xx, yy, zz, xy, xz, yz).
* ``gravity`` is the vector g^0 in the base frame (paper eq. 17); on a floating base
  (:class:`Base`) in the world frame.
* ``base`` says whether the base is fixed to the world or floats (Pinocchio's free-flyer
  convention: ``docs/conventions.md``, "Floating bases").

Every entry is a SymEngine expression over named parameters; ``parameters``
gives numbers for any subset of the names.
"""
from __future__ import annotations

import enum
import os
from dataclasses import dataclass, field
from functools import cached_property

import symengine as se

from .description import check_description
from .errors import KrondynError, TreeError

__all__ = ["exact_text", "PREVIOUS", "JointType", "Convention", "DH", "Inertial", "Actuator", "Limits", "Mimic", "MAX_MIMIC",
           "Link", "Frame", "Robot",
           "substitute", "map_expressions", "Transform", "IDENTITY", "TreeError", "COM_FIELDS", "STANDARD_FIELDS",
           "ACTUATOR_FIELDS", "SIGMOID_FIELD", "parameter_name", "split_name", "require_robot", "BaseType", "Base",
           "FIXED_BASE", "require_fixed_base"]

# --- One naming scheme for per-link parameters (docs/conventions.md) ------------------------
# The quantity, the link number, then the axes: m1, c1x, I1xx, h2y, IO3xz, Jm4. The same names
# are used by free="inertial" (krondyn.compile, export), the regressor's standard parameters and
# the built-in robot files.

#: The ten inertial parameters of link i about its centre of mass, as a robot file gives them:
#: mass, centre of mass r_C in link frame i, inertia tensor I_C (axes of frame i).
COM_FIELDS = (("m", ""), ("c", "x"), ("c", "y"), ("c", "z"), ("I", "xx"), ("I", "yy"), ("I", "zz"),
              ("I", "xy"), ("I", "xz"), ("I", "yz"))
#: The ten standard parameters of link i, linear in the dynamics (the regressor's θ): mass, first
#: moment h = m r_C, inertia tensor I_O about the origin of frame i (I_O = I_C + m S(r_C)ᵀS(r_C)).
STANDARD_FIELDS = (("m", ""), ("h", "x"), ("h", "y"), ("h", "z"), ("IO", "xx"), ("IO", "yy"), ("IO", "zz"),
                   ("IO", "xy"), ("IO", "xz"), ("IO", "yz"))
#: The motor-side actuator parameters of link i: rotor inertia, viscous, Coulomb Tc⁺ and Tc⁻.
ACTUATOR_FIELDS = (("Jm", ""), ("B", ""), ("Tcp", ""), ("Tcn", ""))
#: The joint-side sigmoid friction amplitude φ1 of link i (the regressor's parameter where the
#: actuator has a sigmoid friction; φ2, φ3 stay as given, :class:`Actuator`).
SIGMOID_FIELD = ("Fs", "")


def exact_text(expr) -> str:
    """A text that identifies the SymEngine expression *expr* exactly, for hashing.

    ``str()`` prints floats to 15 significant digits, so ``1e16 + 2`` and ``1e16``
    print alike; here a float is written by its exact binary value (``float.hex``),
    integers and rationals in full, symbols by name, and every other node as its type
    with its arguments (those of sums and products sorted, so that the text does not
    depend on SymEngine's internal order).

    >>> import symengine as se
    >>> exact_text(se.RealDouble(1e16 + 2)) != exact_text(se.RealDouble(1e16))
    True
    >>> exact_text(se.Symbol("m2") * se.RealDouble(0.5))
    "Mul(f0x1.0000000000000p-1,s'm2')"
    """
    # no memo by expression: SymEngine's == holds for 0.0 and -0.0; the walk is as long as str()'s
    if isinstance(expr, (int, float)) and not isinstance(expr, bool):
        expr = se.sympify(expr)
    if isinstance(expr, se.RealDouble):
        out = "f" + float(expr).hex()
    elif isinstance(expr, se.ComplexDouble):
        z = complex(expr)
        out = f"z{z.real.hex()},{z.imag.hex()}"
    elif isinstance(expr, (se.Integer, se.Rational)):
        out = f"r{expr}"
    elif isinstance(expr, se.Symbol):
        out = f"s{str(expr)!r}"
    else:
        args = [exact_text(a) for a in expr.args]
        if isinstance(expr, (se.Add, se.Mul)):
            args.sort()
        name = type(expr).__name__
        if not args:
            out = f"{name}:{expr}"           # pi, E, I, oo, nan: exact by name
        else:
            fname = getattr(expr, "get_name", None)
            head = f"{name}:{fname()}" if callable(fname) else name
            out = f"{head}({','.join(args)})"
    return out


def parameter_name(quantity: str, i: int, axes: str = "") -> str:
    """The name of a per-link parameter: ``parameter_name("I", 2, "xy") == "I2xy"``.

    Examples
    --------
    >>> [parameter_name(q, 1, a) for q, a in COM_FIELDS[:5]]
    ['m1', 'c1x', 'c1y', 'c1z', 'I1xx']
    """
    return f"{quantity}{i}{axes}"


def split_name(name: str) -> tuple[str, int, str] | None:
    """The inverse of :func:`parameter_name`: ``"IO3xz"`` → ``("IO", 3, "xz")``; None for a
    name not of that form.

    Examples
    --------
    >>> split_name("IO3xz"), split_name("Tcp2"), split_name("l1x2")
    (('IO', 3, 'xz'), ('Tcp', 2, ''), None)
    """
    import re
    m = re.match(r"^([A-Za-z]+?)([1-9][0-9]*)(x|y|z|xx|yy|zz|xy|xz|yz|)$", name)
    return None if m is None else (m.group(1), int(m.group(2)), m.group(3))


Expr = se.Basic
#: A homogeneous transform as a 4×4 tuple of tuples of expressions.
Transform = tuple[tuple[Expr, ...], ...]
IDENTITY: Transform = tuple(tuple(se.Integer(int(i == j)) for j in range(4)) for i in range(4))


class JointType(str, enum.Enum):
    """How a joint moves: about its axis (revolute) or along it (prismatic)."""
    REVOLUTE = "revolute"
    PRISMATIC = "prismatic"


class Convention(str, enum.Enum):
    """Denavit–Hartenberg convention of a DH table.

    ``STANDARD`` (Spong, Siciliano): T = Rz(θ) Tz(d) Tx(a) Rx(α).
    ``MODIFIED`` (Craig): T = Rx(α_{i-1}) Tx(a_{i-1}) Rz(θ_i) Tz(d_i).
    """
    STANDARD = "standard"
    MODIFIED = "modified"


@dataclass(frozen=True)
class DH:
    """One row of a DH table (the joint variable is added to theta or d)."""
    theta: Expr
    d: Expr
    a: Expr
    alpha: Expr


@dataclass(frozen=True)
class Inertial:
    """Mass m_i, centre of mass r_Ci (link frame) and inertia I_i about the
    centre of mass, entries (xx, yy, zz, xy, xz, yz)."""
    mass: Expr
    com: tuple[Expr, Expr, Expr]
    inertia: tuple[Expr, Expr, Expr, Expr, Expr, Expr]

    @property
    def tensor(self) -> tuple[tuple[Expr, ...], ...]:
        """I_i as a 3×3 tuple of tuples."""
        xx, yy, zz, xy, xz, yz = self.inertia
        return ((xx, xy, xz), (xy, yy, yz), (xz, yz, zz))


@dataclass(frozen=True)
class Actuator:
    r"""A geared motor, given at the motor side as in Corke's toolbox, and optionally a
    joint-side sigmoid friction (Gaz et al. 2019).

    Joint-side effects: G² Jm on M's diagonal; friction G² B q̇ + |G| Tc± and, with
    ``sigmoid = (φ1, φ2, φ3)`` (joint side, not scaled by G: N·m or N, s/rad, rad/s),

    .. math::
       \tau_s = \frac{\varphi_1}{1 + e^{-\varphi_2(\dot q + \varphi_3)}} - \frac{\varphi_1}{1 + e^{-\varphi_2\varphi_3}}
               = \frac{\varphi_1}{2}\Big(\tanh\frac{\varphi_2(\dot q + \varphi_3)}{2} - \tanh\frac{\varphi_2\varphi_3}{2}\Big)

    (zero at rest; the tanh form, which every backend evaluates, cannot overflow).
    """
    gear_ratio: Expr
    rotor_inertia: Expr
    viscous: Expr
    coulomb: tuple[Expr, Expr]  # (Tc+, Tc-)
    sigmoid: tuple[Expr, Expr, Expr] | None = None   # (φ1, φ2, φ3), joint side


@dataclass(frozen=True)
class Limits:
    """Joint limits, numbers (None where not given): position (lower, upper) in rad or m,
    velocity and acceleration bounds on |q̇|, |q̈|. Used by :func:`krondyn.excite`."""
    position: tuple[float, float] | None = None
    velocity: float | None = None
    acceleration: float | None = None


@dataclass(frozen=True)
class Mimic:
    """A mimic joint: this link's joint variable follows another's, q = a·q_leader + b.

    *leader* is the 0-based index of the leading link in :attr:`Robot.links` (any other link
    whose joint is not a mimic joint itself), *multiplier* a and *offset* b finite numbers
    (a ≠ 0; rad/rad, m/m, rad/m or m/rad as the two joints' kinds make it; b in the
    follower's unit). A mimic joint has no coordinate of its own: the model's coordinates are
    the independent joints, and the full joint vector is q_full = G q + b
    (:meth:`Robot.mimic_map`, ``docs/architecture.md`` "Mimic joints").
    """
    leader: int
    multiplier: float = 1.0
    offset: float = 0.0


class BaseType(str, enum.Enum):
    """How the base moves: fixed to the world, or floating (a free 6-DoF root joint)."""
    FIXED = "fixed"
    FLOATING = "floating"


@dataclass(frozen=True)
class Base:
    """The base of a robot: fixed to the world, or a free rigid body (Pinocchio's free-flyer).

    On a floating base the configuration is q = [p_WB, quaternion (x, y, z, w), joints]
    (nq = n + 7) and the velocity v = [linear velocity of the base origin in the base frame,
    angular velocity in the base frame, joint rates] (nv = n + 6); the gravity vector is
    given in the world frame (``docs/conventions.md``, "Floating bases").

    Attributes
    ----------
    type : BaseType
    name : str
        The base body's name (a URDF's root link; frame 0 of the links).
    inertial : Inertial or None
        Floating bases only: the base body's mass, centre of mass and inertia in the base
        frame (the links a URDF fixes to the root are merged into it); None: massless.
    """
    type: BaseType = BaseType.FIXED
    name: str = "base"
    inertial: Inertial | None = None

    def __post_init__(self):
        if not isinstance(self.type, BaseType):
            raise KrondynError(f"base.type: expected a BaseType (fixed or floating), got {self.type!r}")
        if self.inertial is not None and self.type is BaseType.FIXED:
            raise KrondynError("base.inertial: a fixed base has no inertial data (it does not move)")

    @property
    def floating(self) -> bool:
        """Whether the base floats."""
        return self.type is BaseType.FLOATING


#: The default :attr:`Robot.base`: fixed to the world.
FIXED_BASE = Base()


class _Previous(enum.Enum):
    PREVIOUS = "the previous link"

    def __repr__(self) -> str:
        return "PREVIOUS"


#: The default of :attr:`Link.parent`: the link before it in the robot (the base for the first
#: link). :class:`Robot` replaces it by that index (or None), so a chain's links compare equal
#: however their parents were given.
PREVIOUS = _Previous.PREVIOUS


@dataclass(frozen=True)
class Link:
    """One link and the joint that moves it (*limits*: the joint's, where known).

    *parent* is the 0-based index of the parent link in :attr:`Robot.links` (None: the link
    hangs from the base), by default :data:`PREVIOUS`, the link before it. *mimic*, where
    given, makes the joint follow another link's joint (:class:`Mimic`).
    """
    name: str
    joint: JointType
    origin: Transform
    axis: tuple[Expr, Expr, Expr]
    tip: Transform
    inertial: Inertial
    dh: DH | None = None
    actuator: Actuator | None = None
    limits: Limits | None = None
    parent: int | None | _Previous = PREVIOUS
    mimic: Mimic | None = None


@dataclass(frozen=True)
class Frame:
    """A named frame fixed to a link: ``T_0_frame = T_0_link · transform``.

    *link* is the 0-based index of the link in :attr:`Robot.links` (None: the base, frame 0);
    *transform* the fixed 4×4 transform from that link's frame. A URDF link merged through
    fixed joints (a hand, a flange, a sensor, a foot) is one; so is each entry of a robot
    file's ``frames:`` key. The tool frame is the frame ``"tool"`` (link n, :attr:`Robot.tool`),
    which :meth:`Robot.frame` resolves too.
    """
    name: str
    link: int | None
    transform: Transform


@dataclass(frozen=True)
class Robot:
    """A kinematic tree of ``n`` links (a serial chain by default), gravity and parameter
    values.

    Build one with :func:`krondyn.load`; it never changes after that. In Jupyter it shows
    as its picture at q = 0 (``_repr_png_``, :func:`krondyn.viz.robot_png`, set by
    :mod:`krondyn.viz`, which ``import krondyn`` imports; matplotlib only on the first picture).
    Each link's :attr:`Link.parent` is checked: an index of an earlier link, or None (the base).

    Raises
    ------
    TreeError
        A parent that is not an earlier link's index (this also rules out cycles).
    """
    name: str
    links: tuple[Link, ...]
    gravity: tuple[Expr, Expr, Expr]
    parameters: tuple[tuple[str, float], ...] = ()
    convention: Convention | None = None
    source: str = "<robot>"
    #: T_n_tool, the tool frame: a fixed transform from link frame n (default identity)
    tool: Transform = IDENTITY
    notes: tuple[str, ...] = field(default=(), compare=False)
    #: named frames fixed to links (URDF links merged through fixed joints, ``frames:``); the
    #: tool frame is not among them (it is ``tool``, named ``"tool"``)
    frames: tuple[Frame, ...] = ()

    #: fixed to the world (default) or floating (:class:`Base`)
    base: Base = FIXED_BASE

    def __post_init__(self):
        from dataclasses import replace
        self._check_frames()
        if not isinstance(self.base, Base):
            raise KrondynError(f"{self.source}: base: expected a krondyn.robot.Base, got {type(self.base).__name__}")
        links = list(self.links)
        changed = False
        for i, link in enumerate(links):
            p = link.parent
            if p is PREVIOUS:
                links[i] = replace(link, parent=None if i == 0 else i - 1)
                changed = True
            elif p is not None and (isinstance(p, bool) or not isinstance(p, int) or not 0 <= p < i):
                raise TreeError(f"{self.source}: links[{i + 1}] ({link.name}): parent must be the index of an "
                                f"earlier link (0..{i - 1}) or None (the base), got {p!r}"
                                if i else f"{self.source}: links[1] ({link.name}): the first link's parent "
                                f"must be None (the base), got {p!r}")
        if changed:
            object.__setattr__(self, "links", tuple(links))
        for i, link in enumerate(links):
            if link.mimic is not None:
                _check_mimic(self, i, link)

    def _check_frames(self) -> None:
        """Frame names unique, none a link's name or ``"tool"``; each on a link of the robot."""
        names = {link.name for link in self.links}
        seen = set()
        for k, fr in enumerate(self.frames):
            where = f"{self.source}: frames[{k + 1}] ({fr.name})"
            if fr.name in seen or fr.name == "tool":
                raise TreeError(f"{where}: the name is used twice (or is 'tool', the tool frame)")
            if fr.name in names:
                raise TreeError(f"{where}: a link has this name; a frame needs a name of its own")
            if fr.link is not None and (isinstance(fr.link, bool) or not isinstance(fr.link, int)
                                        or not 0 <= fr.link < len(self.links)):
                raise TreeError(f"{where}: link must be a link's index 0..{len(self.links) - 1} or None "
                                f"(the base), got {fr.link!r}")
            seen.add(fr.name)

    def frame(self, name: str) -> Frame:
        """The frame named *name*: a link's frame (identity transform), ``"tool"`` or one of
        :attr:`frames`.

        Raises
        ------
        KrondynError
            No link or frame has that name.

        Examples
        --------
        >>> import krondyn
        >>> krondyn.load("planar2r").frame("tool").link
        1
        """
        if name == "tool":
            return Frame("tool", len(self.links) - 1, self.tool)
        for i, link in enumerate(self.links):
            if link.name == name:
                return Frame(name, i, IDENTITY)
        for fr in self.frames:
            if fr.name == name:
                return fr
        raise KrondynError(f"{self.source}: no link or frame named {name[:60]!r}")

    @cached_property
    def parents(self) -> tuple[int | None, ...]:
        """λ(i) for every link: the 0-based index of its parent, None for the base."""
        return tuple(link.parent for link in self.links)

    @cached_property
    def is_chain(self) -> bool:
        """Whether every link's parent is the link before it (a serial chain)."""
        return all(p == (None if i == 0 else i - 1) for i, p in enumerate(self.parents))

    def children(self, i: int | None) -> tuple[int, ...]:
        """The links whose parent is link *i* (0-based; None: the links on the base), in order.

        >>> import krondyn
        >>> krondyn.load("planar2r").children(0), krondyn.load("planar2r").children(None)
        ((1,), (0,))
        """
        return tuple(k for k, p in enumerate(self.parents) if p == i)

    def ancestors(self, i: int) -> tuple[int, ...]:
        """The links strictly above link *i* (0-based), from the base down."""
        out = []
        p = self.parents[i]
        while p is not None:
            out.append(p)
            p = self.parents[p]
        return tuple(reversed(out))

    def support(self, i: int) -> tuple[int, ...]:
        """κ(i): the joints that move link *i* — its ancestors and i itself, base first. The
        columns of J_T_i, J_R_i that can be non-zero (paper eqs 23–25 on a tree).

        >>> import krondyn
        >>> krondyn.load("paper-3link").support(2)
        (0, 1, 2)
        """
        return (*self.ancestors(i), i)

    @property
    def n(self) -> int:
        """Number of coordinates: the joints, less the mimic joints (which follow a leader)."""
        return len(self.links) - sum(link.mimic is not None for link in self.links)

    @cached_property
    def has_mimic(self) -> bool:
        """Whether a link's joint is a mimic joint (:class:`Mimic`)."""
        return any(link.mimic is not None for link in self.links)

    @cached_property
    def coordinate_of(self) -> tuple[int, ...]:
        """For every link (0-based), the index of the coordinate that moves it: its own, or
        its leader's for a mimic joint. Without mimic joints, ``(0, 1, …, n − 1)``.

        >>> import krondyn
        >>> krondyn.load("planar2r").coordinate_of
        (0, 1)
        """
        own: dict[int, int] = {}
        for i, link in enumerate(self.links):
            if link.mimic is None:
                own[i] = len(own)
        return tuple(own[i] if link.mimic is None else own[link.mimic.leader] for i, link in enumerate(self.links))

    @cached_property
    def coordinate_links(self) -> tuple[Link, ...]:
        """The links that own a coordinate (every link but the mimic joints'), in coordinate
        order: what per-coordinate consumers (limits, units, run-file joint names) read."""
        return tuple(link for link in self.links if link.mimic is None)

    def joint_variable(self, i: int, q=None):
        """The joint variable of link *i* (0-based) as an expression of the coordinates *q*
        (default :attr:`q`): q_c, or a·q_c + b for a mimic joint (:class:`Mimic`)."""
        q = self.q if q is None else q
        link, c = self.links[i], self.coordinate_of[i]
        if link.mimic is None:
            return q[c]
        return _mimic_number(link.mimic.multiplier) * q[c] + _mimic_number(link.mimic.offset)

    def joint_rate(self, i: int, qd=None):
        """The rate of link *i*'s joint (0-based) from the coordinate rates *qd* (default
        :attr:`qd`): q̇_c, or a·q̇_c for a mimic joint (also the form of accelerations)."""
        qd = self.qd if qd is None else qd
        link, c = self.links[i], self.coordinate_of[i]
        return qd[c] if link.mimic is None else _mimic_number(link.mimic.multiplier) * qd[c]

    def mimic_map(self) -> tuple[tuple[tuple[float, ...], ...], tuple[float, ...]]:
        """(G, b) of q_full = G q + b: G (one row per link, one column per coordinate, constant)
        and b (one entry per link), as tuples of floats. q̇_full = G q̇, q̈_full = G q̈, and the
        model is M = Gᵀ M_full G, C = Gᵀ C_full G, g = Gᵀ g_full, τ = Gᵀ τ_full (virtual work).

        >>> import krondyn
        >>> krondyn.load("planar2r").mimic_map()
        (((1.0, 0.0), (0.0, 1.0)), (0.0, 0.0))
        """
        G, b = [], []
        for i, link in enumerate(self.links):
            row = [0.0] * self.n
            row[self.coordinate_of[i]] = 1.0 if link.mimic is None else float(link.mimic.multiplier)
            G.append(tuple(row))
            b.append(0.0 if link.mimic is None else float(link.mimic.offset))
        return tuple(G), tuple(b)

    def without_mimic(self) -> "Robot":
        """A copy whose mimic joints are independent joints (every link a coordinate): the full
        description the mimic projection starts from, and what ``mimic=False`` loads."""
        if not self.has_mimic:
            return self
        from dataclasses import replace
        return replace(self, links=tuple(replace(link, mimic=None) for link in self.links))

    @property
    def floating(self) -> bool:
        """Whether the base floats (:class:`Base`)."""
        return self.base.floating

    @property
    def nq(self) -> int:
        """Size of the configuration q: n, or n + 7 on a floating base (position, quaternion x, y, z, w).

        >>> import krondyn
        >>> krondyn.load("planar2r").nq
        2
        """
        return self.n + (7 if self.floating else 0)

    @property
    def nv(self) -> int:
        """Size of the velocity v: n, or n + 6 on a floating base (linear, angular in the base frame)."""
        return self.n + (6 if self.floating else 0)

    @cached_property
    def q(self) -> tuple[se.Symbol, ...]:
        """Joint variables q1..qn."""
        return tuple(se.Symbol(f"q{i + 1}") for i in range(self.n))

    @cached_property
    def qd(self) -> tuple[se.Symbol, ...]:
        """Joint rates qd1..qdn."""
        return tuple(se.Symbol(f"qd{i + 1}") for i in range(self.n))

    @cached_property
    def qdd(self) -> tuple[se.Symbol, ...]:
        """Joint accelerations qdd1..qddn."""
        return tuple(se.Symbol(f"qdd{i + 1}") for i in range(self.n))

    @property
    def values(self) -> dict[str, float]:
        """The parameter values as a new dict."""
        return dict(self.parameters)

    @cached_property
    def symbols(self) -> tuple[str, ...]:
        """Sorted names of every parameter used by the description."""
        names: set[str] = set()
        for expr in self._expressions():
            names.update(str(s) for s in expr.free_symbols)
        return tuple(sorted(names))

    @property
    def free_symbols(self) -> tuple[str, ...]:
        """Names used by the description that have no value."""
        values = self.values
        return tuple(s for s in self.symbols if s not in values)

    def _expressions(self):
        yield from self.gravity
        for link in self.links:
            for row in (*link.origin, *link.tip):
                yield from row
            yield from link.axis
            yield link.inertial.mass
            yield from link.inertial.com
            yield from link.inertial.inertia
            if link.actuator is not None:
                a = link.actuator
                yield from (a.gear_ratio, a.rotor_inertia, a.viscous, *a.coulomb, *(a.sigmoid or ()))
        for row in self.tool:
            yield from row
        for frame in self.frames:
            for row in frame.transform:
                yield from row
        if self.base.inertial is not None:
            b = self.base.inertial
            yield b.mass
            yield from b.com
            yield from b.inertia

    def fields(self):
        """Yield ``(field, expression)`` for every expression of the description, with the
        field named as in a robot file (``links[2].mass``, ``links[1].d``, ``gravity[2]``)."""
        for k, e in enumerate(self.gravity):
            yield f"gravity[{k}]", e
        for i, link in enumerate(self.links, 1):
            where = f"links[{i}]"
            if link.dh is not None:
                for key in ("theta", "d", "a", "alpha"):
                    yield f"{where}.{key}", getattr(link.dh, key)
            else:
                for row in link.origin:
                    for e in row:
                        yield f"{where}.origin", e
                for e in link.axis:
                    yield f"{where}.axis", e
            yield f"{where}.mass", link.inertial.mass
            for e in link.inertial.com:
                yield f"{where}.com", e
            for e in link.inertial.inertia:
                yield f"{where}.inertia", e
            if link.actuator is not None:
                a = link.actuator
                for key, e in (("gear_ratio", a.gear_ratio), ("rotor_inertia", a.rotor_inertia),
                               ("viscous", a.viscous), ("coulomb", a.coulomb[0]), ("coulomb", a.coulomb[1])):
                    yield f"{where}.actuator.{key}", e
                for e in a.sigmoid or ():
                    yield f"{where}.actuator.sigmoid", e
        for row in self.tool:
            for e in row:
                yield "tool", e
        for frame in self.frames:
            for row in frame.transform:
                for e in row:
                    yield f"frames.{frame.name}", e
        if self.base.inertial is not None:
            b = self.base.inertial
            yield "base.mass", b.mass
            for e in b.com:
                yield "base.com", e
            for e in b.inertia:
                yield "base.inertia", e

    def where_used(self, name: str) -> tuple[str, ...]:
        """The fields whose expressions use the parameter *name*, in file order, each once.

        >>> import krondyn
        >>> krondyn.load("planar2r").where_used("l2")
        ('links[2].a', 'links[2].com', 'links[2].inertia')
        """
        out: list[str] = []
        for field, e in self.fields():
            if field not in out and any(str(s) == name for s in e.free_symbols):
                out.append(field)
        return tuple(out)

    def describe_missing(self, names=None) -> str:
        """``"no value for m3 (used in links[3].mass, links[3].inertia)"`` for the parameters
        in *names* (default :attr:`free_symbols`) — the text of a missing-value error."""
        names = self.free_symbols if names is None else names
        parts = []
        for name in names:
            used = self.where_used(str(name))
            parts.append(f"{name} (used in {', '.join(used)})" if used else str(name))
        return "no value for " + "; ".join(parts)

    def canonical(self) -> str:
        """A text that identifies the description exactly (for hashing): every number by its
        exact binary value (:func:`exact_text`), so descriptions that differ in the last bit
        of one float never share a cache key or a description sha256."""
        x = exact_text

        parts = [f"name={self.name!r}", f"gravity={[x(e) for e in self.gravity]}",
                 f"parameters={[(k, float(v).hex()) for k, v in sorted(self.parameters)]}"]
        for link in self.links:
            parts.append(repr((link.name, link.joint.value,
                               [[x(e) for e in row] for row in link.origin],
                               [x(e) for e in link.axis],
                               [[x(e) for e in row] for row in link.tip],
                               x(link.inertial.mass), [x(e) for e in link.inertial.com],
                               [x(e) for e in link.inertial.inertia],
                               None if link.actuator is None else
                               [x(link.actuator.gear_ratio), x(link.actuator.rotor_inertia),
                                x(link.actuator.viscous), [x(c) for c in link.actuator.coulomb]]
                               + ([] if link.actuator is None or link.actuator.sigmoid is None else
                                  [[x(c) for c in link.actuator.sigmoid]]))))
        if self.tool != IDENTITY:
            parts.append(f"tool={[[x(e) for e in row] for row in self.tool]}")
        for fr in self.frames:
            parts.append(f"frame={fr.name!r},{fr.link},{[[x(e) for e in row] for row in fr.transform]}")
        if not self.is_chain:           # a chain's text is as before trees existed
            parts.append(f"parents={list(self.parents)}")
        if self.has_mimic:              # so is a robot's without mimic joints
            parts.append("mimic=" + repr([None if link.mimic is None else
                                          (link.mimic.leader, float(link.mimic.multiplier).hex(),
                                           float(link.mimic.offset).hex()) for link in self.links]))
        if self.floating:               # a fixed base's text is as before floating bases existed
            b = self.base.inertial
            parts.append(f"base={self.base.type.value!r}, {self.base.name!r}, " + (
                "None" if b is None else repr([x(b.mass), [x(e) for e in b.com], [x(e) for e in b.inertia]])))
        return "\n".join(parts)

    def __repr__(self) -> str:
        """One line: name, n, joint types, convention, parameters, source (not every expression).

        >>> import krondyn
        >>> krondyn.load("planar2r")
        Robot('planar2r', n=2, joints='RR', standard DH, 6 parameters, source='planar2r')
        """
        kinds = "".join("R" if link.joint.value == "revolute" else "P" for link in self.links)
        conv = f"{self.convention.value} DH" if self.convention is not None else "general links"
        if self.floating:
            conv += ", floating base"
        return (f"Robot({self.name!r}, n={self.n}, joints={kinds!r}, {conv}, {len(self.parameters)} parameter"
                f"{'' if len(self.parameters) == 1 else 's'}, source={self.source!r})")

    def _repr_latex_(self) -> str:
        r"""The chain as a LaTeX table for Jupyter: per link the joint, its DH row with the joint
        variable added (or its axis, for general links) and the mass; up to
        :data:`LATEX_MAX_LINKS` links, else a one-line summary.

        >>> import krondyn
        >>> print(krondyn.load("planar2r")._repr_latex_().splitlines()[0])
        $$\text{planar2r: } n = 2\ \text{(standard DH)}\\
        """
        import sympy as sp

        def tex(e) -> str:
            return sp.latex(e._sympy_()) if hasattr(e, "_sympy_") else sp.latex(e)
        conv = f"{self.convention.value} DH" if self.convention is not None else "general links"
        head = r"\text{" + _latex_text(self.name) + r": } n = " + str(self.n) + r"\ \text{(" + conv + ")}"
        if self.n > LATEX_MAX_LINKS:
            return f"${head}$"
        dh = all(link.dh is not None for link in self.links)
        cols = (r"i & \text{joint} & \theta_i & d_i & a_i & \alpha_i & m_i" if dh
                else r"i & \text{joint} & \text{axis} & m_i")
        rows = []
        for i, link in enumerate(self.links, start=1):
            q = self.joint_variable(i - 1)
            kind = r"\text{" + link.joint.value + "}"
            if dh:
                theta = link.dh.theta + q if link.joint.value == "revolute" else link.dh.theta
                d = link.dh.d + q if link.joint.value == "prismatic" else link.dh.d
                cells = [tex(theta), tex(d), tex(link.dh.a), tex(link.dh.alpha)]
            else:
                cells = [r"(" + ", ".join(tex(a) for a in link.axis) + ")"]
            rows.append(" & ".join([str(i), kind, *cells, tex(link.inertial.mass)]))
        align = "c" * (7 if dh else 4)
        return (f"$${head}\\\\\n\\begin{{array}}{{{align}}}\n{cols} \\\\ \\hline\n"
                + " \\\\\n".join(rows) + "\n\\end{array}$$")

    def with_parameters(self, **values: float) -> "Robot":
        """A copy with some parameter values replaced or added, checked like a robot file.

        Raises
        ------
        RobotFileError
            Once the values are substituted, an entry is not a finite real number, an axis
            is not a unit vector, or an actuator or inertia is physically impossible
            (:meth:`check`; the physical warnings were given when the robot was read).
        """
        merged = dict(self.parameters)
        merged.update({k: float(v) for k, v in values.items()})
        robot = _replace(self, parameters=tuple(sorted(merged.items())))
        robot.check(physical_warnings=False)
        return robot

    def check(self, *, strict: bool = False, physical_warnings: bool = True) -> None:
        """Check every entry that is numeric once the parameter values are substituted.

        Errors (:class:`~krondyn.errors.RobotFileError`, naming the source and field): a value
        that is not a finite real number, a zero or non-unit joint axis, an impossible actuator
        or inertia; the inertial warnings (:class:`~krondyn.errors.PhysicalWarning`, errors if
        *strict*) only with *physical_warnings*. :func:`krondyn.load` and
        :meth:`with_parameters` run it; see :func:`krondyn.description.check_description`.
        """
        check_description(self, self.values, strict=strict, physical_warnings=physical_warnings)

    def without_values(self, names) -> "Robot":
        """A copy in which *names* keep no numeric value (they stay symbolic)."""
        names = set(names)
        return _replace(self, parameters=tuple((k, v) for k, v in self.parameters if k not in names))


#: the largest |multiplier| and |offset| of a mimic joint (docs/security.md): M grows with a², so
#: a bound keeps the projected model as far from overflow as the description's own numbers
MAX_MIMIC = 1e6


def _mimic_number(x: float):
    """A multiplier or offset as an exact SymEngine number where it is an integer."""
    x = float(x)
    return se.Integer(int(x)) if x.is_integer() and abs(x) < 2**53 else se.RealDouble(x)


def _check_mimic(robot: "Robot", i: int, link: Link) -> None:
    """The one-line errors of a bad :class:`Mimic` on link *i* (a TreeError naming the link)."""
    import math
    m = link.mimic
    where = f"{robot.source}: links[{i + 1}] ({link.name}): mimic"
    if not isinstance(m, Mimic):
        raise TreeError(f"{where}: expected a krondyn.robot.Mimic, got {type(m).__name__}")
    k = m.leader
    if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k < len(robot.links) or k == i:
        raise TreeError(f"{where}: the leader must be the index of another link (0..{len(robot.links) - 1}), "
                        f"got {k!r}")
    for name in ("multiplier", "offset"):
        v = getattr(m, name)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise TreeError(f"{where}: {name} must be a finite number, got {v!r}")
        if abs(v) > MAX_MIMIC:
            raise TreeError(f"{where}: {name} {v!r} is larger than {MAX_MIMIC:g} in magnitude (docs/security.md)")
    if m.multiplier == 0:
        raise TreeError(f"{where}: multiplier 0 makes the joint fixed; make it a fixed joint instead")
    leader = robot.links[k]
    if leader.mimic is not None:
        raise TreeError(f"{where}: it follows '{leader.name}', which is itself a mimic joint (of "
                        f"'{robot.links[leader.mimic.leader].name}'); a mimic chain is not supported: "
                        "make both follow the same independent joint")
    if link.actuator is not None and link.actuator.sigmoid is not None:
        raise TreeError(f"{where}: a mimic joint's actuator cannot have a sigmoid friction (its rate is "
                        "a multiple of the leader's, and the projected sigmoid is not of that form)")


#: :meth:`Robot._repr_latex_` shows the link table up to this many links, else a summary
LATEX_MAX_LINKS = 24


def _latex_text(name: str) -> str:
    """A name for LaTeX's ``\\text{...}``: ASCII letters, digits and ``-. `` kept, ``_`` escaped."""
    kept = "".join(ch for ch in name if (ch.isascii() and ch.isalnum()) or ch in "-_. ")
    return kept.replace("_", r"\_") or "robot"


def _replace(robot: Robot, **changes) -> Robot:
    from dataclasses import replace
    return replace(robot, **changes)


def substitute(robot: Robot, values: dict[str, float] | None = None, *, keep=()) -> Robot:
    """A copy of *robot* with parameter values folded into every expression.

    Parameters
    ----------
    robot : Robot
    values : mapping, optional
        Name → number; default: the robot's own ``parameters``.
    keep : iterable of str, keyword-only
        Names that stay symbolic (runtime inputs, e.g. for identification).

    Returns
    -------
    Robot

    Notes
    -----
    Numbers replace names only; exact constants such as ``pi/2`` stay exact, so
    ``cos(-pi/2)`` is 0 and not 6e-17.
    """
    if not isinstance(robot, Robot):
        robot = require_robot(robot)
    values = robot.values if values is None else dict(values)
    keep = set(keep)
    sub = {se.Symbol(k): se.RealDouble(v) for k, v in values.items() if k not in keep}
    if not sub:
        return robot

    def f(e):
        return e.subs(sub) if e.free_symbols else e

    kept = tuple((k, v) for k, v in robot.parameters if k in keep)
    return map_expressions(robot, f, parameters=kept)


def map_expressions(robot: Robot, f, *, transform=None, parameters=None) -> Robot:
    """A copy of *robot* with *f* applied to every expression of its description.

    *transform*, if given, post-processes each fixed 4×4 transform (after *f*
    has been applied to its entries); *parameters* replaces the parameter table.
    """
    from dataclasses import replace

    def ft(t):
        t = tuple(tuple(f(e) for e in row) for row in t)
        return transform(t) if transform is not None else t

    links = []
    for link in robot.links:
        inertial = Inertial(f(link.inertial.mass), tuple(map(f, link.inertial.com)),
                            tuple(map(f, link.inertial.inertia)))
        act = link.actuator
        if act is not None:
            act = Actuator(f(act.gear_ratio), f(act.rotor_inertia), f(act.viscous), tuple(map(f, act.coulomb)),
                           None if act.sigmoid is None else tuple(map(f, act.sigmoid)))
        dh = None if link.dh is None else DH(f(link.dh.theta), f(link.dh.d), f(link.dh.a), f(link.dh.alpha))
        links.append(replace(link, origin=ft(link.origin), axis=tuple(map(f, link.axis)), tip=ft(link.tip),
                             inertial=inertial, actuator=act, dh=dh))
    frames = tuple(replace(fr, transform=ft(fr.transform)) for fr in robot.frames)
    base = robot.base
    if base.inertial is not None:
        b = base.inertial
        base = replace(base, inertial=Inertial(f(b.mass), tuple(map(f, b.com)), tuple(map(f, b.inertia))))
    return replace(robot, links=tuple(links), gravity=tuple(map(f, robot.gravity)), tool=ft(robot.tool),
                   frames=frames, parameters=robot.parameters if parameters is None else parameters, base=base)


def require_robot(value, argument: str = "robot") -> Robot:
    """*value* if it is a :class:`Robot`; otherwise the one error every function of the
    public API that takes a robot raises (``derive``, ``kinematics``, ``substitute``,
    ``compile``, ``regressor``, ``identify``, ``excite``): a
    :class:`~krondyn.errors.KrondynError` naming *argument*, saying what was given and
    how to get a Robot (``krondyn.load`` for a name or path, ``.robot`` of a model).

    >>> require_robot("planar2r")
    Traceback (most recent call last):
    ...
    krondyn.errors.KrondynError: robot: expected a krondyn Robot (from krondyn.load), got a str: load it first, krondyn.load('planar2r')
    """
    if isinstance(value, Robot):
        return value
    hint = ""
    if isinstance(value, (str, os.PathLike)) and not isinstance(value, bytes):
        hint = f": load it first, krondyn.load({os.fspath(value)[:200]!r})"
    elif isinstance(getattr(value, "robot", None), Robot):
        hint = f": this {type(value).__name__} has one, pass its .robot"
    raise KrondynError(f"{argument}: expected a krondyn Robot (from krondyn.load), got {_kind(value)}{hint}")


def require_fixed_base(robot: Robot, what: str) -> Robot:
    """*robot* if its base is fixed; on a floating base the one error of every stage that does
    not take one yet (the regressor, the excitation, ``krondyn check``, the controllers of
    ``krondyn simulate``) (:class:`~krondyn.errors.FloatingBaseError`, naming *what*, e.g.
    ``"krondyn.compile"``).

    >>> import krondyn
    >>> robot = krondyn.load("planar2r")
    >>> require_fixed_base(robot, "krondyn.compile") is robot
    True
    """
    if robot.floating:
        from .errors import FloatingBaseError
        raise FloatingBaseError(f"{robot.source}: base: floating bases: {what} does not take one yet (krondyn.compile, "
                                "krondyn.derive, krondyn.simulate, eval and export do; docs/conventions.md, "
                                "'Floating bases')")
    return robot


def _kind(value) -> str:
    if value is None:
        return "None"
    name = type(value).__name__
    return f"{'an' if name[:1].lower() in 'aeiou' else 'a'} {name}"
