"""Exceptions and warnings raised by krondyn.

Every error a user can cause carries a one-line message naming the file and
field it comes from; the command line prints that line and exits non-zero.
"""
from __future__ import annotations

__all__ = ["KrondynError", "RobotFileError", "StateError", "OptionError", "LimitError", "NonFiniteError",
           "PhysicalWarning", "ParameterWarning", "warn_user", "printable"]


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


class NonFiniteError(KrondynError, ValueError):
    """A result that must be a finite number is NaN or infinite (an overflow from
    huge parameter values or states)."""


class LimitError(KrondynError):
    """An input would take more work than krondyn's documented bounds allow
    (expression size, simplification or check budget, generated-code size,
    compile time); see ``docs/security.md``."""


class PhysicalWarning(UserWarning):
    """Inertial data that is physically questionable but loads (zero mass,
    semi-definite inertia, broken triangle inequality). ``strict=True``
    turns it into a :class:`RobotFileError`."""


class ParameterWarning(UserWarning):
    """A robot file's parameter that no field uses (often a misspelt name).

    Filter it like any warning: ``warnings.simplefilter("ignore", krondyn.ParameterWarning)``.
    """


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
