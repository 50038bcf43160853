"""Built-in robot files. Each YAML file here cites its source; copy one to start your own."""
from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["builtin_names", "builtin_path"]


def _dir() -> Path:
    return Path(str(resources.files(__name__)))


def builtin_names() -> tuple[str, ...]:
    """Names of the built-in robots, sorted."""
    return tuple(sorted(p.stem for p in _dir().glob("*.yaml")))


def builtin_path(name: str) -> Path | None:
    """The file of built-in robot *name*, or None."""
    path = _dir() / f"{name}.yaml"
    return path if name in builtin_names() else None
