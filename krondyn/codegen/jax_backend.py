r"""The JAX backend: the kernels as pure ``jax.numpy`` functions.

:func:`jax_source` prints every :class:`~krondyn.codegen.program.Program`
of the model (CSE kept: one Python assignment per temporary) as a function of
one state on 0-d arrays, plus the methods M, C, g, MCg, τ, q̈, Ṁ, ∂M/∂q and
friction built on them. The module is a real ``.py`` file (in the cache, or
written by ``krondyn export --lang jax``), imported with importlib — never
``exec`` of strings — and needs nothing but JAX: it can be vendored.

Because the functions are pure ``jax.numpy``, they trace: ``jax.jit``,
``jax.vmap``, ``jax.grad`` / ``jax.jacfwd`` and ``jax.lax.scan`` all work on
them, on any device JAX has (there is no device-specific code). The runtime
parameters (``free=``) are an ordinary input ``p``, so gradients with respect
to inertial parameters come for free.

Speed: XLA's CPU compiler makes one loop fusion per output of such a
scalar program and copies every cheap shared producer into each of them. The
kernels therefore first evaluate the sines and cosines of the inputs as two
vector operations passed through ``_fence`` (an identity scatter, which XLA
cannot fuse into its consumers), so that they are computed once
(:func:`krondyn.codegen.pysource.hoisted_functions`). A jitted call of one state is still dominated by
the number of fusions XLA makes (about 0.65 µs each on the CPU's thunk
runtime, ~30 for the Panda's M + bias); a ``vmap`` batch by the arithmetic.

Precision: with ``jax.config.update("jax_enable_x64", True)`` everything is
float64 and agrees with the C backend to ~1e-15 relative. Without it JAX
computes in float32: expect a few 1e-7 relative on M, C, g and τ (a few 1e-5
on q̈, which solves with M), like any float32 code.

:class:`JaxModel` wraps a loaded module with the interface of
:class:`~krondyn.codegen.numeric_model.NumericModel`: one state (n,) or a
batch (N, n) (through ``jax.vmap``), the keyword ``params=``.

>>> from krondyn.codegen.jax_backend import jax_source
>>> from krondyn.codegen.pysource import doc_programs
>>> text = jax_source(doc_programs(), n=2, m=0, robot_name="planar2r", version="0")
>>> "def _M(k, p):" in text and "M = _methods.M" in text
True
"""
from __future__ import annotations

from ..errors import KrondynError
from .front import CompiledModel, check_params, check_states
from .program import Program, upper_index
from .pysource import JAX, TASK_KERNELS, ModuleKind, bound_methods, export_module, module_source

__all__ = ["jax_source", "JaxModel", "export_files"]


#: the functions of the module (the methods of :class:`~krondyn.codegen.jax_methods.JaxMethods`)
_METHOD_NAMES = ("M", "C", "g", "MCg", "friction", "tau", "qdd", "Mdot", "dM_dq")
_TASK_NAMES = ("fk", "jacobian", "jacobian_dot_qd", "tau_derivatives", "qdd_derivatives")


def _sym_table(n: int) -> list[str]:
    """``_SYM``: entry i n + j of M is entry ``_SYM[i n + j]`` of its upper triangle."""
    sym_idx = [0] * (n * n)
    for u, (i, j) in enumerate(upper_index(n)):
        sym_idx[i * n + j] = u
        sym_idx[j * n + i] = u
    return [f"_SYM = {tuple(sym_idx)!r}"]


def _methods_tail(xnames) -> list[str]:
    task = TASK_KERNELS <= set(xnames)
    return ["", ""] + bound_methods("jax_methods", "JaxMethods", _METHOD_NAMES + (_TASK_NAMES if task else ()))


JAX_MODULE = ModuleKind(
    lang=JAX, title="JAX", suffix="jax",
    doc=("Pure jax.numpy: jit, vmap, grad, jacfwd and lax.scan work on every function.",
         "Enable float64 with jax.config.update('jax_enable_x64', True) (float32 otherwise).",
         "Functions take one state (arrays of shape (n,)) and p, the runtime parameters:",
         "  M(q, p) (n, n); C(q, qd, p) (n, n); g(q, p) (n,); MCg(q, qd, p); tau(q, qd, qdd, p) (n,);",
         "  qdd(q, qd, tau, p) (n,) by Cholesky; Mdot(q, qd, p) (n, n); dM_dq(q, p) (n, n*n); friction(qd, p) (n,).",
         "Batches: jax.vmap(M, in_axes=(0, None))."),
    imports=("import jax as _jax", "import jax.numpy as _jnp", "import jax.scipy.linalg as _jsl"),
    tables=_sym_table,
    prelude=("", "", "def _stack(xs):", "    return _jnp.stack([_jnp.asarray(x) for x in xs])", "", "",
             "def _fence(x):", '    """x, computed once: XLA cannot fuse a scatter\'s operand into its consumers."""',
             "    return x.at[0].set(x[0])", "", ""),
    zero_out="_jnp.zeros(0)", fence="_fence", tail=_methods_tail)


def jax_source(programs: dict[str, Program], **kwargs) -> str:
    """The source of the JAX module of a model: its kernels and its methods (the arguments of
    :func:`krondyn.codegen.pysource.module_source`).

    The methods are :class:`~krondyn.codegen.jax_methods.JaxMethods`, printed from its source
    and bound to the module's kernels, so that the module needs nothing but JAX (the
    export); :class:`JaxModel` runs krondyn's own class over the same kernels.
    """
    return module_source(JAX_MODULE, programs, **kwargs)


def _jax_array(x):
    """*x* as a JAX array; integers become JAX's default float."""
    import jax.numpy as jnp
    a = jnp.asarray(x)
    return a if jnp.issubdtype(a.dtype, jnp.floating) else a.astype(jnp.result_type(float))


class JaxModel(CompiledModel):
    r"""M, C, g, τ, q̈, Ṁ, ∂M/∂q as JAX functions (from ``krondyn.compile(robot, backend="jax")``).

    Every method takes one state, shape (n,), or a batch, shape (N, n)
    (mapped with ``jax.vmap``), and the keyword ``params`` (the runtime
    parameters named in ``free``, shape (m,), default :attr:`params`),
    and returns JAX arrays. The methods are traceable: wrap them in
    ``jax.jit``, ``jax.grad`` (also with respect to ``params``),
    ``jax.jacfwd``, ``jax.lax.scan``. Results are float64 when
    ``jax_enable_x64`` is on, else float32.

    ``kernels`` holds every generated kernel of the module (raw flat
    outputs), including programs that have no method here.

    Attributes
    ----------
    n : int
    robot : Robot
    backend : str
        ``"jax"``.
    free : tuple of str
    params : ndarray, shape (m,)
    has_friction : bool
    module : module
        The generated module (also usable on its own).
    info : dict
    """

    backend = "jax"

    def __init__(self, module, *, robot, free, params, has_friction: bool, info: dict):
        import numpy as np
        self.module = module
        self._setup(robot=robot, free=free, has_friction=has_friction, info=info, n=module.N)
        self._defaults = np.array(params, dtype=float).reshape(-1)
        self.kernels = dict(module.KERNELS)
        from .jax_methods import JaxMethods
        self._methods = JaxMethods(module)

    def _default_params(self):
        return self._defaults

    @property
    def _xp(self):
        """The array module of the front's compositions (named frames, the centre of mass)."""
        import jax.numpy as jnp
        return jnp

    def _with_defaults(self, values) -> "JaxModel":
        return JaxModel(self.module, robot=self.robot, free=self.free, params=values,
                        has_friction=self.has_friction, info=self.info)

    def _linear_blocks(self, dq, dqd, minv):
        import jax.numpy as jnp
        n, lead = self.n, dq.shape[:-2]
        top = jnp.broadcast_to(jnp.concatenate([jnp.zeros((n, n)), jnp.eye(n)], axis=1), lead + (n, 2 * n))
        A = jnp.concatenate([top, jnp.concatenate([dq, dqd], axis=-1)], axis=-2)
        B = jnp.concatenate([jnp.zeros(lead + (n, n), dtype=minv.dtype), minv], axis=-2)
        return A, B

    # ---- argument handling (the front's checks; no finiteness test on traced values)
    def _call(self, fn, names, values, params, **static):
        import functools
        import jax
        import jax.numpy as jnp
        f = getattr(self._methods, fn)
        if static:
            f = functools.partial(f, **static)
        states = check_states(fn, names, values, self.n, asarray=_jax_array, finite=False)
        p = check_params(fn, params, self._defaults, self.free, asarray=jnp.asarray, finite=False)
        if states[0].ndim == 1:
            return f(*states, p=p)
        if fn in _TASK_NAMES:
            return jax.vmap(lambda *a: f(*a, p=p))(*states)
        return jax.vmap(f, in_axes=(0,) * len(states) + (None,))(*states, p)

    # ---- the methods
    def M(self, q, *, params=None):
        return self._call("M", ("q",), (q,), params)

    def C(self, q, qd, *, params=None):
        return self._call("C", ("q", "qd"), (q, qd), params)

    def g(self, q, *, params=None):
        return self._call("g", ("q",), (q,), params)

    def MCg(self, q, qd, *, params=None):
        return self._call("MCg", ("q", "qd"), (q, qd), params)

    def tau(self, q, qd, qdd, *, params=None):
        return self._call("tau", ("q", "qd", "qdd"), (q, qd, qdd), params)

    def qdd(self, q, qd, tau, *, params=None):
        return self._call("qdd", ("q", "qd", "tau"), (q, qd, tau), params)

    def Mdot(self, q, qd, *, params=None):
        return self._call("Mdot", ("q", "qd"), (q, qd), params)

    def dM_dq(self, q, *, params=None):
        return self._call("dM_dq", ("q",), (q,), params)

    def friction(self, qd, *, params=None):
        return self._call("friction", ("qd",), (qd,), params)

    # ---- task space and derivatives (as the NumericModel's methods of the same names)
    def _task(self, fn, names, values, params, **static):
        if not hasattr(self.module, "_x_fk"):
            raise KrondynError(f"{fn}: this JAX module was generated without the task-space programs")
        return self._call(fn, names, values, params, **static)

    def _fk(self, q, link=None, *, params=None):
        return self._task("fk", ("q",), (q,), params, link=self._link("fk", link, 0))

    def _jacobian(self, q, link="tool", *, params=None):
        return self._task("jacobian", ("q",), (q,), params, link=self._link("jacobian", link, self.n + 1))

    def _jacobian_all(self, q, *, params=None):
        """The Jacobians (frames, 6, n) of the link frames, the tool and the named frames from one
        ``_x_fk`` pass."""
        import jax
        import jax.numpy as jnp
        if not hasattr(self.module, "_x_fk"):
            raise KrondynError("jacobians: this JAX module was generated without the task-space programs")
        m, n = self._methods, self.n

        def every(q, p):
            buf = m.k._x_fk(q, m._p(p))
            return jnp.stack([m._jac(buf, f)[0] for f in range(1, len(m.k.SUPPORT) + 1)])
        (q,) = check_states("jacobians", ("q",), (q,), n, asarray=_jax_array, finite=False)
        p = check_params("jacobians", params, self._defaults, self.free, asarray=jnp.asarray, finite=False)
        return every(q, p) if q.ndim == 1 else jax.vmap(lambda a: every(a, p))(q)

    def _jacobian_dot_qd(self, q, qd, link="tool", *, params=None):
        return self._task("jacobian_dot_qd", ("q", "qd"), (q, qd), params,
                          link=self._link("jacobian_dot_qd", link, self.n + 1))

    def tau_derivatives(self, q, qd, qdd, *, params=None):
        return self._task("tau_derivatives", ("q", "qd", "qdd"), (q, qd, qdd), params)

    def qdd_derivatives(self, q, qd, tau, *, params=None):
        return self._task("qdd_derivatives", ("q", "qd", "tau"), (q, qd, tau), params)


def export_files(programs, n, m, ident, header, has_friction, *, prepared, version) -> dict:
    """``krondyn export --lang jax``: ``<ident>_jax.py``, the module with the
    robot's parameter values as the default ``p`` (``PARAMS``)."""
    return export_module(JAX_MODULE, programs, n, m, ident, header, has_friction, prepared=prepared, version=version)
