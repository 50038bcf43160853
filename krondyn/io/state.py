"""Parsing and checking joint states given by users."""
from __future__ import annotations

import math

import numpy as np

from ..errors import StateError
from .expr import ExpressionError, parse_expression

__all__ = ["parse_state", "as_state"]


def parse_state(text: str | None, n: int, option: str) -> np.ndarray:
    """Parse ``"a,b,c"`` (numbers or constant expressions such as ``pi/2``) into shape (n,).

    ``None`` gives zeros. Raises :class:`StateError` naming *option*.
    """
    if text is None:
        return np.zeros(n)
    items = [t.strip() for t in text.split(",")]
    if len(items) != n:
        raise StateError(f"{option}: expected {n} comma-separated values, got {len(items)}")
    out = np.empty(n)
    for k, item in enumerate(items):
        try:
            expr = parse_expression(item)
        except ExpressionError as exc:
            raise StateError(f"{option}: value {k + 1} ({item!r}) is not a number: {exc}") from None
        if expr.free_symbols:
            raise StateError(f"{option}: value {k + 1} ({item!r}) is not a number")
        value = float(expr)
        if not math.isfinite(value):
            raise StateError(f"{option}: value {k + 1} is not finite")
        out[k] = value
    return out


def as_state(x, n: int, name: str) -> np.ndarray:
    """Check a state array: shape (n,) or (N, n), finite floats. Returns a float64 array."""
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise StateError(f"{name}: not an array of numbers") from None
    if arr.ndim not in (1, 2) or arr.shape[-1] != n:
        raise StateError(f"{name}: expected shape ({n},) or (N, {n}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise StateError(f"{name}: contains non-finite values")
    return arr
