r"""The CasADi model's functions, assembled from its generated kernels — real Python, written once.

:class:`CasadiMethods` takes a module of generated kernels over CasADi symbols (``_kin``,
``_M``, ``_C``, ``_gk``, ``_tau``, ``_friction`` and, with the task-space programs, ``_x_fk``,
``_x_fkd``, ``_x_kin``, ``_x_M``, ``_x_tau``, ``_x_dtau``, ``_x_friction``; the constants ``N``,
``NP``, ``HAS_FRICTION``, ``HAS_TASK``, ``_UPPER``, ``REVOLUTE``) and builds from them the
``casadi.Function`` objects M, C, g, MCg, bias, M_bias, τ, q̈ (Cholesky), Ṁ = C + Cᵀ (eq. 55),
∂M/∂q (Definition 2), friction, fk, Jacobians, J̇ q̇ and the derivatives of τ and q̈.

:class:`~krondyn.codegen.casadi_backend.CasadiModel` binds it to the cached kernel module; the
standalone export (``krondyn export --lang casadi``) prints this class's source into the
module it writes and binds ``functions``, ``expressions``, ``task_functions`` and
``derivative_functions`` there, so that the export needs nothing but CasADi.
"""
import casadi as _ca


class CasadiMethods:
    """The functions of one CasADi kernel module *k* (see the module's documentation)."""

    def __init__(self, k):
        self.k = k
        self.n = k.N

    def _sym(self, mu):
        n = self.n
        out = _ca.SX(n, n)
        for u, (i, j) in enumerate(self.k._UPPER):
            out[i, j] = mu[u]
            out[j, i] = mu[u]
        return out

    def _mat(self, c):
        """Row-major N*N entries as an N x N matrix."""
        return _ca.reshape(c, self.n, self.n).T

    def _friction_of(self, qd, p):
        n, fr = self.n, self.k._friction(p)
        if not self.k.HAS_FRICTION or fr.numel() == 0:
            return _ca.SX.zeros(n, 1)
        visc, cpos, cneg, p1, p2, p3 = (fr[r * n:(r + 1) * n] for r in range(6))
        # the sigmoid p1/(1 + exp(-p2 (qd + p3))) - p1/(1 + exp(-p2 p3)) as tanh: it cannot overflow
        return (visc * qd + cpos * (qd > 0) + cneg * (qd < 0)
                + 0.5 * p1 * (_ca.tanh(0.5 * p2 * (qd + p3)) - _ca.tanh(0.5 * p2 * p3)))

    def _friction_dqd(self, fr, qd):
        """d friction_i / d qd_i from the constants fr (6 N): G^2 B + p1 p2/4 (1 - tanh^2(p2 (qd + p3)/2))."""
        n = self.n
        visc, p1, p2, p3 = fr[0:n], fr[3 * n:4 * n], fr[4 * n:5 * n], fr[5 * n:6 * n]
        t = _ca.tanh(0.5 * p2 * (qd + p3))
        return visc + 0.25 * p1 * (p2 * ((1 - t) * (1 + t)))

    def _cho_solve(self, A, b):
        """Solve A x = b, A symmetric positive definite, by A = L L^T."""
        n = self.n
        L = [[None] * n for _ in range(n)]
        for j in range(n):
            s = A[j, j]
            for k in range(j):
                s = s - L[j][k] * L[j][k]
            L[j][j] = _ca.sqrt(s)
            for i in range(j + 1, n):
                s = A[i, j]
                for k in range(j):
                    s = s - L[i][k] * L[j][k]
                L[i][j] = s / L[j][j]
        y = [None] * n
        for i in range(n):
            s = b[i]
            for k in range(i):
                s = s - L[i][k] * y[k]
            y[i] = s / L[i][i]
        x = [None] * n
        for i in reversed(range(n)):
            s = y[i]
            for k in range(i + 1, n):
                s = s - L[k][i] * x[k]
            x[i] = s / L[i][i]
        return _ca.vertcat(*x)

    def expressions(self, q, qd, qdd, tau, p):
        """SX expressions of every output, from SX symbols (column vectors)."""
        K, n = self.k, self.n
        k = K._kin(q, p)
        M = self._sym(K._M(k, p))
        C = self._mat(K._C(k, qd, p))
        g = K._gk(k, p)
        fr = self._friction_of(qd, p)
        bias = K._tau(k, qd, _ca.SX.zeros(n, 1), p)
        cols = []
        for c in range(n):
            e = _ca.DM.zeros(n, 1)
            e[c] = 1.0
            Cc = self._mat(K._C(k, e, p))
            cols.append(Cc + Cc.T)
        dM = _ca.SX(n, n * n)
        for j in range(n):
            for c in range(n):
                dM[:, j * n + c] = cols[c][:, j]
        return {"M": M, "C": C, "g": g, "bias": bias, "tau": K._tau(k, qd, qdd, p) + fr,
                "qdd": self._cho_solve(M, tau - bias - fr), "Mdot": C + C.T, "dM_dq": dM, "friction": fr}

    def functions(self):
        """A dict of casadi.Function: M, C, g, MCg, bias, tau, qdd, Mdot, dM_dq, friction (q of NQ
        entries where the module says, a floating base's exported q = [p, quaternion, joints])."""
        n = self.n
        q, qd, qdd, tau = (_ca.SX.sym(s, size) for s, size in (("q", getattr(self.k, "NQ", n)), ("qd", n), ("qdd", n),
                                                                ("tau", n)))
        p = _ca.SX.sym("p", self.k.NP)
        e = self.expressions(q, qd, qdd, tau, p)
        F = _ca.Function
        out = {
            "M": F("M", [q, p], [e["M"]], ["q", "p"], ["M"]),
            "C": F("C", [q, qd, p], [e["C"]], ["q", "qd", "p"], ["C"]),
            "g": F("g", [q, p], [e["g"]], ["q", "p"], ["g"]),
            "MCg": F("MCg", [q, qd, p], [e["M"], e["C"], e["g"]], ["q", "qd", "p"], ["M", "C", "g"]),
            "bias": F("bias", [q, qd, p], [e["bias"]], ["q", "qd", "p"], ["bias"]),
            "M_bias": F("M_bias", [q, qd, p], [e["M"], e["bias"]], ["q", "qd", "p"], ["M", "bias"]),
            "tau": F("tau", [q, qd, qdd, p], [e["tau"]], ["q", "qd", "qdd", "p"], ["tau"]),
            "qdd": F("qdd", [q, qd, tau, p], [e["qdd"]], ["q", "qd", "tau", "p"], ["qdd"]),
            "Mdot": F("Mdot", [q, qd, p], [e["Mdot"]], ["q", "qd", "p"], ["Mdot"]),
            "dM_dq": F("dM_dq", [q, p], [e["dM_dq"]], ["q", "p"], ["dM_dq"]),
            "friction": F("friction", [qd, p], [e["friction"]], ["qd", "p"], ["friction"]),
        }
        if self.k.HAS_TASK:
            out.update(self.task_functions(n + 1))
            out.update(self.derivative_functions())
        return out

    def _jac(self, buf, link):
        n, rev = self.n, self.k.REVOLUTE
        base = 12 * len(self.k.SUPPORT)
        pos = buf[12 * (link - 1) + 9:12 * (link - 1) + 12]
        z = [buf[base + 3 * j:base + 3 * j + 3] for j in range(n)]
        o = [buf[base + 3 * n + 3 * j:base + 3 * n + 3 * j + 3] for j in range(n)]
        last = min(link, n)
        cols = []
        for j in range(n):
            if not self.k.SUPPORT[link - 1][j]:
                cols.append(_ca.SX.zeros(6, 1))
            elif rev[j]:
                cols.append(_ca.vertcat(_ca.cross(z[j], pos - o[j]), z[j]))
            else:
                cols.append(_ca.vertcat(z[j], _ca.SX.zeros(3, 1)))
        return _ca.horzcat(*cols), pos, z, o, last

    def task_functions(self, link):
        """fk (the 4 x 4 T_0_link), jacobian (6 x N) and jacobian_dot_qd (6) of frame *link* (1..N, N + 1 the tool, N + 2 ... the named frames)."""
        K, n, rev = self.k, self.n, self.k.REVOLUTE
        q, qd = _ca.SX.sym("q", n), _ca.SX.sym("qd", n)
        p = _ca.SX.sym("p", K.NP)
        buf = K._x_fk(q, p)
        a = 12 * (link - 1)
        T = _ca.vertcat(_ca.horzcat(_ca.reshape(buf[a:a + 9], 3, 3).T, buf[a + 9:a + 12]), _ca.DM([[0, 0, 0, 1]]))
        J = self._jac(buf, link)[0]
        bufd = K._x_fkd(q, qd, p)
        Jd, pos, z, o, last = self._jac(bufd, link)
        base = 12 * len(self.k.SUPPORT) + 6 * n
        zd = [bufd[base + 3 * j:base + 3 * j + 3] for j in range(n)]
        od = [bufd[base + 3 * n + 3 * j:base + 3 * n + 3 * j + 3] for j in range(n)]
        pd = _ca.mtimes(Jd[:3, :], qd)
        acc = _ca.SX.zeros(6, 1)
        for k in range(last):
            if not self.k.SUPPORT[link - 1][k]:
                continue
            if rev[k]:
                acc = acc + _ca.vertcat(_ca.cross(zd[k], pos - o[k]) + _ca.cross(z[k], pd - od[k]), zd[k]) * qd[k]
            else:
                acc = acc + _ca.vertcat(zd[k], _ca.SX.zeros(3, 1)) * qd[k]
        F = _ca.Function
        return {"fk": F("fk", [q, p], [T], ["q", "p"], ["T"]),
                "jacobian": F("jacobian", [q, p], [J], ["q", "p"], ["J"]),
                "jacobian_dot_qd": F("jacobian_dot_qd", [q, qd, p], [acc], ["q", "qd", "p"], ["Jdot_qd"])}

    def derivative_functions(self):
        """tau_derivatives (dtau/dq, dtau/dqd) and qdd_derivatives (dqdd/dq, dqdd/dqd, dqdd/dtau)."""
        K, n = self.k, self.n
        q, qd, qdd, tau = (_ca.SX.sym(s, n) for s in ("q", "qd", "qdd", "tau"))
        p = _ca.SX.sym("p", K.NP)

        def dtau(q, qd, qdd):
            d = K._x_dtau(K._x_kin(q, p), qd, qdd, p)
            dq, dqd = self._mat(d[:n * n]), self._mat(d[n * n:])
            if K.HAS_FRICTION:
                dqd = dqd + _ca.diag(self._friction_dqd(K._x_friction(p), qd))
            return dq, dqd
        F = _ca.Function
        k = K._x_kin(q, p)
        M = self._sym(K._x_M(k, p))
        b = K._x_tau(k, qd, _ca.SX.zeros(n, 1), p) + self._friction_of(qd, p)
        a = self._cho_solve(M, tau - b)
        dq, dqd = dtau(q, qd, a)

        def sol(B):
            return _ca.horzcat(*[self._cho_solve(M, B[:, c]) for c in range(n)])
        return {"tau_derivatives": F("tau_derivatives", [q, qd, qdd, p], list(dtau(q, qd, qdd)),
                                     ["q", "qd", "qdd", "p"], ["dtau_dq", "dtau_dqd"]),
                "qdd_derivatives": F("qdd_derivatives", [q, qd, tau, p], [sol(-dq), sol(-dqd), sol(_ca.SX.eye(n))],
                                     ["q", "qd", "tau", "p"], ["dqdd_dq", "dqdd_dqd", "dqdd_dtau"])}
