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
(:func:`hoisted_functions`). A jitted call of one state is still dominated by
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
>>> "def M(q, p=PARAMS):" in jax_source(_doc_programs(), n=2, m=0, robot_name="planar2r", version="0")
True
"""
from __future__ import annotations

import math

import symengine as se

from ..errors import KrondynError, StateError
from .escape import python_text
from .printers import Language, to_source
from .program import Program, upper_index

__all__ = ["jax_source", "JaxModel", "kernel_args", "kernel_source", "require", "export_files"]

JAX = Language("jax", {"sin": "_jnp.sin", "cos": "_jnp.cos", "tan": "_jnp.tan", "exp": "_jnp.exp",
                       "log": "_jnp.log", "Abs": "_jnp.abs", "sqrt": "_jnp.sqrt"}, power="**")

#: kernels whose arguments are known (the C backend's table); others are inferred
_ORDER = ("k", "q", "qd", "qdd", "p")


def require(module: str, extra: str):
    """Import *module* or raise a one-line KrondynError naming the extra to install."""
    import importlib
    try:
        return importlib.import_module(module)
    except ImportError:
        raise KrondynError(f"backend={extra!r} needs the {module} package: pip install 'krondyn[{extra}]'") from None


def kernel_args(prog: Program) -> tuple[str, ...]:
    """The input arrays of kernel *prog*, in order: the C backend's table where
    it has the kernel, else the arrays the program's symbols name (k, q, q̇, q̈, p)."""
    from .c_backend import KERNEL_ARGS
    if prog.name in KERNEL_ARGS:
        return tuple(KERNEL_ARGS[prog.name])
    arrays = {a for a, _ in prog.symbols.values()}
    return tuple(a for a in _ORDER if a in arrays and (a == "p" or prog.uses(a)))


def _used(prog: Program) -> set:
    used = set()
    for _, e in prog.temps:
        used |= e.free_symbols
    for e in prog.outputs:
        used |= e.free_symbols
    return used


def kernel_source(prog: Program, lang: Language, fname: str, stack: str, *, zero_out: str | None = None,
                  fence: str | None = None) -> str:
    """One kernel as a Python function of arrays indexed per entry.

    Parameters
    ----------
    prog : Program
    lang : Language
        How functions are spelled (``_jnp.sin``, ``_ca.sin``).
    fname : str
        The function's name.
    stack : str
        The function that turns the list of outputs into one vector.
    zero_out : str, optional
        What to return for a program without outputs.
    fence : str, optional
        The name of a function ``x -> x`` that XLA cannot fuse into its
        consumers (JAX: ``_fence``). With it, the sines and cosines of the
        inputs are evaluated first as two vector operations whose result
        goes through *fence*, so that each is computed once (see
        :func:`hoisted_functions`).
    """
    syms = dict(prog.symbols)
    temps, outputs = list(prog.temps), list(prog.outputs)
    hoisted = hoisted_functions(prog) if fence else {}
    if hoisted:
        table = {}
        for j, call in enumerate(c for calls in hoisted.values() for c in calls):
            marker = se.Symbol(f"_hoisted_{j}")
            table[call] = marker
            syms[marker] = ("_f", j)
        temps = [(s, e.xreplace(table)) for s, e in temps]
        outputs = [e.xreplace(table) for e in outputs]

    def sym(s):
        arr, i = syms[s]
        return f"t{i}" if arr == "t" else f"_f[{i}]" if arr == "_f" else f"{arr}{i}"
    args = kernel_args(prog)
    used = _used(prog)
    lines = [f"def {fname}({', '.join(args)}):"]
    for a in args:
        for i in sorted({i for s, (arr, i) in syms.items() if arr == a and s in used}):
            lines.append(f"    {a}{i} = {a}[{i}]")
    if hoisted:
        parts = [f"{lang.functions[name]}({stack}([{', '.join(to_source(c.args[0], lang, sym) for c in calls)}]))"
                 for name, calls in hoisted.items()]
        lines.append(f"    _f = {fence}(_jnp.concatenate([{', '.join(parts)}]))")
    for s, e in temps:
        lines.append(f"    {sym(s)} = {to_source(e, lang, sym)}")
    if outputs:
        outs = ", ".join(to_source(e, lang, sym) for e in outputs)
        lines.append(f"    return {stack}([{outs}])")
    else:
        lines.append(f"    return {zero_out}")
    return "\n".join(lines)


def hoisted_functions(prog: Program) -> dict:
    """The sines and cosines of *prog* whose arguments read only its inputs
    (``sin(q1)``, ``cos(q2 + 0.5)``), per function name, in order of first use.

    XLA's CPU compiler fuses a scalar program into one loop per output and
    copies every cheap shared producer into each (the Panda's jitted M + bias
    evaluated each of its six sines and cosines 29 times): evaluated up front
    as vectors behind a fence, they are computed once, which matters most in
    batches (``vmap``: 2.3x the states per second).

    >>> [str(c) for c in hoisted_functions(_doc_programs()["kin"])["cos"]]
    ['cos(_q_0)', 'cos(_q_1)']
    """
    temps = {s for s, _ in prog.temps}
    found = {"sin": {}, "cos": {}}
    seen = set()
    for e in [e for _, e in prog.temps] + list(prog.outputs):
        stack = [e]
        while stack:
            x = stack.pop()
            if x in seen or not x.free_symbols or isinstance(x, se.Symbol):
                continue
            seen.add(x)
            name = type(x).__name__
            if name in found and len(x.args) == 1 and not (x.free_symbols & temps):
                found[name][x] = None
                continue
            stack.extend(reversed(x.args))
    return {name: list(calls) for name, calls in found.items() if calls}


def names_literal(names) -> str:
    """A tuple literal of parameter names (identifiers only, checked)."""
    for name in names:
        if not str(name).isidentifier():
            raise KrondynError(f"free: \"{python_text(name)}\" is not an identifier")
    return "(" + "".join(f"'{name}', " for name in names) + ")"


def floats_literal(values) -> str:
    out = []
    for v in values:
        v = float(v)
        out.append("float('nan')" if math.isnan(v) else repr(v))
    return "(" + "".join(f"{v}, " for v in out) + ")"


def kernel_table(lines: list, programs: dict, extra: dict | None, revolute, lang: Language, *,
                 zero_out: str, fence: str | None = None) -> list[str]:
    """Append to *lines* every kernel of *programs* (``_name``) and of the task-space and
    derivative programs *extra* (``_x_name``), the tables ``KERNELS`` and ``KERNEL_ARGS``
    and ``REVOLUTE``, for the JAX and CasADi modules alike; return the names of *extra*."""
    names = _programs_used(programs)
    for name in names:
        lines.append(kernel_source(programs[name], lang, f"_{name}", "_stack", zero_out=zero_out, fence=fence))
        lines += ["", ""]
    extra = extra or {}
    xnames = _programs_used(extra)
    for name in xnames:
        lines.append(kernel_source(extra[name], lang, f"_x_{name}", "_stack", zero_out=zero_out, fence=fence))
        lines += ["", ""]
    lines.append("KERNELS = {" + ", ".join([f"'{k}': _{k}" for k in names] + [f"'x_{k}': _x_{k}" for k in xnames]) + "}")
    lines.append("KERNEL_ARGS = {" + ", ".join([f"'{k}': {kernel_args(programs[k])!r}" for k in names]
                                               + [f"'x_{k}': {kernel_args(extra[k])!r}" for k in xnames]) + "}")
    lines.append(f"REVOLUTE = ({''.join(('True' if r else 'False') + ', ' for r in revolute)})")
    return xnames


def _programs_used(programs: dict) -> list[str]:
    """Kernel names in a stable order: the known ones first."""
    known = [k for k in ("kin", "g", "M", "gk", "C", "tau", "friction") if k in programs]
    return known + sorted(k for k in programs if k not in known)


def jax_source(programs: dict[str, Program], *, n: int, m: int, robot_name: str, version: str,
               param_names: tuple[str, ...] = (), params=None, has_friction: bool = False,
               header: list[str] | None = None, extra: dict | None = None, revolute=()) -> str:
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
    xnames = kernel_table(lines, programs, extra, revolute, JAX, zero_out="_jnp.zeros(0)", fence="_fence")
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
        if j >= last:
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


class JaxModel:
    r"""M, C, g, τ, q̈, Ṁ, ∂M/∂q as JAX functions (from ``krondyn.compile(robot, backend="jax")``).

    Every method takes one state, shape (n,), or a batch, shape (N, n)
    (mapped with ``jax.vmap``), and the keyword ``params`` (the runtime
    parameters named in :attr:`free`, shape (m,), default :attr:`params`),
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
        self.robot = robot
        self.robot_name = robot.name
        self.free = tuple(free)
        self.n = module.N
        self._defaults = np.array(params, dtype=float).reshape(-1)
        self.has_friction = bool(has_friction)
        self.info = dict(info)
        self.kernels = dict(module.KERNELS)

    @property
    def params(self):
        import numpy as np
        return np.array(self._defaults)

    def with_params(self, params) -> "JaxModel":
        """The same functions with other default parameter values."""
        import numpy as np
        values = np.asarray(params, dtype=float).reshape(-1)
        if values.shape != (len(self.free),):
            raise StateError(f"params: expected {len(self.free)} values ({', '.join(self.free)})")
        return JaxModel(self.module, robot=self.robot, free=self.free, params=values,
                        has_friction=self.has_friction, info=self.info)

    def __repr__(self):
        free = f", free={len(self.free)}" if self.free else ""
        return f"<JaxModel {self.robot_name!r} n={self.n}{free}>"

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
        """Inertia matrix M(q), eq. (28); shape (n, n) or (N, n, n)."""
        return self._call("M", ("q",), (q,), params)

    def C(self, q, qd, *, params=None):
        """Coriolis/centrifugal matrix C(q, q̇), eq. (52); shape (n, n) or (N, n, n)."""
        return self._call("C", ("q", "qd"), (q, qd), params)

    def g(self, q, *, params=None):
        """Gravity vector g(q), eq. (45); shape (n,) or (N, n)."""
        return self._call("g", ("q",), (q,), params)

    def MCg(self, q, qd, *, params=None):
        """(M, C, g) from one call."""
        return self._call("MCg", ("q", "qd"), (q, qd), params)

    def tau(self, q, qd, qdd, *, params=None):
        """Inverse dynamics τ = M q̈ + C q̇ + g (+ friction); shape (n,) or (N, n)."""
        return self._call("tau", ("q", "qd", "qdd"), (q, qd, qdd), params)

    def qdd(self, q, qd, tau, *, params=None):
        """Forward dynamics by a Cholesky solve (``jax.scipy.linalg.cho_solve``); shape (n,) or (N, n)."""
        return self._call("qdd", ("q", "qd", "tau"), (q, qd, tau), params)

    def Mdot(self, q, qd, *, params=None):
        """Ṁ = C + Cᵀ (eq. 55); shape (n, n) or (N, n, n)."""
        return self._call("Mdot", ("q", "qd"), (q, qd), params)

    def dM_dq(self, q, *, params=None):
        """∂M/∂q in the layout of Definition 2; shape (n, n²) or (N, n, n²)."""
        return self._call("dM_dq", ("q",), (q,), params)

    def friction(self, qd, *, params=None):
        """Joint friction G²B q̇ + |G|Tc± (+ the sigmoid, :class:`krondyn.robot.Actuator`); shape (n,) or (N, n)."""
        return self._call("friction", ("qd",), (qd,), params)

    # ---- task space and derivatives (as the NumericModel's methods of the same names)
    def _link(self, fn, link, default):
        n = self.n
        if link is None:
            return default
        if isinstance(link, str):
            if link == "tool":
                return n + 1
            raise StateError(f"{fn}: link: no frame {python_text(link[:60])!r}: expected an integer 1..{n} or 'tool'")
        if isinstance(link, (bool, float)) or not hasattr(link, "__index__"):
            raise StateError(f"{fn}: link: expected an integer 1..{n} or 'tool'")
        v = link.__index__()
        if not 1 <= v <= n:
            raise StateError(f"{fn}: link: {v} is out of range: expected 1..{n} or 'tool'")
        return v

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
        """Frames T_0_i (eq. 15): (n, 4, 4) for link=None, (4, 4) for one link or "tool"; batches add a leading N."""
        return self._task("fk", ("q",), (q,), params, link=self._link("fk", link, 0))

    def jacobian(self, q, link="tool", *, params=None):
        """Geometric Jacobian (eq. 23–24) of a frame's origin, rows [linear; angular] in the base frame; (6, n)."""
        return self._task("jacobian", ("q",), (q,), params, link=self._link("jacobian", link, self.n + 1))

    def jacobian_dot_qd(self, q, qd, link="tool", *, params=None):
        """J̇ q̇ of a frame's origin (rows as :meth:`jacobian`); (6,)."""
        return self._task("jacobian_dot_qd", ("q", "qd"), (q, qd), params,
                          link=self._link("jacobian_dot_qd", link, self.n + 1))

    def tau_derivatives(self, q, qd, qdd, *, params=None):
        """(∂τ/∂q, ∂τ/∂q̇), each (n, n), from the generated derivative program."""
        return self._task("tau_derivatives", ("q", "qd", "qdd"), (q, qd, qdd), params)

    def qdd_derivatives(self, q, qd, tau, *, params=None):
        """(∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ = M⁻¹), each (n, n), by Cholesky solves."""
        return self._task("qdd_derivatives", ("q", "qd", "tau"), (q, qd, tau), params)


def revolute_flags(robot) -> tuple[bool, ...]:
    """Per joint, whether it is revolute."""
    from ..robot import JointType
    return tuple(link.joint is JointType.REVOLUTE for link in robot.links)


def _doc_programs():
    """Programs of the planar 2R arm (for the doctests)."""
    import krondyn
    from .prepare import prepare
    from .spatial import spatial_programs
    prepared = prepare(krondyn.load("planar2r"), None, options="doc")
    return spatial_programs(prepared.robot, prepared.free)


def export_files(programs, n, m, ident, header, has_friction, *, prepared, version) -> dict:
    """``krondyn export --lang jax``: ``<ident>_jax.py``, the module with the
    robot's parameter values as the default ``p`` (``PARAMS``)."""
    from .extras import extra_programs
    text = jax_source(programs, n=n, m=m, robot_name=ident, version=version, param_names=prepared.free,
                      params=prepared.defaults, has_friction=has_friction, header=header,
                      extra=extra_programs(prepared), revolute=revolute_flags(prepared.robot))
    return {f"{ident}_jax.py": text}
