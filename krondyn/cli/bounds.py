"""Argument types with bounds for the command line: a value outside its range is a
one-line usage error naming the option (exit 2), before any work starts.

>>> int_in(1, 10)("3")
3
>>> int_in(1, 10)("1e9")
Traceback (most recent call last):
...
argparse.ArgumentTypeError: expected an integer from 1 to 10, got '1e9'
"""
from __future__ import annotations

import argparse
import math

from ..io.numbers import ascii_float, ascii_int

__all__ = ["int_in", "float_in", "SEED", "MAX_SAMPLES", "SIMULATE_SECONDS", "MAX_GAIN", "RTOL_RANGE", "ATOL_RANGE"]

#: most samples a simulation writes (duration / sample interval): each costs a controller call,
#: the energies, a CSV row and plot points (about 0.3 ms on a 2-core machine)
MAX_SAMPLES = 100_000
#: seconds of computing the integrator of ``krondyn simulate`` may take by default (``--max-seconds``)
SIMULATE_SECONDS = 300.0
#: largest magnitude of a controller gain (``--kp``, ``--kd``, ``--lambda``, ``--k``, ``--null-kd``):
#: beyond it the closed loop is so stiff that an explicit integrator crawls
MAX_GAIN = 1e9
#: the tolerances of ``solve_ivp`` that ``krondyn simulate`` accepts (SciPy itself raises rtol
#: below 100 eps to 100 eps, with a warning)
RTOL_RANGE = (1e-13, 1.0)
ATOL_RANGE = (1e-16, 1e6)
#: largest |value| of an initial state of ``krondyn simulate`` (``--q0``, ``--qd0``; rad, m and
#: per s): beyond it the energies and errors written to summary.json overflow
MAX_INITIAL_STATE = 1e6


def initial_state(text: str, n: int, option: str):
    """An initial state from the command line: :func:`krondyn.io.state.parse_state`, each value
    at most :data:`MAX_INITIAL_STATE` in magnitude (a one-line :class:`~krondyn.errors.StateError`)."""
    import numpy as np

    from ..errors import StateError
    from ..io.state import parse_state
    values = parse_state(text, n, option)
    big = np.flatnonzero(np.abs(values) > MAX_INITIAL_STATE)
    if big.size:
        raise StateError(f"{option}: value {big[0] + 1} ({values[big[0]]:g}) is beyond +-{MAX_INITIAL_STATE:g}")
    return values


def int_in(lo: int, hi: int):
    """An argparse type: an integer in [lo, hi]."""
    def parse(text: str) -> int:
        try:
            value = ascii_int(text)
        except (TypeError, ValueError):
            value = None
        if value is None or not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"expected an integer from {lo} to {hi}{_ascii_hint(text)}, got {text!r}")
        return value
    parse.__name__ = "integer"
    return parse


def float_in(lo: float, hi: float, *, open_lo: bool = False):
    """An argparse type: a finite number in [lo, hi] (or (lo, hi] with *open_lo*)."""
    def parse(text: str) -> float:
        try:
            value = ascii_float(text)
        except (TypeError, ValueError):
            value = math.nan
        ok = math.isfinite(value) and (value > lo if open_lo else value >= lo) and value <= hi
        if not ok:
            raise argparse.ArgumentTypeError(
                f"expected a number {'>' if open_lo else '>='} {lo:g} and <= {hi:g}{_ascii_hint(text)}, got {text!r}")
        return value
    parse.__name__ = "number"
    return parse


def _ascii_hint(text) -> str:
    return " in ASCII digits" if isinstance(text, str) and not text.isascii() else ""


#: a random seed: what numpy's generators take
SEED = int_in(0, 2**32 - 1)
