"""Whether the plotting extra (matplotlib) is installed, asked before any work is done.

Commands whose plots come with other results (``identify --output``, ``simulate``, ``paper``)
write everything else without matplotlib and say which plots they skipped; ``--no-plots``
skips them without a warning. Commands whose output *is* a picture (``show``, ``excite --plot``,
``simulate --animate``) refuse at once, before any work, naming the option.
"""
from __future__ import annotations

from ..errors import KrondynError

__all__ = ["have_matplotlib", "require_matplotlib", "INSTALL_PLOT", "skipped_plots_message"]

#: how to install the plotting extra
INSTALL_PLOT = "pip install 'krondyn[plot]'"


def have_matplotlib() -> bool:
    """True when ``import matplotlib`` works (imports it: about 0.1 s, once per process)."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def require_matplotlib(option: str) -> None:
    """Raise a one-line :class:`~krondyn.errors.KrondynError` naming *option* when matplotlib is missing.

    >>> require_matplotlib("--plot") if have_matplotlib() else None
    """
    if not have_matplotlib():
        raise KrondynError(f"{option}: matplotlib is needed for the pictures; install with {INSTALL_PLOT}")


def skipped_plots_message(names) -> str:
    """The warning of a command that wrote its other results and skipped the plots *names*."""
    return (f"matplotlib is not installed: skipped the plots {', '.join(names)} (install with {INSTALL_PLOT}; "
            "--no-plots skips them without this warning)")
