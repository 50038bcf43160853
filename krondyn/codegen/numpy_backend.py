"""The NumPy backend: the kernels as a generated Python module.

The module (a real ``.py`` file in the cache directory, imported with
importlib — no ``exec`` of strings) holds two versions of every kernel:

* ``<kernel>_1(…)`` on Python floats with :mod:`math` (one state: far faster
  than NumPy on arrays of one element);
* ``<kernel>_N(…)`` on NumPy arrays, vectorised over the batch: each input is
  an array of shape (size, N) — one row per quantity — and each output too.

Both are printed from the same CSE'd :class:`~krondyn.codegen.program.Program`.
:class:`NumpyKernel` gives them the interface of the compiled ``Kernel``
(shapes, checks, parameters, friction, the Cholesky solve of forward dynamics).
"""
from __future__ import annotations

import numpy as np

from ..errors import StateError
from .escape import python_string, python_text
from .front import check_params, check_states, frame_index
from .limits import check_source_size
from .printers import NUMPY, PYTHON_SCALAR, to_source
from .program import PART_KERNELS, Program, kernel_args, upper_index, used_symbols, vector_symbols
from .pysource import support_literal

__all__ = ["generate_module", "NumpyKernel", "NumpyExtraKernel"]

#: states per vectorised call (bounds the memory of the temporaries: ~ CHUNK × 8 B each)
CHUNK = 4096


def _spell_scalar(prog: Program):
    syms = prog.symbols

    def sym(s):
        arr, i = syms[s]
        return f"{arr}{i}" if arr != "t" else f"t{i}"
    return sym


def _unpack(prog: Program, arr: str, size: int, used: set) -> str | None:
    """``q0, q1, ... = q`` (or single items) for the entries the program reads."""
    idx = sorted({i for s, (a, i) in prog.symbols.items() if a == arr and s in used})
    if not idx:
        return None
    if len(idx) == size:
        targets = ", ".join(f"{arr}{i}" for i in range(size))
        return f"    {targets}, = {arr}" if size == 1 else f"    {targets} = {arr}"
    return "\n".join(f"    {arr}{i} = {arr}[{i}]" for i in idx)


def _emit(prog: Program, sizes: dict, vector: bool) -> str:
    args = kernel_args(prog)
    name = f"{prog.name}_{'N' if vector else '1'}"
    if not vector:
        from .emit import scalar_kernel
        return scalar_kernel(prog, name, args, "python", sizes=sizes)
    sym = _spell_scalar(prog)
    lines = [f"def {name}({', '.join(args)}):"]
    used = used_symbols(prog)
    for a in args:
        u = _unpack(prog, a, sizes[a], used)
        if u:
            lines.append(u)
    vsyms = vector_symbols(prog)
    first = next((a for a in args if a != "p"), None)
    lines.append(f"    _out = _np.empty(({len(prog.outputs)}, {first}.shape[1]))" if first else
                 f"    _out = _np.empty(({len(prog.outputs)}, 1))")
    for s, e in prog.temps:
        lang = NUMPY if e.free_symbols & vsyms else PYTHON_SCALAR
        lines.append(f"    {sym(s)} = {to_source(e, lang, sym)}")
    for j, e in enumerate(prog.outputs):
        lang = NUMPY if e.free_symbols & vsyms else PYTHON_SCALAR
        lines.append(f"    _out[{j}] = {to_source(e, lang, sym)}")
    lines.append("    return _out")
    return "\n".join(lines)


def generate_module(programs: dict[str, Program], *, n: int, m: int, robot_name: str, version: str,
                    param_names: tuple[str, ...], part: str = "main", revolute: tuple[bool, ...] = (),
                    support=()) -> str:
    """The Python source of the NumPy backend's module (*part* as for
    :func:`krondyn.codegen.c_backend.generate_sources`).

    The robot's name and the parameter names reach the source only through
    :func:`krondyn.codegen.escape.python_text`.
    """
    nk = dict(programs["kin"].groups)["k"]
    sizes = {"q": n, "qd": n, "qdd": n, "p": m, "k": nk}
    head = [
        f'"""krondyn {python_text(version)}: NumPy kernels for "{python_text(robot_name)}" (n = {n}); '
        'generated, do not edit."""',
        "import numpy as _np",
        "from math import sin as _sin, cos as _cos, tan as _tan, sqrt as _sqrt, exp as _exp, log as _log",
        "",
        f"N = {n}",
        f"NP = {m}",
        f"NK = {nk}",
        f"PARAM_NAMES = ({''.join(python_string(s) + ', ' for s in param_names)})",
        f"REVOLUTE = ({''.join(('True' if r else 'False') + ', ' for r in revolute)})",
        f"SUPPORT = {support_literal(support, len(revolute))}",
        "",
    ]
    body = []
    # the NumPy extra module uses the one-program form of dtau
    kernels = PART_KERNELS[part] if part == "main" else ("kin", "M", "tau", "friction", "fk", "fkd", "dtau")
    for kernel in kernels:
        body.append(_emit(programs[kernel], sizes, vector=False))
        if kernel != "friction":
            body.append(_emit(programs[kernel], sizes, vector=True))
    text = "\n".join(head) + "\n\n" + "\n\n\n".join(body) + "\n"
    check_source_size(len(text), "Python")
    return text


def _float_array(x):
    return np.asarray(x, dtype=float)


class NumpyKernel:
    """The NumPy backend with the interface of the compiled ``Kernel``.

    Parameters
    ----------
    module : module
        From :func:`krondyn.codegen.backend.load_module`.
    params : array_like, shape (m,)
        Default values of the runtime parameters (NaN: none).
    """

    def __init__(self, module, params=()):
        self._m = module
        self.n = module.N
        self._np = module.NP
        self._names = module.PARAM_NAMES
        p = np.asarray(params, dtype=float).reshape(-1)
        if p.shape != (self._np,):
            raise StateError(f"params: expected {self._np} values")
        self._p = p.copy()
        self._fr = self._friction_constants(self._p)
        up = upper_index(self.n)
        n = self.n
        self._sym_idx = np.empty(n * n, dtype=np.intp)
        for u, (i, j) in enumerate(up):
            self._sym_idx[i * n + j] = u
            self._sym_idx[j * n + i] = u

    @property
    def params(self):
        return self._p.copy()

    # ---- argument handling (the front's checks, the C module's messages)
    def _states(self, fn, names, values):
        return check_states(fn, names, values, self.n, asarray=_float_array)

    def _params(self, fn, params):
        if params is None and not np.isnan(self._p).any():
            return self._p, self._fr
        p = check_params(fn, params, self._p, self._names, asarray=_float_array)
        return p, self._friction_constants(p)

    def _friction_constants(self, p):
        return np.asarray(self._m.friction_1(list(p)), dtype=float).reshape(6, self.n)

    @staticmethod
    def _friction(fr, qd):
        """G²B q̇ + |G|Tc± + φ1/2 (tanh(φ2 (q̇ + φ3)/2) − tanh(φ2 φ3/2)) (the sigmoid of Gaz et al.
        in a form that cannot overflow); rows of *fr* as ``spatial.FRICTION_ROWS``."""
        coul = np.where(qd > 0, fr[1], np.where(qd < 0, fr[2], 0.0))
        out = fr[0] * qd + coul
        if fr[3].any():
            a = 0.5 * fr[4]
            out = out + 0.5 * fr[3] * (np.tanh(a * (qd + fr[5])) - np.tanh(a * fr[5]))
        return out

    @staticmethod
    def _friction_dqd(fr, qd):
        """∂τ_f,i/∂q̇_i: G²B + φ1 φ2/4 (1 − tanh²(φ2 (q̇ + φ3)/2)) (the Coulomb term's is 0)."""
        out = np.broadcast_to(fr[0], qd.shape)
        if fr[3].any():
            t = np.tanh(0.5 * fr[4] * (qd + fr[5]))
            out = out + 0.25 * fr[3] * (fr[4] * ((1.0 - t) * (1.0 + t)))
        return out

    # ---- evaluation helpers: single state (lists of floats) / batch ((size, N) arrays)
    def _kin1(self, q, p):
        return self._m.kin_1(q.tolist(), p)

    def _kinN(self, q, p):
        return self._m.kin_N(np.ascontiguousarray(q.T), p)

    def _full(self, mu):
        n = self.n
        mu = np.asarray(mu)
        if mu.ndim == 1:
            return mu[self._sym_idx].reshape(n, n)
        return mu[self._sym_idx].T.reshape(-1, n, n)

    @staticmethod
    def _batched(f, *arrays):
        """f over chunks of CHUNK states (the vectorised kernels hold every
        temporary as an array of the chunk's length: chunks bound the memory)."""
        N = arrays[0].shape[0]
        if N <= CHUNK:
            return f(*arrays)
        parts = [f(*(a[i:i + CHUNK] for a in arrays)) for i in range(0, N, CHUNK)]
        if isinstance(parts[0], tuple):
            return tuple(np.concatenate(col) for col in zip(*parts))
        return np.concatenate(parts)

    @staticmethod
    def _T(x):
        return np.ascontiguousarray(x.T)

    # ---- the methods
    def M(self, q, *, params=None):
        (q,) = self._states("M", ("q",), (q,))
        p, _ = self._params("M", params)
        pl = list(p)
        if q.ndim == 1:
            return self._full(self._m.M_1(self._kin1(q, pl), pl))
        return self._batched(lambda Q: self._full(self._m.M_N(self._kinN(Q, pl), pl)), q)

    def g(self, q, *, params=None):
        (q,) = self._states("g", ("q",), (q,))
        p, _ = self._params("g", params)
        pl = list(p)
        if q.ndim == 1:
            return np.asarray(self._m.g_1(q.tolist(), pl), dtype=float)
        return self._batched(lambda Q: self._T(self._m.g_N(self._T(Q), pl)), q)

    def C(self, q, qd, *, params=None):
        q, qd = self._states("C", ("q", "qd"), (q, qd))
        p, _ = self._params("C", params)
        pl, n = list(p), self.n
        if q.ndim == 1:
            return np.asarray(self._m.C_1(self._kin1(q, pl), qd.tolist(), pl), dtype=float).reshape(n, n)
        return self._batched(lambda Q, QD: self._T(self._m.C_N(self._kinN(Q, pl), self._T(QD), pl)).reshape(-1, n, n),
                             q, qd)

    def MCg(self, q, qd, *, params=None):
        q, qd = self._states("MCg", ("q", "qd"), (q, qd))
        p, _ = self._params("MCg", params)
        pl, n = list(p), self.n
        if q.ndim == 1:
            k = self._kin1(q, pl)
            return (self._full(self._m.M_1(k, pl)),
                    np.asarray(self._m.C_1(k, qd.tolist(), pl), dtype=float).reshape(n, n),
                    np.asarray(self._m.gk_1(k, pl), dtype=float))

        def f(Q, QD):
            k = self._kinN(Q, pl)
            C = self._T(self._m.C_N(k, self._T(QD), pl)).reshape(-1, n, n)
            return self._full(self._m.M_N(k, pl)), C, self._T(self._m.gk_N(k, pl))
        return self._batched(f, q, qd)

    def _tau(self, q, qd, qdd, p, fr):
        pl = list(p)
        if q.ndim == 1:
            t = np.asarray(self._m.tau_1(self._kin1(q, pl), qd.tolist(), qdd.tolist(), pl), dtype=float)
        else:
            t = self._batched(lambda Q, QD, QDD: self._T(self._m.tau_N(self._kinN(Q, pl), self._T(QD), self._T(QDD), pl)),
                              q, qd, qdd)
        if fr.any():
            t = t + self._friction(fr, qd)
        return t

    def tau(self, q, qd, qdd, *, params=None):
        q, qd, qdd = self._states("tau", ("q", "qd", "qdd"), (q, qd, qdd))
        p, fr = self._params("tau", params)
        return self._tau(q, qd, qdd, p, fr)

    def qdd(self, q, qd, tau, *, params=None):
        q, qd, tau = self._states("qdd", ("q", "qd", "tau"), (q, qd, tau))
        p, fr = self._params("qdd", params)
        M = self.M(q, params=p)
        b = tau - self._tau(q, qd, np.zeros_like(q), p, fr)
        try:
            L = np.linalg.cholesky(M)
        except np.linalg.LinAlgError:
            raise StateError("qdd: q: M(q) is not positive definite") from None
        return _cho_solve(L, b)

    def Mdot(self, q, qd, *, params=None):
        C = self.C(q, qd, params=params)
        return C + np.swapaxes(C, -1, -2)

    def dM_dq(self, q, *, params=None):
        (q,) = self._states("dM_dq", ("q",), (q,))
        n = self.n
        single = q.ndim == 1
        Q = q[None, :] if single else q
        out = np.empty((Q.shape[0], n, n, n))        # [state, a, b, k]
        for c in range(n):
            e = np.zeros_like(Q)
            e[:, c] = 1.0
            C = self.C(Q, e, params=params)
            out[..., c] = C + np.swapaxes(C, -1, -2)
        out = out.reshape(Q.shape[0], n, n * n)
        return out[0] if single else out

    def friction(self, qd, *, params=None):
        (qd,) = self._states("friction", ("qd",), (qd,))
        _, fr = self._params("friction", params)
        return self._friction(fr, qd)


def _cho_solve(L, b):
    """Solve L Lᵀ x = b by forward and back substitution (vectorised over a
    batch: L (N, n, n), b (N, n); or one system)."""
    single = b.ndim == 1
    if single:
        L, b = L[None], b[None]
    n = b.shape[-1]
    y = np.empty_like(b)
    for i in range(n):
        y[:, i] = (b[:, i] - np.einsum("ij,ij->i", L[:, i, :i], y[:, :i])) / L[:, i, i]
    x = np.empty_like(b)
    for i in reversed(range(n)):
        x[:, i] = (y[:, i] - np.einsum("ij,ij->i", L[:, i + 1:, i], x[:, i + 1:])) / L[:, i, i]
    return x[0] if single else x


class NumpyExtraKernel(NumpyKernel):
    """The task-space and derivative methods of the NumPy backend (the module
    of :func:`generate_module` with ``part="extra"``), with the interface of
    the compiled extra module. One state is evaluated as a batch of one, so
    that a batch gives exactly the single-state results."""

    def __init__(self, module, params=()):
        super().__init__(module, params)
        self._rev = np.array(module.REVOLUTE, dtype=bool)
        self._support = module.SUPPORT
        self._nf = len(module.SUPPORT)         # frames of fk: the links, the tool, the named frames

    def _link(self, fn, link, default):
        return frame_index(fn, link, default, self.n, self._nf)

    def _run(self, kernel, pl, *states):
        """The kernel over a batch: states (N, n) each → (N, size)."""
        f = getattr(self._m, f"{kernel}_N")
        return self._batched(lambda *S: self._T(f(*[self._T(x) for x in S], pl)), *states)

    @staticmethod
    def _batch(x):
        return x[None, :] if x.ndim == 1 else x

    def _jac(self, buf, link):
        """(N, 6, n) Jacobians of frame *link* from fk buffers (N, size)."""
        n, N = self.n, buf.shape[0]
        base = 12 * self._nf
        z = buf[:, base:base + 3 * n].reshape(N, n, 3)
        o = buf[:, base + 3 * n:base + 6 * n].reshape(N, n, 3)
        p = buf[:, 12 * (link - 1) + 9:12 * (link - 1) + 12]
        last = min(link, n)
        J = np.zeros((N, 6, n))
        for j in range(last):
            if not self._support[link - 1][j]:
                continue
            if self._rev[j]:
                J[:, :3, j] = np.cross(z[:, j], p - o[:, j])
                J[:, 3:, j] = z[:, j]
            else:
                J[:, :3, j] = z[:, j]
        return J, p, z, o, last

    def fk(self, q, link=None, *, params=None):
        (q,) = self._states("fk", ("q",), (q,))
        which = self._link("fk", link, 0)
        p, _ = self._params("fk", params)
        buf = self._run("fk", list(p), self._batch(q))
        N, n = buf.shape[0], self.n
        frames = range(n) if which == 0 else (which - 1,)
        T = np.zeros((N, len(frames), 4, 4))
        for k, i in enumerate(frames):
            T[:, k, :3, :3] = buf[:, 12 * i:12 * i + 9].reshape(N, 3, 3)
            T[:, k, :3, 3] = buf[:, 12 * i + 9:12 * i + 12]
        T[:, :, 3, 3] = 1.0
        if which != 0:
            T = T[:, 0]
        return T[0] if q.ndim == 1 else T

    def jacobian(self, q, link="tool", *, params=None):
        (q,) = self._states("jacobian", ("q",), (q,))
        which = self._link("jacobian", link, self.n + 1)
        p, _ = self._params("jacobian", params)
        J = self._jac(self._run("fk", list(p), self._batch(q)), which)[0]
        return J[0] if q.ndim == 1 else J

    def jacobian_all(self, q, *, params=None):
        """The Jacobians (frames, 6, n) of the link frames, the tool and the named frames from one
        kinematic pass."""
        (q,) = self._states("jacobians", ("q",), (q,))
        p, _ = self._params("jacobians", params)
        buf = self._run("fk", list(p), self._batch(q))
        J = np.stack([self._jac(buf, f)[0] for f in range(1, self._nf + 1)], axis=1)
        return J[0] if q.ndim == 1 else J

    def jacobian_dot_qd(self, q, qd, link="tool", *, params=None):
        q, qd = self._states("jacobian_dot_qd", ("q", "qd"), (q, qd))
        which = self._link("jacobian_dot_qd", link, self.n + 1)
        p, _ = self._params("jacobian_dot_qd", params)
        Q, QD = self._batch(q), self._batch(qd)
        buf = self._run("fkd", list(p), Q, QD)
        n, N = self.n, buf.shape[0]
        J, pos, z, o, last = self._jac(buf, which)
        base = 12 * self._nf + 6 * n
        zd = buf[:, base:base + 3 * n].reshape(N, n, 3)
        od = buf[:, base + 3 * n:base + 6 * n].reshape(N, n, 3)
        pd = np.einsum("Nak,Nk->Na", J[:, :3], QD)
        out = np.zeros((N, 6))
        for k in range(last):
            if not self._support[which - 1][k]:
                continue
            w = QD[:, k:k + 1]
            if self._rev[k]:
                out[:, :3] += (np.cross(zd[:, k], pos - o[:, k]) + np.cross(z[:, k], pd - od[:, k])) * w
                out[:, 3:] += zd[:, k] * w
            else:
                out[:, :3] += zd[:, k] * w
        return out[0] if q.ndim == 1 else out

    def _dtau(self, Q, QD, QDD, p, fr):
        n = self.n
        pl = list(p)
        f = self._m.dtau_N
        d = self._batched(lambda A, B, C: self._T(f(self._kinN(A, pl), self._T(B), self._T(C), pl)), Q, QD, QDD)
        dq = d[:, :n * n].reshape(-1, n, n)
        dqd = d[:, n * n:].reshape(-1, n, n).copy()
        if fr.any():
            dqd[:, np.arange(n), np.arange(n)] += self._friction_dqd(fr, QD)
        return dq, dqd

    def tau_derivatives(self, q, qd, qdd, *, params=None):
        q, qd, qdd = self._states("tau_derivatives", ("q", "qd", "qdd"), (q, qd, qdd))
        p, fr = self._params("tau_derivatives", params)
        dq, dqd = self._dtau(self._batch(q), self._batch(qd), self._batch(qdd), p, fr)
        return (dq[0], dqd[0]) if q.ndim == 1 else (dq, dqd)

    def qdd_derivatives(self, q, qd, tau, *, params=None):
        q, qd, tau = self._states("qdd_derivatives", ("q", "qd", "tau"), (q, qd, tau))
        p, fr = self._params("qdd_derivatives", params)
        Q, QD, TAU = self._batch(q), self._batch(qd), self._batch(tau)
        n, pl = self.n, list(p)
        k = self._run("kin", pl, Q)
        M = self._full(self._m.M_N(self._T(k), pl))
        bias = self._T(self._m.tau_N(self._T(k), self._T(QD), np.zeros((n, QD.shape[0])), pl))
        if fr.any():
            bias = bias + self._friction(fr, QD)
        try:
            L = np.linalg.cholesky(M)
        except np.linalg.LinAlgError:
            raise StateError("qdd_derivatives: q: M(q) is not positive definite") from None
        qdd = _cho_solve(L, TAU - bias)
        dq, dqd = self._dtau(Q, QD, qdd, p, fr)
        out = [np.empty_like(dq) for _ in range(3)]
        eye = np.eye(n)
        for c in range(n):
            out[0][:, :, c] = _cho_solve(L, -dq[:, :, c])
            out[1][:, :, c] = _cho_solve(L, -dqd[:, :, c])
            out[2][:, :, c] = _cho_solve(L, np.broadcast_to(eye[c], TAU.shape).copy())
        return tuple(o[0] for o in out) if q.ndim == 1 else tuple(out)

