r"""The CasADi backend: the kernels as ``casadi.Function`` objects.

:func:`casadi_source` prints every :class:`~krondyn.codegen.program.Program`
(CSE kept) as a Python function over CasADi symbols, and a ``functions()``
that builds, from SX expressions of those kernels, the functions

==============  =====================  =====================================
name            inputs                 outputs
==============  =====================  =====================================
``M``           q, p                   M (n×n), eq. (28)
``C``           q, qd, p               C (n×n), eq. (52)
``g``           q, p                   g (n), eq. (45)
``MCg``         q, qd, p               M, C, g
``bias``        q, qd, p               C q̇ + g (n)
``M_bias``      q, qd, p               M, C q̇ + g (one call, shared kinematics)
``tau``         q, qd, qdd, p          τ (n), with friction
``qdd``         q, qd, tau, p          q̈ (n): M q̈ = τ − C q̇ − g − τ_f by Cholesky
``Mdot``        q, qd, p               Ṁ = C + Cᵀ (eq. 55)
``dM_dq``       q, p                   ∂M/∂q (n×n², Definition 2)
``friction``    qd, p                  τ_f (n)
==============  =====================  =====================================

``p`` is the vector of runtime parameters (``free=``; size 0 without), so a
``casadi.Opti`` or ``nlpsol`` problem can take inertial parameters as
decision variables. The functions are SX functions: they can be called on
numbers, SX or MX, mapped over batches (``f.map(N)``), differentiated
(``casadi.jacobian``), and turned into C by CasADi's own generator
(``f.generate()``).

The module is a real ``.py`` file (the cache, or ``krondyn export --lang
casadi``) imported with importlib, and needs only CasADi.

>>> from krondyn.codegen.pysource import doc_programs
>>> "functions = _methods.functions" in casadi_source(doc_programs(), n=2, m=0, robot_name="planar2r", version="0")
True
"""
from __future__ import annotations

import threading

from ..errors import KrondynError
from .front import CompiledModel, check_params, check_states
from .pysource import CASADI, TASK_KERNELS, ModuleKind, bound_methods, export_module, module_source
from .program import Program, upper_index

__all__ = ["casadi_source", "CasadiModel", "export_files"]



def _upper_table(n: int) -> list[str]:
    return [f"_UPPER = {tuple(upper_index(n))!r}"]


def _functions_tail(xnames) -> list[str]:
    return [f"HAS_TASK = {TASK_KERNELS <= set(xnames)}", "", ""] + bound_methods(
        "casadi_methods", "CasadiMethods", ("expressions", "functions", "task_functions", "derivative_functions"))


CASADI_MODULE = ModuleKind(
    lang=CASADI, title="CasADi", suffix="casadi",
    doc=("functions() returns a dict of casadi.Function (SX), each with inputs named q, qd, qdd, tau, p:",
         "  M(q, p); C(q, qd, p); g(q, p); MCg(q, qd, p); bias(q, qd, p) = C qd + g; M_bias(q, qd, p);",
         "  tau(q, qd, qdd, p); qdd(q, qd, tau, p) (Cholesky); Mdot(q, qd, p); dM_dq(q, p) (n x n*n);",
         "  friction(qd, p). p holds the runtime parameters (PARAM_NAMES), size NP."),
    imports=("import casadi as _ca",), tables=_upper_table,
    prelude=("", "", "def _stack(xs):", "    return _ca.vertcat(*xs)", "", ""),
    zero_out="_ca.SX(0, 1)", fence=None, tail=_functions_tail)


def casadi_source(programs: dict[str, Program], **kwargs) -> str:
    """The source of the CasADi module of a model (the arguments of
    :func:`krondyn.codegen.pysource.module_source`): its kernels and the functions of
    :class:`~krondyn.codegen.casadi_methods.CasadiMethods` bound to them."""
    return module_source(CASADI_MODULE, programs, **kwargs)


#: method → (state argument names, number of outputs)
_SIGNATURES = {"M": ("q",), "C": ("q", "qd"), "g": ("q",), "MCg": ("q", "qd"), "tau": ("q", "qd", "qdd"),
               "qdd": ("q", "qd", "tau"), "Mdot": ("q", "qd"), "dM_dq": ("q",), "friction": ("qd",),
               "bias": ("q", "qd"), "M_bias": ("q", "qd")}
_SIGNATURES.update({"fk": ("q",), "jacobian": ("q",), "jacobian_dot_qd": ("q", "qd"),
                    "tau_derivatives": ("q", "qd", "qdd"), "qdd_derivatives": ("q", "qd", "tau")})
_VECTORS = {"g", "tau", "qdd", "friction", "bias", "jacobian_dot_qd"}
_TUPLES = {"MCg", "M_bias", "tau_derivatives", "qdd_derivatives"}


class CasadiModel(CompiledModel):
    r"""M, C, g, τ, q̈, Ṁ, ∂M/∂q as CasADi functions (from ``krondyn.compile(robot, backend="casadi")``).

    :attr:`functions` maps a name (``M, C, g, MCg, bias, tau, qdd, Mdot,
    dM_dq, friction``) to its ``casadi.Function``. The methods call them:
    on CasADi symbols (SX or MX, column vectors of n entries) they return
    symbols, for ``casadi.Opti`` / ``nlpsol``; on numbers — one state (n,)
    or a batch (N, n), evaluated with ``Function.map`` — NumPy arrays shaped
    like the C backend's. ``params=`` may be a symbol too.

    Attributes
    ----------
    n : int
    functions : dict of str → casadi.Function
    module : module
        The generated module.
    free : tuple of str
    params : ndarray, shape (m,)
    """

    backend = "casadi"

    def __init__(self, module, *, robot, free, params, has_friction: bool, info: dict, functions=None):
        import numpy as np
        self.module = module
        self._setup(robot=robot, free=free, has_friction=has_friction, info=info, n=module.N)
        self._defaults = np.array(params, dtype=float).reshape(-1)
        from .casadi_methods import CasadiMethods
        self._methods = CasadiMethods(module)
        self.functions = functions if functions is not None else self._methods.functions()
        self._maps: dict = {}
        self._buffers = threading.local()     # id(function) -> (function, buffer, eval, inputs, outputs), per thread

    def _default_params(self):
        return self._defaults

    def _with_defaults(self, values) -> "CasadiModel":
        return CasadiModel(self.module, robot=self.robot, free=self.free, params=values,
                           has_friction=self.has_friction, info=self.info, functions=self.functions)

    def _call(self, fn, values, params, f=None):
        import casadi as ca
        import numpy as np
        f = f if f is not None else self.functions[fn]
        symbolic = (ca.SX, ca.MX)
        p = params if isinstance(params, symbolic) else check_params(fn, params, self._defaults, self.free)
        if any(isinstance(v, symbolic) for v in values) or isinstance(p, symbolic):
            return f(*values, p)
        arrays = check_states(fn, _SIGNATURES[fn], values, self.n, asarray=lambda x: np.asarray(x, dtype=float))
        if arrays[0].ndim == 1:
            outs = self._evaluate(f, arrays, p)
            res = tuple(self._shape(fn, o, None, k) for k, o in enumerate(outs))
        else:
            N = arrays[0].shape[0]
            if N == 0:                      # Function.map refuses N = 0: empty arrays
                return self._empty(fn, f)
            key = (f.name(), id(f), N)
            if key not in self._maps:
                self._maps[key] = f.map(N)
            out = self._maps[key](*[a.T for a in arrays], p)
            outs = out if isinstance(out, tuple) else (out,)
            res = tuple(self._shape(fn, np.array(o), N, k) for k, o in enumerate(outs))
        return res if fn in _TUPLES else res[0]

    def _evaluate(self, f, arrays, p):
        """One state through the function's evaluation buffer (``Function.buffer``: no
        argument conversion, about a third of a plain call's cost): the inputs are copied into
        arrays the buffer holds, the dense outputs copied out of it (per thread)."""
        import numpy as np
        entry = self._buffers.__dict__.get(id(f))
        if entry is None:
            dense = _densified(f)
            buf, run = dense.buffer()
            ins = [np.zeros(dense.size1_in(k)) for k in range(dense.n_in())]
            outs = [np.zeros(dense.size_out(k), order="F") for k in range(dense.n_out())]   # column-major
            for k, a in enumerate(ins):
                buf.set_arg(k, memoryview(a))
            for k, o in enumerate(outs):
                buf.set_res(k, memoryview(o.T))
            entry = self._buffers.__dict__[id(f)] = (f, buf, run, ins, outs)
        _, _, run, ins, outs = entry
        for dst, a in zip(ins, arrays):
            dst[:] = a
        ins[-1][:] = p
        run()
        return [o.copy(order="C") for o in outs]

    @staticmethod
    def _vector(fn, k):
        return fn in _VECTORS or (fn == "MCg" and k == 2) or (fn == "M_bias" and k == 1)

    @classmethod
    def _empty(cls, fn, f):
        """The outputs of *f* for a batch of no states: (0, rows) or (0, rows, cols)."""
        import numpy as np
        res = tuple(np.zeros((0, f.size1_out(k)) if cls._vector(fn, k) else (0,) + tuple(f.size_out(k)))
                    for k in range(f.n_out()))
        return res if fn in _TUPLES else res[0]

    @classmethod
    def _shape(cls, fn, a, N, k):
        vector = cls._vector(fn, k)
        if N is None:
            return a.reshape(-1) if vector else a
        if vector:                          # (n, N)
            return a.T.copy()
        rows, cols = a.shape                # (rows, N * cols per state)
        return a.reshape(rows, N, cols // N).transpose(1, 0, 2).copy()

    # ---- the methods
    def M(self, q, *, params=None):
        return self._call("M", (q,), params)

    def C(self, q, qd, *, params=None):
        return self._call("C", (q, qd), params)

    def g(self, q, *, params=None):
        return self._call("g", (q,), params)

    def MCg(self, q, qd, *, params=None):
        return self._call("MCg", (q, qd), params)

    def bias(self, q, qd, *, params=None):
        """C(q, q̇) q̇ + g(q) (no friction)."""
        return self._call("bias", (q, qd), params)

    def M_bias(self, q, qd, *, params=None):
        """(M(q), C(q, q̇) q̇ + g(q)) from one call, what a controller or a simulator step needs."""
        return self._call("M_bias", (q, qd), params)

    def tau(self, q, qd, qdd, *, params=None):
        return self._call("tau", (q, qd, qdd), params)

    def qdd(self, q, qd, tau, *, params=None):
        return self._call("qdd", (q, qd, tau), params)

    def Mdot(self, q, qd, *, params=None):
        return self._call("Mdot", (q, qd), params)

    def dM_dq(self, q, *, params=None):
        return self._call("dM_dq", (q,), params)

    def friction(self, qd, *, params=None):
        return self._call("friction", (qd,), params)

    # ---- task space and derivatives (as the NumericModel's methods of the same names)
    def _frame(self, fn, link, default):
        return self._link(fn, link, default)

    def _task_function(self, fn, link):
        if "tau_derivatives" not in self.functions:
            raise KrondynError(f"{fn}: this CasADi module was generated without the task-space programs")
        if link == self.n + 1:
            return self.functions[fn]
        key = ("task", link)
        if key not in self._maps:
            self._maps[key] = self._methods.task_functions(link)
        return self._maps[key][fn]

    def _fk(self, q, link=None, *, params=None):
        import numpy as np
        if link is None:
            frames = [self._fk(q, i, params=params) for i in range(1, self.n + 1)]
            if any(not isinstance(f, np.ndarray) for f in frames):
                return frames
            return np.stack(frames, axis=-3)
        which = self._frame("fk", link, self.n + 1)
        return self._call("fk", (q,), params, f=self._task_function("fk", which))

    def _jacobian(self, q, link="tool", *, params=None):
        which = self._frame("jacobian", link, self.n + 1)
        return self._call("jacobian", (q,), params, f=self._task_function("jacobian", which))

    def _jacobian_dot_qd(self, q, qd, link="tool", *, params=None):
        which = self._frame("jacobian_dot_qd", link, self.n + 1)
        return self._call("jacobian_dot_qd", (q, qd), params, f=self._task_function("jacobian_dot_qd", which))

    def tau_derivatives(self, q, qd, qdd, *, params=None):
        return self._call("tau_derivatives", (q, qd, qdd), params)

    def qdd_derivatives(self, q, qd, tau, *, params=None):
        return self._call("qdd_derivatives", (q, qd, tau), params)


def _densified(f):
    """*f* with dense outputs (structural zeros stored): what ``Function.buffer`` fills into
    a full array. An SX function is rebuilt; an external one must be dense already."""
    import casadi as ca
    if all(f.sparsity_out(k).is_dense() for k in range(f.n_out())):
        return f
    x = f.sx_in()
    return ca.Function(f.name(), x, [ca.densify(e) for e in f.call(x)], f.name_in(), f.name_out())


def export_files(programs, n, m, ident, header, has_friction, *, prepared, version) -> dict:
    """``krondyn export --lang casadi``: ``<ident>_casadi.py``, the module
    (``functions()``) with the robot's parameter values as ``PARAMS``."""
    return export_module(CASADI_MODULE, programs, n, m, ident, header, has_friction, prepared=prepared,
                         version=version)
