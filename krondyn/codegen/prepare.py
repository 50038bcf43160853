"""Before code generation: choose the runtime parameters, fold every other
value into the description, and hash the result.

* ``free=None`` — every parameter value is folded in; the model's only
  inputs are the joint states.
* ``free=("m2", "g")`` — those names stay runtime inputs (``params=``).
* ``free="inertial"`` — each link's ten inertial entries (mass, centre of
  mass, inertia about the centre of mass) become fresh runtime parameters
  ``m{i}, c{i}x, c{i}y, c{i}z, I{i}xx, I{i}yy, I{i}zz, I{i}xy, I{i}xz, I{i}yz``
  (i = 1..n), with the robot's numbers as their default values.

Exact trigonometry: a sine or cosine whose argument is, once values are
folded in, a multiple of π/2 to within 8 ulps of 1, absolutely (``SNAP_TOLERANCE``; (``alpha: pi/2``, or a
parameter with value 1.5707963267948966) is replaced by its exact value 0 or
±1; rotation entries of the fixed transforms within 1e-15 of 0 or ±1 (as a
URDF ``rpy`` gives after ``sin`` of a float) are snapped too. So a DH twist
of 90° gives cos α = 0 in the generated code, not 6e-17.
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, replace

import symengine as se

from ..errors import KrondynError, OptionError
from ..robot import COM_FIELDS, Inertial, Robot, map_expressions, parameter_name
from ..version import __version__

__all__ = ["Prepared", "prepare", "inertial_names", "description_hash"]



@dataclass(frozen=True)
class Prepared:
    """A robot ready for code generation.

    Attributes
    ----------
    robot : Robot
        Every expression uses only q and the names in *free*.
    free : tuple of str
        The runtime parameters, in the order of the ``params`` argument.
    defaults : tuple of float
        Their default values (NaN where the description gives none).
    key : str
        sha256 (hex) of what determines the generated code.
    robot_hash : str
        sha256 (hex) of the original description (``Robot.canonical()``).
    """
    robot: Robot
    free: tuple[str, ...]
    defaults: tuple[float, ...]
    key: str
    robot_hash: str


def description_hash(robot: Robot) -> str:
    """sha256 (hex) of ``robot.canonical()``."""
    return hashlib.sha256(robot.canonical().encode()).hexdigest()


def inertial_names(robot: Robot) -> tuple[str, ...]:
    """The names ``free="inertial"`` gives: 10 per link, link by link."""
    taken = _outside_inertial_symbols(robot)
    out = []
    for i in range(1, len(robot.links) + 1):      # every link (a mimic joint's too)
        for quantity, axes in COM_FIELDS:
            name = parameter_name(quantity, i, axes)
            while name in taken:
                name += "_"
            out.append(name)
    return tuple(out)


def _outside_inertial_symbols(robot: Robot) -> set[str]:
    names: set[str] = set()

    def add(e):
        names.update(str(s) for s in e.free_symbols)

    for e in robot.gravity:
        add(e)
    for link in robot.links:
        for row in (*link.origin, *link.tip):
            for e in row:
                add(e)
        for e in link.axis:
            add(e)
        if link.actuator is not None:
            a = link.actuator
            for e in (a.gear_ratio, a.rotor_inertia, a.viscous, *a.coulomb, *(a.sigmoid or ())):
                add(e)
    return names


def _with_inertial_symbols(robot: Robot) -> Robot:
    names = inertial_names(robot)
    values = {se.Symbol(k): v for k, v in robot.parameters}
    params = dict(robot.parameters)
    links = []
    for i, link in enumerate(robot.links):
        entries = (link.inertial.mass, *link.inertial.com, *link.inertial.inertia)
        syms = [se.Symbol(names[10 * i + k]) for k in range(10)]
        for s, e in zip(syms, entries):
            e = e.subs(values) if e.free_symbols else e
            params.pop(str(s), None)
            if not e.free_symbols:
                params[str(s)] = float(e)
        links.append(replace(link, inertial=Inertial(syms[0], tuple(syms[1:4]), tuple(syms[4:10]))))
    return replace(robot, links=tuple(links), parameters=tuple(sorted(params.items())))


def _resolve_free(robot: Robot, free) -> tuple[Robot, tuple[str, ...]]:
    if free is None:
        return robot, ()
    if isinstance(free, str):
        free = (free,)
    try:
        free = tuple(free)
    except TypeError:
        raise OptionError(f"free: expected None, 'inertial' or a sequence of names, got {free!r}") from None
    names: list[str] = []
    if "inertial" in free:
        robot = _with_inertial_symbols(robot)
        names.extend(inertial_names_of(robot))
    used = set(robot.symbols)
    for name in free:
        if name == "inertial":
            continue
        if not isinstance(name, str):
            raise KrondynError(f"free: names must be strings, got {name!r}")
        if name not in used:
            raise KrondynError(f"free: {name!r} is not a parameter of {robot.name} "
                               f"(it uses: {', '.join(robot.symbols) or 'none'})")
        if name not in names:
            names.append(name)
    return robot, tuple(names)


def inertial_names_of(robot: Robot) -> list[str]:
    """The inertial symbols of a robot made by ``free="inertial"``, in order."""
    out = []
    for link in robot.links:
        for e in (link.inertial.mass, *link.inertial.com, *link.inertial.inertia):
            out.append(str(e))
    return out


#: how far (absolutely, in rad) a folded angle may be from a multiple of π/2 to be snapped:
#: a few ulps of 2π. Absolute, so that a huge angle (1e16, whose ulp is 2) is never snapped —
#: it means the same whether written as a number or through a parameter.
SNAP_TOLERANCE = 8 * 2.220446049250313e-16


def _near_half_pi_multiple(x: float):
    """k mod 4 if *x* is within :data:`SNAP_TOLERANCE` of k π/2, else None.

    >>> _near_half_pi_multiple(1.5707963267948966), _near_half_pi_multiple(1e16)
    (1, None)
    """
    if not math.isfinite(x) or abs(x) > 1e6:
        return None
    k = round(x / (math.pi / 2))
    if abs(x - k * (math.pi / 2)) <= SNAP_TOLERANCE:
        return k % 4
    return None


def _exact_trig(expr, values: dict):
    """Replace sin/cos of arguments that fold to a multiple of π/2 by 0, ±1."""
    if not expr.free_symbols and not _has_trig(expr):
        return expr
    rep = {}
    for atom in expr.atoms(se.sin, se.cos):
        arg = atom.args[0]
        if not arg.free_symbols:
            continue  # already exact (SymEngine evaluated it if it could)
        if any(s not in values for s in arg.free_symbols):
            continue
        k = _near_half_pi_multiple(float(arg.subs(values)))
        if k is None:
            continue
        if isinstance(atom, se.sin):
            rep[atom] = se.Integer((0, 1, 0, -1)[k])
        else:
            rep[atom] = se.Integer((1, 0, -1, 0)[k])
    return expr.subs(rep) if rep else expr


def _has_trig(expr) -> bool:
    return bool(expr.atoms(se.sin, se.cos))


def _snap_rotation(t):
    """Rotation entries within 1e-15 of 0 or ±1 (floats) become exact."""
    rows = []
    for r, row in enumerate(t):
        out = []
        for c, e in enumerate(row):
            if r < 3 and c < 3 and not e.free_symbols and isinstance(e, se.RealDouble):
                x = float(e)
                if abs(x) <= 1e-15:
                    e = se.Integer(0)
                elif abs(abs(x) - 1) <= 1e-15:
                    e = se.Integer(1 if x > 0 else -1)
            out.append(e)
        rows.append(tuple(out))
    return tuple(rows)


def _fold(robot: Robot, keep: tuple[str, ...]) -> Robot:
    values = {se.Symbol(k): se.RealDouble(v) for k, v in robot.parameters if k not in keep}

    def f(e):
        if not e.free_symbols:
            return e
        e = _exact_trig(e, values)
        return e.subs(values) if values and e.free_symbols else e

    kept = tuple((k, v) for k, v in robot.parameters if k in keep)
    return map_expressions(robot, f, transform=_snap_rotation, parameters=kept)


def prepare(robot: Robot, free=None, *, options: str = "") -> Prepared:
    """Fold *robot*'s values into its description, keeping *free* symbolic.

    Parameters
    ----------
    robot : Robot
    free : None, "inertial" or sequence of str
        Runtime parameters (see the module docstring); ``"inertial"`` may
        also appear inside a sequence, next to other names.
    options : str
        Text of the code-generation options, part of :attr:`Prepared.key`.

    Raises
    ------
    KrondynError
        A name in *free* is not a parameter of the robot, or a parameter outside *free* has no value.
        (The entries' numbers are checked by :meth:`krondyn.robot.Robot.check` when the robot
        is made.)
    """

    robot_hash = description_hash(robot)
    work, names = _resolve_free(robot, free)
    missing = [s for s in work.free_symbols if s not in names]
    if missing:
        raise KrondynError(f"{robot.source}: parameters: {work.describe_missing(missing)} "
                           "(give a value in the file, --set NAME=VALUE, or list the names in free=)")
    values = work.values
    defaults = tuple(float(values[k]) if k in values else math.nan for k in names)
    folded = _fold(work, names)
    # every numeric entry was checked when the robot was made (krondyn.load) and when its values
    # changed (Robot.with_parameters): Robot.check
    text = replace(folded, parameters=(), notes=()).canonical()
    key_src = "\n".join([f"krondyn {__version__}", f"free={list(names)}", f"options={options}", text])
    key = hashlib.sha256(key_src.encode()).hexdigest()
    return Prepared(folded, names, defaults, key, robot_hash)
