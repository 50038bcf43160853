"""krondyn — closed-form dynamic models of serial robot manipulators.

τ = M(q) q̈ + C(q, q̇) q̇ + g(q), with C from the Kronecker-product formula of
Le, Nguyen & Nguyen (2020), eq. (52), so that Ṁ − 2C is skew-symmetric.

>>> import krondyn
>>> robot = krondyn.load("paper-3link")
>>> model = krondyn.derive(robot)
>>> model.M.shape
(3, 3)
"""
from __future__ import annotations

from .version import __version__
from .errors import (CacheWarning, CompilerWarning, KrondynError, KrondynWarning, OptionError, ParameterWarning,
                     PhysicalWarning, RobotFileError, StateError)
from .io.loader import load
from .symbolic.kinematics import Kinematics, kinematics
from .symbolic.dynamics import Dynamics, dynamics
from .symbolic.model import Model, derive
from .robot import Frame, Robot, substitute
from .configuration import ConfigurationSpace
from .robots import builtin_names


# krondyn.compile is krondyn.codegen.compile itself (its signature and docstring in help());
# the package costs ~3 ms to import: the code generators it uses are imported on first call.
from .codegen import compile

# Imported eagerly: NumPy and SymEngine only at import time; SciPy on the first call.
# No public name here is also the name of a module of the package (tests/test_layout.py).
from .sim.integrate import simulate
from .ident.regressor import regressor
from .ident.identify import identify
from .ident.excitation import excite
# the 3-D view: viser is imported only when a view is opened (pip install 'krondyn[view]')
from .viz.view import view
from . import viz  # noqa: F401  (sets Robot._repr_png_; matplotlib is imported on the first picture)

__all__ = ["__version__", "load", "derive", "compile", "kinematics", "dynamics", "substitute", "builtin_names", "simulate",
           "regressor", "identify", "excite", "view",
           "Robot", "Frame", "Kinematics", "Dynamics", "Model", "ConfigurationSpace",
           "KrondynError", "RobotFileError", "StateError", "OptionError",
           "KrondynWarning", "PhysicalWarning", "ParameterWarning", "CompilerWarning", "CacheWarning"]
