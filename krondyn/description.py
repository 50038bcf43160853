"""The checks of a description's numbers, where a :class:`~krondyn.robot.Robot` and
its readers share them.

Run when a robot file or URDF is read (:mod:`krondyn.io.robotfile`, :mod:`krondyn.io.urdf`)
and whenever parameter values change (:meth:`krondyn.robot.Robot.with_parameters`), so
that every Robot a user holds has finite, real entries, unit joint axes, possible
actuators and possible inertias once its values are substituted — and later stages
(code generation) need not check again. Imports nothing of krondyn but
:mod:`krondyn.errors` (the description module imports this one).
"""
from __future__ import annotations

import math
import warnings

import numpy as np
import symengine as se

from .errors import PhysicalWarning, RobotFileError, warn_user

__all__ = ["numeric", "axis_norm", "check_description", "check_actuator", "check_inertial", "link_field"]


def link_field(i: int, name: str) -> str:
    """How messages name link *i* (1-based): ``links[2]`` or ``links[2] (forearm)``."""
    return f"links[{i}]" if name == f"link{i}" else f"links[{i}] ({name})"


def numeric(expr: se.Basic, values: dict[str, float], source: str = "<robot>", field: str = "") -> float | None:
    """The value of *expr* with *values* substituted; None if names without a value remain.

    Raises :class:`RobotFileError` if the value is not a finite real number
    (an overflow such as ``L*L`` with L = 1e200, the square root of a negative
    parameter).
    """
    if expr.free_symbols:
        if not all(str(s) in values for s in expr.free_symbols):
            return None
        expr = expr.subs({se.Symbol(k): se.RealDouble(float(v)) for k, v in values.items()})
        if expr.free_symbols:  # pragma: no cover - every name had a value
            return None
    try:
        value = complex(expr)
    except (TypeError, ValueError, RuntimeError, OverflowError):
        raise RobotFileError(source, field, f"cannot evaluate {expr}") from None
    if value.imag != 0:
        raise RobotFileError(source, field, "not a real number once the parameters are substituted "
                                            "(square root of a negative value?)")
    if not math.isfinite(value.real):
        raise RobotFileError(source, field, "not finite once the parameters are substituted "
                                            f"({value.real}; an overflow?)")
    return value.real


def axis_norm(axis) -> float:
    """The Euclidean norm of a 3-vector of floats, scaled first (no overflow for 1e200, no
    underflow for 1e-200)."""
    big = max(abs(a) for a in axis)
    if big == 0 or not math.isfinite(big):
        return big
    return big * math.sqrt(sum((a / big) ** 2 for a in axis))


def check_description(robot, values: dict[str, float], *, strict: bool = False,
                      physical_warnings: bool = True) -> None:
    """Check every expression of *robot* that is numeric once *values* are substituted.

    Errors (always, whatever *strict*): a value that is not a finite real
    number (an overflow, ``sqrt`` of a negative value); a joint axis that is
    zero or not a unit vector; an actuator with gear ratio 0, negative rotor
    inertia or viscous friction, or Coulomb friction of the wrong sign
    (Tc+ < 0 or Tc- > 0); the inertial errors of :func:`check_inertial`.
    The inertial warnings (errors if *strict*) only if *physical_warnings*.

    Called when a robot file is read and again before code generation, when
    the parameter values may have been changed (``Robot.with_parameters``).
    """
    source = robot.source
    for k, e in enumerate(robot.gravity):
        numeric(e, values, source, f"gravity[{k}]")
    for i, link in enumerate(robot.links, 1):
        where = link_field(i, link.name)
        if link.dh is not None:
            for key in ("theta", "d", "a", "alpha"):
                numeric(getattr(link.dh, key), values, source, f"{where}.{key}")
        for label, t in (("origin", link.origin), ("tip", link.tip)):
            for row in t:
                for e in row:
                    numeric(e, values, source, f"{where}.{label}")
        axis = [numeric(a, values, source, f"{where}.axis[{k}]") for k, a in enumerate(link.axis)]
        if all(a is not None for a in axis):
            norm = axis_norm(axis)
            if norm == 0:
                raise RobotFileError(source, f"{where}.axis", "zero axis")
            if abs(norm - 1) > 1e-9:
                raise RobotFileError(source, f"{where}.axis", f"axis is not a unit vector (norm {norm:.6g}"
                                     + (" once the parameters are substituted)" if any(
                                         e.free_symbols for e in link.axis) else ")"))
        if link.actuator is not None:
            check_actuator(source, f"{where}.actuator", link.actuator, values)
        if i == robot.n:
            for row in robot.tool:
                for e in row:
                    numeric(e, values, source, "tool")
            for k, fr in enumerate(getattr(robot, "frames", ())):
                for row in fr.transform:
                    for e in row:
                        numeric(e, values, source, f"frames[{k + 1}] ({fr.name})")
        if physical_warnings:
            check_inertial(source, where, link.inertial, values, strict=strict)
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", PhysicalWarning)
                check_inertial(source, where, link.inertial, values, strict=False)
    inertial = getattr(getattr(robot, "base", None), "inertial", None)
    if inertial is not None:                  # a floating base body: checked as a link is
        if physical_warnings:
            check_inertial(source, "base", inertial, values, strict=strict)
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", PhysicalWarning)
                check_inertial(source, "base", inertial, values, strict=False)


def check_actuator(source: str, field: str, act, values: dict[str, float]) -> None:
    gear = numeric(act.gear_ratio, values, source, f"{field}.gear_ratio")
    if gear is not None and gear == 0:
        raise RobotFileError(source, f"{field}.gear_ratio", "gear ratio 0 (no transmission)")
    jm = numeric(act.rotor_inertia, values, source, f"{field}.rotor_inertia")
    if jm is not None and jm < 0:
        raise RobotFileError(source, f"{field}.rotor_inertia", f"negative rotor inertia {jm:g}")
    visc = numeric(act.viscous, values, source, f"{field}.viscous")
    if visc is not None and visc < 0:
        raise RobotFileError(source, f"{field}.viscous",
                             f"negative viscous friction {visc:g} (it would add energy)")
    tc_pos = numeric(act.coulomb[0], values, source, f"{field}.coulomb[0]")
    tc_neg = numeric(act.coulomb[1], values, source, f"{field}.coulomb[1]")
    if tc_pos is not None and tc_pos < 0:
        raise RobotFileError(source, f"{field}.coulomb[0]",
                             f"Tc+ = {tc_pos:g} < 0: Coulomb friction for qd > 0 must be >= 0 ([Tc+, Tc-], Tc- <= 0)")
    if tc_neg is not None and tc_neg > 0:
        raise RobotFileError(source, f"{field}.coulomb[1]",
                             f"Tc- = {tc_neg:g} > 0: Coulomb friction for qd < 0 must be <= 0 ([Tc+, Tc-])")
    if getattr(act, "sigmoid", None) is not None:
        # phi1/2 (tanh(phi2 (qd + phi3)/2) - tanh(phi2 phi3/2)) has the sign of qd (it dissipates)
        # exactly when phi1 phi2 >= 0; both >= 0 as published
        for k, what in ((0, "phi1 (the amplitude)"), (1, "phi2 (the slope)")):
            x = numeric(act.sigmoid[k], values, source, f"{field}.sigmoid[{k}]")
            if x is not None and x < 0:
                raise RobotFileError(source, f"{field}.sigmoid[{k}]",
                                     f"{what} = {x:g} < 0: sigmoid friction [phi1, phi2, phi3] needs phi1 >= 0 "
                                     "and phi2 >= 0 (it would add energy)")
        numeric(act.sigmoid[2], values, source, f"{field}.sigmoid[2]")


def check_inertial(source: str, field: str, inertial, values: dict[str, float], *,
                   strict: bool = False) -> None:
    """Check one link's inertial data where it is numeric.

    Errors: negative mass, a non-finite value, an inertia tensor with a
    negative eigenvalue beyond round-off. Warnings (errors if *strict*): zero
    mass, a zero eigenvalue, a broken triangle inequality.
    """
    def warn(msg):
        if strict:
            raise RobotFileError(source, field, msg + " (strict)")
        warn_user(PhysicalWarning(f"{source}: {field}: {msg}"))

    mass = numeric(inertial.mass, values, source, f"{field}.mass")
    if mass is not None:
        if not math.isfinite(mass):
            raise RobotFileError(source, f"{field}.mass", f"non-finite value {mass}")
        if mass < 0:
            raise RobotFileError(source, f"{field}.mass", f"negative mass {mass:g}")
        if mass == 0:
            warn("zero mass")
    for k, e in enumerate(inertial.com):
        numeric(e, values, source, f"{field}.com[{k}]")
    entries = [numeric(e, values, source, f"{field}.inertia") for e in inertial.inertia]
    if any(e is None for e in entries):
        return
    if not all(math.isfinite(e) for e in entries):
        raise RobotFileError(source, f"{field}.inertia", "non-finite value")
    xx, yy, zz, xy, xz, yz = entries
    tensor = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    # eigenvalues of the tensor divided by its largest entry (no overflow for entries of 1e308,
    # whose eigenvalues may not be representable), compared at that scale
    big = float(np.abs(tensor).max())
    unit = np.linalg.eigvalsh(tensor / big) if big > 0 else np.zeros(3)
    scale = float(np.abs(unit).max())
    tol = 1e-9 * scale

    def shown(u):
        with np.errstate(over="ignore"):
            v = float(u) * big
        return f"{v:.6g}" if math.isfinite(v) else f"{u:.6g} * {big:.6g}"

    if unit[0] < -tol:
        raise RobotFileError(source, f"{field}.inertia",
                             f"negative eigenvalue {shown(unit[0])} (not positive semi-definite)")
    if scale == 0 or abs(unit[0]) <= tol:
        warn(f"inertia only positive semi-definite (eigenvalues {', '.join(shown(e) for e in unit)})")
    a, b, c = unit
    if a + b < c - tol:
        warn(f"inertia breaks the triangle inequality ({shown(a)} + {shown(b)} < {shown(c)})")
