"""Reading input files with a size limit and writing output files atomically."""
from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from ..errors import KrondynError, NonFiniteError, OutputPathError, RobotFileError, printable

__all__ = ["read_limited", "write_atomic", "check_output", "json_text", "OutputPathError"]


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


#: directories whose entries are never replaced by an output file: device nodes and the
#: kernel's magic links (``/dev/stdout`` → ``/proc/self/fd/1`` → whatever fd 1 is)
_SYSTEM_DIRS = ("/dev", "/proc", "/sys")
#: most symbolic links followed when checking an output path (the kernel's own limit is 40)
_MAX_LINKS = 40


def _in_system_dir(path: str) -> bool:
    p = os.path.normpath(os.path.abspath(path))
    if p.startswith("/dev/shm/"):
        return False                # a tmpfs of ordinary files
    return any(p == d or p.startswith(d + os.sep) for d in _SYSTEM_DIRS)


def check_output(path, option: str | None = None) -> None:
    """Refuse an output *path* that exists and is not a regular file.

    Refused (:class:`OutputPathError`): a FIFO, a device node, a socket or a directory at
    *path*; a path in ``/dev``, ``/proc`` or ``/sys`` (``--output /dev/stdout``); a
    symbolic link to any of those or through those directories (a link to
    ``/proc/self/fd/1`` or ``/dev/null``) — :func:`write_atomic` would otherwise replace
    the node or link itself with a regular file. A symbolic link that ends at a regular
    file elsewhere, or a dangling one, is fine (the link is replaced, never written
    through); so is a path that does not exist. *option* (``"--output"``) names the
    command-line option in the message.

    Commands check their output files with this before the work, so that nothing is
    half-written; :func:`write_atomic` checks again.
    """
    current = os.fspath(path)
    for _ in range(_MAX_LINKS):
        if _in_system_dir(current) or _in_system_dir(os.path.realpath(os.path.dirname(os.path.abspath(current)))):
            shown = "" if current == os.fspath(path) else f"a symbolic link to {current}, "
            raise OutputPathError(path, f"{shown}in a system directory ({', '.join(_SYSTEM_DIRS)})", option)
        try:
            st = os.lstat(current)
        except OSError:
            return          # does not exist (a dangling link ends here), or the write will say why
        if stat.S_ISREG(st.st_mode):
            return
        if not stat.S_ISLNK(st.st_mode):
            what = _kind(st.st_mode)
            raise OutputPathError(path, what if current == os.fspath(path) else f"a symbolic link to {what}",
                                  option)
        try:
            target = os.readlink(current)
        except OSError:
            return
        current = os.path.join(os.path.dirname(current), target)
    raise OutputPathError(path, "a chain of too many symbolic links", option)


def output_directory(out: Path, option: str = "--output") -> None:
    """Create the directory *out* (and its parents) if needed, with one-line errors naming *option*.

    Raises
    ------
    KrondynError
        *out* exists and is not a directory, or cannot be created.
    """
    try:
        out.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise KrondynError(f"{option}: {out} exists and is not a directory") from None
    except OSError as exc:
        raise KrondynError(f"{option}: cannot create the directory {out}: {exc.strerror or exc}") from None
    if not out.is_dir():
        raise KrondynError(f"{option}: {out} is not a directory")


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

    A *path* that is a FIFO, a device, a socket, a directory or a symbolic link to one of
    those is refused first (:func:`check_output`), so ``--output /dev/stdout`` or a
    planted link to ``/dev/null`` never replaces a device node.
    """
    path = Path(path)
    check_output(path)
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


def json_text(obj, what: str) -> str:
    """*obj* as strict JSON text (indented, newline-terminated) for the file *what*.

    A number that overflowed (inf, nan) is a :class:`~krondyn.errors.NonFiniteError`
    naming *what*, never the non-standard ``Infinity`` / ``NaN`` that strict JSON readers refuse.

    >>> print(json_text({"x": 1.5}, "summary.json"), end="")
    {
     "x": 1.5
    }
    >>> json_text({"x": float("inf")}, "summary.json")
    Traceback (most recent call last):
    ...
    krondyn.errors.NonFiniteError: summary.json: a result is not finite (an overflow: the state or the parameters are too large)
    """
    import json
    try:
        return json.dumps(obj, indent=1, allow_nan=False) + "\n"
    except ValueError:
        raise NonFiniteError(f"{what}: a result is not finite (an overflow: the state or the parameters are "
                             "too large)") from None
