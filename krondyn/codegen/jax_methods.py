r"""The JAX model's methods, assembled from its generated kernels — real Python, written once.

:class:`JaxMethods` takes a module of generated kernels (``_kin``, ``_M``, ``_C``, ``_g``,
``_gk``, ``_tau``, ``_friction`` and, with the task-space programs, ``_x_fk``, ``_x_fkd``,
``_x_kin``, ``_x_M``, ``_x_tau``, ``_x_dtau``, ``_x_friction``; the constants ``N``, ``NP``,
``PARAMS``, ``PARAM_NAMES``, ``HAS_FRICTION``, ``_SYM``, ``REVOLUTE``) and composes them into M,
C, g, MCg, τ, q̈ (Cholesky), Ṁ = C + Cᵀ (eq. 55), ∂M/∂q (Definition 2), friction, fk,
Jacobians, J̇ q̇ and the derivatives of τ and q̈, for one state (arrays of shape (n,)), in pure
``jax.numpy`` (so they trace: ``jit``, ``vmap``, ``grad``).

:class:`~krondyn.codegen.jax_backend.JaxModel` binds it to the cached kernel module; the
standalone export (``krondyn export --lang jax``) prints this class's source into the module
it writes (:func:`krondyn.codegen.pysource.class_source`) and binds it there, so that the
export needs nothing but JAX.
"""
import jax as _jax
import jax.numpy as _jnp
import jax.scipy.linalg as _jsl


class JaxMethods:
    """The methods of one JAX kernel module *k* (see the module's documentation)."""

    def __init__(self, k):
        self.k = k
        self.n = k.N

    def _p(self, p):
        k = self.k
        if p is None:
            p = k.PARAMS
        if p is None:
            if k.NP:
                raise ValueError("p: this model has runtime parameters " + ", ".join(k.PARAM_NAMES) + ": pass p")
            return _jnp.zeros(0)
        return _jnp.asarray(p)

    def _sym(self, mu):
        n = self.n
        return mu[_jnp.asarray(self.k._SYM)].reshape(n, n)

    def M(self, q, p=None):
        """Inertia matrix M(q) (eq. 28), shape (N, N)."""
        p = self._p(p)
        return self._sym(self.k._M(self.k._kin(q, p), p))

    def C(self, q, qd, p=None):
        """Coriolis matrix C(q, qd) (eq. 52), shape (N, N)."""
        p = self._p(p)
        return self.k._C(self.k._kin(q, p), qd, p).reshape(self.n, self.n)

    def g(self, q, p=None):
        """Gravity vector g(q) (eq. 45), shape (N,)."""
        return self.k._g(q, self._p(p))

    def MCg(self, q, qd, p=None):
        """(M, C, g) sharing the kinematic stage."""
        k, p = self.k, self._p(p)
        kin = k._kin(q, p)
        return self._sym(k._M(kin, p)), k._C(kin, qd, p).reshape(self.n, self.n), k._gk(kin, p)

    def friction(self, qd, p=None):
        """Joint friction G^2 B qd + |G| Tc+- (0 at rest) + phi1/2 (tanh(phi2 (qd + phi3)/2) - tanh(phi2 phi3/2))
        (the sigmoid phi1/(1 + exp(-phi2 (qd + phi3))) - phi1/(1 + exp(-phi2 phi3)), without overflow), shape (N,)."""
        fr = self.k._friction(self._p(p)).reshape(6, self.n)
        a = 0.5 * fr[4]
        return (fr[0] * qd + _jnp.where(qd > 0, fr[1], _jnp.where(qd < 0, fr[2], 0.0))
                + 0.5 * fr[3] * (_jnp.tanh(a * (qd + fr[5])) - _jnp.tanh(a * fr[5])))

    @staticmethod
    def _friction_dqd(fr, qd):
        """d friction_i / d qd_i from the constants fr (6, N): G^2 B + phi1 phi2/4 (1 - tanh^2(phi2 (qd + phi3)/2))."""
        t = _jnp.tanh(0.5 * fr[4] * (qd + fr[5]))
        return fr[0] + 0.25 * fr[3] * (fr[4] * ((1.0 - t) * (1.0 + t)))

    def tau(self, q, qd, qdd, p=None):
        """Inverse dynamics M qdd + C qd + g (+ friction), shape (N,)."""
        p = self._p(p)
        t = self.k._tau(self.k._kin(q, p), qd, qdd, p)
        if self.k.HAS_FRICTION:
            t = t + self.friction(qd, p)
        return t

    def qdd(self, q, qd, tau_, p=None):
        """Forward dynamics: M qdd = tau - C qd - g - friction, by a Cholesky solve."""
        k, p = self.k, self._p(p)
        kin = k._kin(q, p)
        b = tau_ - k._tau(kin, qd, _jnp.zeros_like(qd), p)
        if k.HAS_FRICTION:
            b = b - self.friction(qd, p)
        return _jsl.cho_solve(_jsl.cho_factor(self._sym(k._M(kin, p)), lower=True), b)

    def Mdot(self, q, qd, p=None):
        """Mdot = C + C^T (eq. 55), shape (N, N)."""
        c = self.C(q, qd, p)
        return c + c.T

    def dM_dq(self, q, p=None):
        """dM/dq in the layout of Definition 2: column j N + k holds dM[:, j]/dq_k; shape (N, N*N)."""
        k, p, n = self.k, self._p(p), self.n
        kin = k._kin(q, p)
        cs = _jax.vmap(lambda e: k._C(kin, e, p).reshape(n, n))(_jnp.eye(n, dtype=_jnp.result_type(q, float)))
        d = cs + _jnp.swapaxes(cs, 1, 2)
        return _jnp.transpose(d, (1, 2, 0)).reshape(n, n * n)

    # ---- task space and derivatives (the kernels _x_*)
    def _frames(self, buf):
        """Rotations (F, 3, 3) and origins (F, 3) of the F frames: the links 1..N, the tool, the named frames."""
        nf = len(self.k.SUPPORT)
        t = buf[:12 * nf].reshape(nf, 12)
        return t[:, :9].reshape(nf, 3, 3), t[:, 9:]

    def fk(self, q, link=0, p=None):
        """T_0_i (eq. 15): link=0 every link frame (N, 4, 4); 1..N that link's; N + 1 the tool frame, N + 2 ... the named frames (4, 4)."""
        n, nf = self.n, len(self.k.SUPPORT)
        R, o = self._frames(self.k._x_fk(q, self._p(p)))
        T = _jnp.concatenate([_jnp.concatenate([R, o[:, :, None]], axis=2),
                              _jnp.broadcast_to(_jnp.asarray([0.0, 0.0, 0.0, 1.0], dtype=R.dtype), (nf, 1, 4))],
                             axis=1)
        return T[:n] if link == 0 else T[link - 1]

    def _jac(self, buf, link):
        n, rev = self.n, self.k.REVOLUTE
        base = 12 * len(self.k.SUPPORT)
        z = buf[base:base + 3 * n].reshape(n, 3)
        o = buf[base + 3 * n:base + 6 * n].reshape(n, 3)
        pos = buf[12 * (link - 1) + 9:12 * (link - 1) + 12]
        last = min(link, n)
        zero = _jnp.zeros(3, dtype=buf.dtype)
        cols = []
        for j in range(n):
            if not self.k.SUPPORT[link - 1][j]:
                cols.append(_jnp.zeros(6, dtype=buf.dtype))
            elif rev[j]:
                cols.append(_jnp.concatenate([_jnp.cross(z[j], pos - o[j]), z[j]]))
            else:
                cols.append(_jnp.concatenate([z[j], zero]))
        return _jnp.stack(cols, axis=1), pos, z, o, last

    def jacobian(self, q, link=None, p=None):
        """Geometric Jacobian (eq. 23-24) of frame *link* (1..N, N + 1 the tool, the default), rows [linear; angular], (6, N)."""
        link = self.n + 1 if link is None else link
        return self._jac(self.k._x_fk(q, self._p(p)), link)[0]

    def jacobian_dot_qd(self, q, qd, link=None, p=None):
        """Jdot qd of frame *link* (default the tool): its origin's classical acceleration at qdd = 0, (6,)."""
        n, rev = self.n, self.k.REVOLUTE
        link = n + 1 if link is None else link
        buf = self.k._x_fkd(q, qd, self._p(p))
        J, pos, z, o, last = self._jac(buf, link)
        base = 12 * len(self.k.SUPPORT) + 6 * n
        zd = buf[base:base + 3 * n].reshape(n, 3)
        od = buf[base + 3 * n:base + 6 * n].reshape(n, 3)
        pd = J[:3] @ qd
        out = _jnp.zeros(6, dtype=buf.dtype)
        for k in range(last):
            if not self.k.SUPPORT[link - 1][k]:
                continue
            if rev[k]:
                lin = _jnp.cross(zd[k], pos - o[k]) + _jnp.cross(z[k], pd - od[k])
                out = out + _jnp.concatenate([lin, zd[k]]) * qd[k]
            else:
                out = out + _jnp.concatenate([zd[k], _jnp.zeros(3, dtype=buf.dtype)]) * qd[k]
        return out

    def tau_derivatives(self, q, qd, qdd, p=None):
        """(dtau/dq, dtau/dqd), each (N, N), from the generated forward-mode program (the friction's derivative on the diagonal)."""
        k, p, n = self.k, self._p(p), self.n
        d = k._x_dtau(k._x_kin(q, p), qd, qdd, p)
        dq, dqd = d[:n * n].reshape(n, n), d[n * n:].reshape(n, n)
        if k.HAS_FRICTION:
            dqd = dqd + _jnp.diag(self._friction_dqd(k._x_friction(p).reshape(6, n), qd))
        return dq, dqd

    def qdd_derivatives(self, q, qd, tau_, p=None):
        """(dqdd/dq, dqdd/dqd, dqdd/dtau = M^-1), each (N, N), by solves with the Cholesky factor of M."""
        k, p = self.k, self._p(p)
        kin = k._x_kin(q, p)
        c = _jsl.cho_factor(self._sym(k._x_M(kin, p)), lower=True)
        b = k._x_tau(kin, qd, _jnp.zeros_like(qd), p)
        if k.HAS_FRICTION:
            b = b + self.friction(qd, p)
        a = _jsl.cho_solve(c, tau_ - b)
        dq, dqd = self.tau_derivatives(q, qd, a, p)
        return _jsl.cho_solve(c, -dq), _jsl.cho_solve(c, -dqd), _jsl.cho_solve(c, _jnp.eye(self.n, dtype=a.dtype))
