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
>>> "def M(q, p=PARAMS):" in jax_source(doc_programs(), n=2, m=0, robot_name="planar2r", version="0")
True
"""
from __future__ import annotations

from ..errors import KrondynError, StateError
from .escape import python_text
from .front import CompiledModel
from .printers import Language
from .program import Program, upper_index
from .pysource import floats_literal, kernel_table, names_literal, revolute_flags, support_flags

__all__ = ["jax_source", "JaxModel", "export_files"]

JAX = Language("jax", {"sin": "_jnp.sin", "cos": "_jnp.cos", "tan": "_jnp.tan", "exp": "_jnp.exp",
                       "log": "_jnp.log", "Abs": "_jnp.abs", "sqrt": "_jnp.sqrt"}, power="**")


def jax_source(programs: dict[str, Program], *, n: int, m: int, robot_name: str, version: str,
               param_names: tuple[str, ...] = (), params=None, has_friction: bool = False,
               header: list[str] | None = None, extra: dict | None = None, revolute=(), support=()) -> str:
    """The source of the JAX module of a model.

    Parameters
    ----------
    programs : dict of str → Program
        From :func:`krondyn.codegen.spatial.spatial_programs` (every program
        of the dict becomes a kernel ``_<name>``, listed in ``KERNELS``).
    n, m : int
        Joints and runtime parameters.
    params : sequence of float, optional
        Default values of the runtime parameters written into the module as
        ``PARAMS`` (standalone export); None leaves ``PARAMS = None`` and
        every call passes ``p``.
    header : list of str, optional
        Extra docstring lines, already escaped (:func:`krondyn.codegen.escape.python_text`).
    extra : dict of str → Program, optional
        The task-space and derivative programs
        (:func:`krondyn.codegen.extras.extra_programs`), written as kernels
        ``_x_<name>``; with them the module has ``fk``, ``jacobian``,
        ``jacobian_dot_qd``, ``tau_derivatives`` and ``qdd_derivatives``.
    revolute : sequence of bool
        Per joint, whether it is revolute (the Jacobian's columns).
    support : sequence of sequence of bool
        Per frame, per joint, whether the joint moves the frame (the Jacobian's non-zero
        columns; :func:`krondyn.codegen.taskspace.support_table`); empty: a chain's.
    """
    nk = dict(programs["kin"].groups)["k"]
    title = f"krondyn {python_text(version)}: JAX dynamics of \"{python_text(robot_name)}\" (n = {n}); generated, do not edit."
    doc = [title, ""] + list(header or []) + [
        "Pure jax.numpy: jit, vmap, grad, jacfwd and lax.scan work on every function.",
        "Enable float64 with jax.config.update('jax_enable_x64', True) (float32 otherwise).",
        "Functions take one state (arrays of shape (n,)) and p, the runtime parameters:",
        "  M(q, p) (n, n); C(q, qd, p) (n, n); g(q, p) (n,); MCg(q, qd, p); tau(q, qd, qdd, p) (n,);",
        "  qdd(q, qd, tau, p) (n,) by Cholesky; Mdot(q, qd, p) (n, n); dM_dq(q, p) (n, n*n); friction(qd, p) (n,).",
        "Batches: jax.vmap(M, in_axes=(0, None)).",
    ]
    up = upper_index(n)
    sym_idx = [0] * (n * n)
    for u, (i, j) in enumerate(up):
        sym_idx[i * n + j] = u
        sym_idx[j * n + i] = u
    lines = ['"""' + "\n".join(doc) + '\n"""',
             "import jax as _jax",
             "import jax.numpy as _jnp",
             "import jax.scipy.linalg as _jsl",
             "",
             f"N = {n}",
             f"NP = {m}",
             f"NK = {nk}",
             f"PARAM_NAMES = {names_literal(param_names)}",
             f"PARAMS = {floats_literal(params) if params is not None else None}",
             f"HAS_FRICTION = {bool(has_friction)}",
             f"_SYM = {tuple(sym_idx)!r}",
             "",
             "",
             "def _stack(xs):",
             "    return _jnp.stack([_jnp.asarray(x) for x in xs])",
             "", "",
             "def _fence(x):",
             '    """x, computed once: XLA cannot fuse a scatter\'s operand into its consumers."""',
             "    return x.at[0].set(x[0])",
             "", ""]
    xnames = kernel_table(lines, programs, extra, revolute, JAX, support=support, zero_out="_jnp.zeros(0)", fence="_fence")
    lines += ["", "", _METHODS]
    if {"fk", "fkd", "dtau", "kin", "M", "tau"} <= set(xnames):
        lines += ["", _TASK_METHODS]
    return "\n".join(lines) + "\n"


_METHODS = '''def _p(p):
    if p is None:
        if NP:
            raise ValueError("p: this model has runtime parameters " + ", ".join(PARAM_NAMES) + ": pass p")
        return _jnp.zeros(0)
    return _jnp.asarray(p)


def _sym(mu):
    return mu[_jnp.asarray(_SYM)].reshape(N, N)


def M(q, p=PARAMS):
    """Inertia matrix M(q) (eq. 28), shape (N, N)."""
    p = _p(p)
    return _sym(_M(_kin(q, p), p))


def C(q, qd, p=PARAMS):
    """Coriolis matrix C(q, qd) (eq. 52), shape (N, N)."""
    p = _p(p)
    return _C(_kin(q, p), qd, p).reshape(N, N)


def g(q, p=PARAMS):
    """Gravity vector g(q) (eq. 45), shape (N,)."""
    return _g(q, _p(p))


def MCg(q, qd, p=PARAMS):
    """(M, C, g) sharing the kinematic stage."""
    p = _p(p)
    k = _kin(q, p)
    return _sym(_M(k, p)), _C(k, qd, p).reshape(N, N), _gk(k, p)


def friction(qd, p=PARAMS):
    """Joint friction G^2 B qd + |G| Tc+- (0 at rest) + phi1/2 (tanh(phi2 (qd + phi3)/2) - tanh(phi2 phi3/2))
    (the sigmoid phi1/(1 + exp(-phi2 (qd + phi3))) - phi1/(1 + exp(-phi2 phi3)), without overflow), shape (N,)."""
    fr = _friction(_p(p)).reshape(6, N)
    a = 0.5 * fr[4]
    return (fr[0] * qd + _jnp.where(qd > 0, fr[1], _jnp.where(qd < 0, fr[2], 0.0))
            + 0.5 * fr[3] * (_jnp.tanh(a * (qd + fr[5])) - _jnp.tanh(a * fr[5])))


def _friction_dqd(fr, qd):
    """d friction_i / d qd_i from the constants fr (6, N): G^2 B + phi1 phi2/4 (1 - tanh^2(phi2 (qd + phi3)/2))."""
    t = _jnp.tanh(0.5 * fr[4] * (qd + fr[5]))
    return fr[0] + 0.25 * fr[3] * (fr[4] * ((1.0 - t) * (1.0 + t)))


def tau(q, qd, qdd, p=PARAMS):
    """Inverse dynamics M qdd + C qd + g (+ friction), shape (N,)."""
    p = _p(p)
    t = _tau(_kin(q, p), qd, qdd, p)
    if HAS_FRICTION:
        t = t + friction(qd, p)
    return t


def qdd(q, qd, tau_, p=PARAMS):
    """Forward dynamics: M qdd = tau - C qd - g - friction, by a Cholesky solve."""
    p = _p(p)
    k = _kin(q, p)
    b = tau_ - _tau(k, qd, _jnp.zeros_like(qd), p)
    if HAS_FRICTION:
        b = b - friction(qd, p)
    return _jsl.cho_solve(_jsl.cho_factor(_sym(_M(k, p)), lower=True), b)


def Mdot(q, qd, p=PARAMS):
    """Mdot = C + C^T (eq. 55), shape (N, N)."""
    c = C(q, qd, p)
    return c + c.T


def dM_dq(q, p=PARAMS):
    """dM/dq in the layout of Definition 2: column j N + k holds dM[:, j]/dq_k; shape (N, N*N)."""
    p = _p(p)
    k = _kin(q, p)
    cs = _jax.vmap(lambda e: _C(k, e, p).reshape(N, N))(_jnp.eye(N, dtype=_jnp.result_type(q, float)))
    d = cs + _jnp.swapaxes(cs, 1, 2)
    return _jnp.transpose(d, (1, 2, 0)).reshape(N, N * N)
'''


_TASK_METHODS = '''
def _frames(buf):
    """Rotations (N+1, 3, 3) and origins (N+1, 3) of the link frames 1..N and the tool."""
    t = buf[:12 * (N + 1)].reshape(N + 1, 12)
    return t[:, :9].reshape(N + 1, 3, 3), t[:, 9:]


def fk(q, link=0, p=PARAMS):
    """T_0_i (eq. 15): link=0 every link frame (N, 4, 4); 1..N that link's; N + 1 the tool frame (4, 4)."""
    R, o = _frames(_x_fk(q, _p(p)))
    T = _jnp.concatenate([_jnp.concatenate([R, o[:, :, None]], axis=2),
                          _jnp.broadcast_to(_jnp.asarray([0.0, 0.0, 0.0, 1.0], dtype=R.dtype), (N + 1, 1, 4))], axis=1)
    return T[:N] if link == 0 else T[link - 1]


def _jac(buf, link):
    base = 12 * (N + 1)
    z = buf[base:base + 3 * N].reshape(N, 3)
    o = buf[base + 3 * N:base + 6 * N].reshape(N, 3)
    pos = buf[12 * (link - 1) + 9:12 * (link - 1) + 12]
    last = min(link, N)
    zero = _jnp.zeros(3, dtype=buf.dtype)
    cols = []
    for j in range(N):
        if not SUPPORT[link - 1][j]:
            cols.append(_jnp.zeros(6, dtype=buf.dtype))
        elif REVOLUTE[j]:
            cols.append(_jnp.concatenate([_jnp.cross(z[j], pos - o[j]), z[j]]))
        else:
            cols.append(_jnp.concatenate([z[j], zero]))
    return _jnp.stack(cols, axis=1), pos, z, o, last


def jacobian(q, link=N + 1, p=PARAMS):
    """Geometric Jacobian (eq. 23-24) of frame *link* (1..N, N + 1 the tool), rows [linear; angular], (6, N)."""
    return _jac(_x_fk(q, _p(p)), link)[0]


def jacobian_dot_qd(q, qd, link=N + 1, p=PARAMS):
    """Jdot qd of frame *link*: its origin's classical acceleration at qdd = 0, (6,)."""
    buf = _x_fkd(q, qd, _p(p))
    J, pos, z, o, last = _jac(buf, link)
    base = 12 * (N + 1) + 6 * N
    zd = buf[base:base + 3 * N].reshape(N, 3)
    od = buf[base + 3 * N:base + 6 * N].reshape(N, 3)
    pd = J[:3] @ qd
    out = _jnp.zeros(6, dtype=buf.dtype)
    for k in range(last):
        if not SUPPORT[link - 1][k]:
            continue
        if REVOLUTE[k]:
            lin = _jnp.cross(zd[k], pos - o[k]) + _jnp.cross(z[k], pd - od[k])
            out = out + _jnp.concatenate([lin, zd[k]]) * qd[k]
        else:
            out = out + _jnp.concatenate([zd[k], _jnp.zeros(3, dtype=buf.dtype)]) * qd[k]
    return out


def tau_derivatives(q, qd, qdd, p=PARAMS):
    """(dtau/dq, dtau/dqd), each (N, N), from the generated forward-mode program (the friction's derivative on the diagonal)."""
    p = _p(p)
    d = _x_dtau(_x_kin(q, p), qd, qdd, p)
    dq, dqd = d[:N * N].reshape(N, N), d[N * N:].reshape(N, N)
    if HAS_FRICTION:
        dqd = dqd + _jnp.diag(_friction_dqd(_x_friction(p).reshape(6, N), qd))
    return dq, dqd


def qdd_derivatives(q, qd, tau_, p=PARAMS):
    """(dqdd/dq, dqdd/dqd, dqdd/dtau = M^-1), each (N, N), by solves with the Cholesky factor of M."""
    p = _p(p)
    k = _x_kin(q, p)
    c = _jsl.cho_factor(_sym(_x_M(k, p)), lower=True)
    b = _x_tau(k, qd, _jnp.zeros_like(qd), p)
    if HAS_FRICTION:
        b = b + friction(qd, p)
    a = _jsl.cho_solve(c, tau_ - b)
    dq, dqd = tau_derivatives(q, qd, a, p)
    return _jsl.cho_solve(c, -dq), _jsl.cho_solve(c, -dqd), _jsl.cho_solve(c, _jnp.eye(N, dtype=a.dtype))
'''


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

    def _default_params(self):
        return self._defaults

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

    # ---- argument handling
    def _p(self, fn, params):
        import jax.numpy as jnp
        import numpy as np
        m = len(self.free)
        if params is None:
            if np.isnan(self._defaults).any():
                missing = [nm for nm, v in zip(self.free, self._defaults) if np.isnan(v)]
                raise StateError(f"{fn}: params: no value for {missing[0]}: pass params=")
            return jnp.asarray(self._defaults)
        p = jnp.asarray(params)
        if p.shape != (m,):
            raise StateError(f"{fn}: params: expected {m} values (the names in free), got shape {p.shape}")
        return p

    def _states(self, fn, names, values):
        import jax.numpy as jnp
        out, shape = [], None
        for name, x in zip(names, values):
            try:
                a = jnp.asarray(x)
            except TypeError:
                raise StateError(f"{fn}: {name}: not an array of numbers") from None
            if a.ndim not in (1, 2) or a.shape[-1] != self.n:
                raise StateError(f"{fn}: {name}: expected shape ({self.n},) or (N, {self.n}), got {a.shape}")
            if shape is None:
                shape = a.shape
            elif a.shape != shape:
                raise StateError(f"{fn}: {name}: expected shape {shape} like the first argument")
            if not jnp.issubdtype(a.dtype, jnp.floating):
                a = a.astype(jnp.result_type(float))
            out.append(a)
        return out

    def _call(self, fn, names, values, params):
        import jax
        states = self._states(fn, names, values)
        p = self._p(fn, params)
        f = getattr(self.module, fn)
        if states[0].ndim == 1:
            return f(*states, p)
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
        import functools
        import jax
        if not hasattr(self.module, fn):
            raise KrondynError(f"{fn}: this JAX module was generated without the task-space programs")
        states = self._states(fn, names, values)
        p = self._p(fn, params)
        f = functools.partial(getattr(self.module, fn), **static)
        if states[0].ndim == 1:
            return f(*states, p=p)
        return jax.vmap(lambda *a: f(*a, p=p))(*states)

    def fk(self, q, link=None, *, params=None):
        return self._task("fk", ("q",), (q,), params, link=self._link("fk", link, 0))

    def jacobian(self, q, link="tool", *, params=None):
        return self._task("jacobian", ("q",), (q,), params, link=self._link("jacobian", link, self.n + 1))

    def jacobian_dot_qd(self, q, qd, link="tool", *, params=None):
        return self._task("jacobian_dot_qd", ("q", "qd"), (q, qd), params,
                          link=self._link("jacobian_dot_qd", link, self.n + 1))

    def tau_derivatives(self, q, qd, qdd, *, params=None):
        return self._task("tau_derivatives", ("q", "qd", "qdd"), (q, qd, qdd), params)

    def qdd_derivatives(self, q, qd, tau, *, params=None):
        return self._task("qdd_derivatives", ("q", "qd", "tau"), (q, qd, tau), params)


def export_files(programs, n, m, ident, header, has_friction, *, prepared, version) -> dict:
    """``krondyn export --lang jax``: ``<ident>_jax.py``, the module with the
    robot's parameter values as the default ``p`` (``PARAMS``)."""
    from .extras import extra_programs
    text = jax_source(programs, n=n, m=m, robot_name=ident, version=version, param_names=prepared.free,
                      params=prepared.defaults, has_friction=has_friction, header=header,
                      extra=extra_programs(prepared), revolute=revolute_flags(prepared.robot),
                      support=support_flags(prepared.robot))
    return {f"{ident}_jax.py": text}
