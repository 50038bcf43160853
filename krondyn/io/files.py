"""Reading input files with a size limit and writing output files atomically."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ..errors import RobotFileError

__all__ = ["read_limited", "write_atomic"]


def read_limited(path, source: str, kind: str, max_bytes: int) -> bytes:
    """The bytes of *path*, at most *max_bytes*; one-line :class:`RobotFileError` otherwise.

    *kind* names the expected content in messages ("robot file", "URDF file").
    """
    try:
        with open(path, "rb") as fh:
            raw = fh.read(max_bytes + 1)
    except FileNotFoundError:
        raise RobotFileError(source, "", "no such file") from None
    except IsADirectoryError:
        raise RobotFileError(source, "", f"is a directory, not a {kind}") from None
    except OSError as exc:
        raise RobotFileError(source, "", f"cannot read: {exc.strerror}") from None
    if len(raw) > max_bytes:
        raise RobotFileError(source, "", f"file larger than {max_bytes} bytes")
    return raw


def write_atomic(path, data: str | bytes) -> None:
    """Write *data* to *path* so that readers see the old file or the whole new one.

    A temporary file with a fresh unpredictable name in the same folder is
    created with ``O_CREAT | O_EXCL`` (:func:`tempfile.mkstemp`: a symlink or
    file planted at any name is never followed nor reused), written, flushed to
    disk and renamed over *path* (``os.replace``, which replaces a symlink at
    *path* itself rather than the file it points to); on any failure it is
    removed and the old file is untouched. The new file gets the usual
    permissions (0666 less the umask), set on the open descriptor.
    """
    path = Path(path)
    binary = isinstance(data, bytes)
    fd, tmp = tempfile.mkstemp(dir=path.parent if str(path.parent) else ".",
                               prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb" if binary else "w",
                       **({} if binary else {"encoding": "utf-8", "newline": "\n"})) as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
            if hasattr(os, "fchmod"):
                umask = os.umask(0)
                os.umask(umask)
                os.fchmod(fh.fileno(), 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
