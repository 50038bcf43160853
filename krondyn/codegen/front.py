"""What every compiled model shares, whatever evaluates it (C, NumPy, JAX, CasADi).

:func:`frame_index` resolves the ``link`` argument of ``fk``, ``jacobian`` and
``jacobian_dot_qd`` to the index of the generated frame table (1..n the link frames,
n + 1 the tool frame, 0 every link frame), with the same one-line errors everywhere.
"""
from __future__ import annotations

from ..errors import StateError
from .escape import python_text

__all__ = ["frame_index"]


def frame_index(fn: str, link, default: int, n: int) -> int:
    """The frame index of *link* for method *fn* of an *n*-joint model.

    Parameters
    ----------
    fn : str
        The method, for the message.
    link : None, int or "tool"
        None gives *default*; an integer 1..n a link frame (the paper's numbering);
        ``"tool"`` the tool frame, n + 1.
    default : int
    n : int

    Raises
    ------
    StateError
        An unknown name, a non-integer, an integer out of range.
    """
    if link is None:
        return default
    if isinstance(link, str):
        if link == "tool":
            return n + 1
        raise StateError(f"{fn}: link: no frame {python_text(link[:60])!r}: expected an integer 1..{n} or 'tool'")
    if isinstance(link, (bool, float)) or not hasattr(link, "__index__"):
        raise StateError(f"{fn}: link: expected an integer 1..{n} or 'tool'")
    v = link.__index__()
    if not 1 <= v <= n:
        raise StateError(f"{fn}: link: {v} is out of range: expected 1..{n} or 'tool'")
    return v
