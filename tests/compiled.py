"""The tests' compiled models: ``krondyn.compile(robot)`` once per robot (C where a
compiler is found; krondyn itself falls back to NumPy with a CompilerWarning)."""
from __future__ import annotations

import functools

import krondyn


@functools.lru_cache(maxsize=None)
def numeric_model(robot):
    """``krondyn.compile(robot, quiet=True)``, cached per robot."""
    return krondyn.compile(robot, quiet=True)
