"""Expand a ``.xacro`` file with the xacro tool, on the user's explicit request only.

xacro is not a sandbox: it evaluates the ``${...}`` expressions of the file as Python and can read
any file its ``<xacro:include>`` names. krondyn therefore never runs it unless asked
(``krondyn.load(path, xacro=True)``, the CLI's ``--xacro``), and then in a separate process, with
a time limit and a bound on the output; the URDF it prints is read like any other
(:func:`krondyn.io.urdf.robot_from_urdf_string`). Without the request a ``.xacro`` file is the
one-line error "run xacro first: xacro FILE > robot.urdf".
"""
from __future__ import annotations

import os
import subprocess
import sys

from ..errors import RobotFileError

__all__ = ["expand_xacro", "XACRO_TIMEOUT"]

#: seconds the xacro process may run
XACRO_TIMEOUT = 60.0

_RUN = "import sys, xacro; sys.argv = ['xacro', sys.argv[1]]; xacro.main()"


def expand_xacro(path: str | os.PathLike, *, timeout: float = XACRO_TIMEOUT) -> str:
    """The URDF text xacro makes of *path* (``xacro FILE``), run in a child process.

    Raises
    ------
    RobotFileError
        xacro is not installed, fails (its first error line), runs longer than *timeout*, or
        prints more than the URDF reader's limit (:data:`krondyn.io.urdf.MAX_BYTES`).
    """
    from .urdf import MAX_BYTES
    source = os.fspath(path)
    try:
        import importlib.util
        found = importlib.util.find_spec("xacro") is not None
    except (ImportError, ValueError):
        found = False
    if not found:
        raise RobotFileError(source, "--xacro", "the xacro tool is not installed (pip install xacro)")
    try:
        res = subprocess.run([sys.executable, "-c", _RUN, source], capture_output=True, timeout=timeout,
                             stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        raise RobotFileError(source, "--xacro", f"xacro ran longer than {timeout:g} s") from None
    if res.returncode != 0:
        lines = [ln for ln in res.stderr.decode("utf-8", "replace").splitlines() if ln.strip()]
        first = lines[0].strip().removeprefix("error:").strip() if lines else f"exit {res.returncode}"
        raise RobotFileError(source, "--xacro", f"xacro failed: {first}")
    if len(res.stdout) > MAX_BYTES:
        raise RobotFileError(source, "--xacro", f"xacro printed {len(res.stdout)} bytes, more than the "
                             f"{MAX_BYTES} a URDF may have (see docs/security.md)")
    return res.stdout.decode("utf-8", "replace")
