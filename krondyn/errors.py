"""Exceptions and warnings raised by krondyn — all of them, in one place.

Every error a user can cause carries a one-line message naming the file and
field it comes from; the command line prints that line and exits non-zero.
Every exception class descends from :class:`KrondynError`, every warning class
from :class:`KrondynWarning`; a bad option (a keyword argument or a command-line
flag) is an :class:`OptionError` wherever it is checked.

======================  ==============================================================
``KrondynError``        the root
``RobotFileError``      a robot description is malformed (file and field named)
``ExpressionError``     an expression in a robot file is not of the whitelisted form
``RunFileError``        a run file is malformed or does not fit the robot
``StateError``          a joint state of the wrong shape or not numeric
``OptionError``         an option outside its allowed set or range
``OverrideError``       a ``parameters=`` / ``gravity=`` override (an ``OptionError``)
``SimulationError``     a bad argument to ``krondyn.simulate`` (an ``OptionError``)
``NonFiniteError``      a result that overflows
``LimitError``          an input over the documented work bounds (``docs/security.md``)
``TreeError``           the links' parents do not form a tree ordered parents first
``FloatingBaseError``   a stage that does not take a floating base yet (the dynamics)
``MeshPathError``       a mesh path outside the robot's package directories (``krondyn view``)
``PlantError``          an engine (Pinocchio, MuJoCo) cannot take the robot
``CompileError``        the C compiler failed
``CacheError``          the cache directory cannot be used
``OutputPathError``     an output path that is not a regular file (also an ``OSError``)
``KrondynWarning``      the root of the warnings
``PhysicalWarning``     questionable inertial data that loads
``ParameterWarning``    a parameter no field uses
``BuiltinNameWarning``  a file here has a built-in robot's name; the built-in was loaded
``MeshWarning``         a mesh that cannot be read: the 3-D view draws a primitive
``CompilerWarning``     no usable C compiler: NumPy is used
``CacheWarning``        the cache cannot be written: built in a temporary directory
======================  ==============================================================
"""
from __future__ import annotations

import errno

__all__ = ["KrondynError", "RobotFileError", "StateError", "OptionError", "LimitError", "NonFiniteError",
           "ExpressionError", "OverrideError", "RunFileError", "SimulationError", "PlantError", "CompileError",
           "CacheError", "OutputPathError", "TreeError", "FloatingBaseError", "MeshPathError",
           "KrondynWarning", "BuiltinNameWarning", "MeshWarning", "PhysicalWarning", "ParameterWarning", "CompilerWarning", "CacheWarning",
           "warn_user", "printable"]


class KrondynError(Exception):
    """Base class of every error krondyn raises on purpose."""


class RobotFileError(KrondynError, ValueError):
    """A robot description is malformed or physically impossible.

    Parameters
    ----------
    source : str
        The file (or "<string>") the description came from.
    field : str
        Where in the description, e.g. ``links[2].inertia``.
    message : str
        What is wrong.
    """

    def __init__(self, source: str, field: str, message: str):
        source, field, message = (_one_line(str(x)) for x in (source, field, message))
        self.source, self.field, self.message = source, field, message
        where = f"{source}: {field}" if field else source
        super().__init__(f"{where}: {message}")


class StateError(KrondynError, ValueError):
    """A joint state (q, qd, qdd, tau) has the wrong length or is not numeric."""


class OptionError(KrondynError, ValueError):
    """An option (keyword argument or command-line flag) has a value outside its allowed set or range."""


class ExpressionError(KrondynError, ValueError):
    """The text is not an expression of the whitelisted form, or is too big (see ``docs/security.md``)."""


class RunFileError(KrondynError, ValueError):
    """A run file is malformed or does not fit the robot (the message names file, line and column)."""


class OverrideError(OptionError):
    """A parameter or gravity override names no parameter of the robot or is not a number.

    Attributes
    ----------
    option : str
        The argument it comes from (``"parameters"`` or ``"gravity"``, or as the caller named it).
    detail : str
        The message without the argument's name.
    """

    def __init__(self, option: str, detail: str):
        self.option, self.detail = option, detail
        super().__init__(f"{option}: {detail}")


class SimulationError(OptionError):
    """A bad argument to :func:`krondyn.simulate` (the message names it)."""


class TreeError(KrondynError, ValueError):
    """The links' parents do not form a tree ordered parents first (robot.py, the readers)."""


class FloatingBaseError(KrondynError, ValueError):
    """A stage that does not take a floating base yet: the dynamics of a floating robot are not
    compiled or derived (its description and configuration space are)."""


class MeshPathError(KrondynError, ValueError):
    """A mesh filename that names no file inside the robot's package directories (the 3-D view)."""


class PlantError(KrondynError, ValueError):
    """An engine cannot take the robot as it is (the message says which link and why)."""


class OutputPathError(KrondynError, OSError):
    """An output path names something that is not a regular file (a FIFO, a device, a
    directory, a symbolic link to one of those): krondyn writes only regular files.

    Also an :class:`OSError` (``errno.EINVAL``, ``filename`` the path), so that code that
    reports a failed write by its ``strerror`` reports this too."""

    def __init__(self, path, what: str, option: str | None = None):
        super().__init__(errno.EINVAL, f"{what}, not a regular file; krondyn writes only regular files",
                         str(path))
        self.option = option

    def __str__(self) -> str:
        where = f"{self.option}: " if self.option else ""
        return f"{where}{printable(self.filename)}: {self.strerror}"




class CompileError(KrondynError):
    """The C compiler failed (the message ends with its last lines of output)."""


class CacheError(KrondynError):
    """The cache directory cannot be used (owned by someone else, not a directory, …)."""


class NonFiniteError(KrondynError, ValueError):
    """A result that must be a finite number is NaN or infinite (an overflow from
    huge parameter values or states)."""


class LimitError(KrondynError):
    """An input would take more work than krondyn's documented bounds allow
    (expression size, simplification or check budget, generated-code size,
    compile time); see ``docs/security.md``."""


class KrondynWarning(UserWarning):
    """Base class of every warning krondyn issues (``warnings.simplefilter("ignore",
    krondyn.KrondynWarning)`` silences them all)."""


class PhysicalWarning(KrondynWarning):
    """Inertial data that is physically questionable but loads (zero mass,
    semi-definite inertia, broken triangle inequality). ``strict=True``
    turns it into a :class:`RobotFileError`."""


class ParameterWarning(KrondynWarning):
    """A robot file's parameter that no field uses (often a misspelt name).

    Filter it like any warning: ``warnings.simplefilter("ignore", krondyn.ParameterWarning)``.
    """


class BuiltinNameWarning(KrondynWarning):
    """A file in the working directory has a built-in robot's name; the built-in was
    loaded (a bare name always means the built-in: write ``./NAME`` for the file)."""




class MeshWarning(KrondynWarning):
    """A URDF mesh that cannot be found or read: the 3-D view draws a primitive instead."""


class CompilerWarning(KrondynWarning):
    """No usable C compiler: the NumPy backend is used instead."""


class CacheWarning(KrondynWarning):
    """The cache directory cannot be written (read-only, full, not ours): the model is
    built in a temporary directory and not cached."""


def warn_user(warning: Warning) -> None:
    """Issue *warning* through :mod:`warnings`, attributed to the first caller outside
    the krondyn package (so filters by module and the "once per location" default
    apply to the user's line, e.g. the ``krondyn.load`` call)."""
    import os
    import sys
    import warnings

    package = os.path.dirname(os.path.abspath(__file__)) + os.sep
    frame, level = sys._getframe(0), 1
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(package):
        frame, level = frame.f_back, level + 1
    warnings.warn(warning, stacklevel=level)


def printable(text, limit: int = 300) -> str:
    """*text* for a terminal: control characters (escape sequences, newlines,
    bidirectional overrides) shown as ``\\x1b``-style escapes, length capped.

    >>> printable("arm\\x1b[2Jok\\nfake: line")
    'arm\\\\x1b[2Jok\\\\nfake: line'
    """
    return _one_line(str(text), limit)


def _one_line(text: str, limit: int = 300) -> str:
    """Control characters escaped and length capped, so that a message is one line."""
    text = "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)
    return text if len(text) <= limit else text[: limit - 3] + "..."
