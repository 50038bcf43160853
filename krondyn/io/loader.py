"""Load a robot from a file path or a built-in's name."""
from __future__ import annotations

import os
from pathlib import Path

from ..errors import RobotFileError
from ..robot import Robot
from ..robots import builtin_names, builtin_path
from .robotfile import load_robot_file

__all__ = ["load"]


def load(path_or_name: str | os.PathLike, *, strict: bool = False, base: str | None = None,
         tip: str | None = None, massless_ok: bool = False) -> Robot:
    """Load a robot description.

    Parameters
    ----------
    path_or_name : str or path-like
        A YAML robot file, a URDF file (``.urdf``), or the name of a built-in
        robot (see :func:`krondyn.robots.builtin_names`).
    strict : bool, keyword-only
        Make the physical warnings (zero mass, semi-definite inertia, broken
        triangle inequality) errors.
    base, tip : str, optional, keyword-only
        URDF only: the chain's first and last link.
    massless_ok : bool, keyword-only
        URDF only: allow moving links without ``<inertial>``.

    Returns
    -------
    Robot
        A frozen description.

    Examples
    --------
    >>> import krondyn
    >>> krondyn.load("paper-3link").n
    3
    """
    text = os.fspath(path_or_name)
    path = Path(text)
    if path.suffix.lower() == ".urdf":
        from .urdf import load_urdf
        return load_urdf(path, strict=strict, base=base, tip=tip, massless_ok=massless_ok)
    if base is not None or tip is not None:
        raise RobotFileError(text, "--base/--tip", "only URDF files take a base or tip link")
    if not path.exists() and builtin_path(text) is not None and os.sep not in text:
        return load_robot_file(builtin_path(text), strict=strict, display=text)
    if not path.exists() and path.suffix == "" and os.sep not in text:
        raise RobotFileError(text, "", f"no such file or built-in robot (built-ins: {', '.join(builtin_names())})")
    return load_robot_file(path, strict=strict)
