"""Independent reference engines for the tests.

``pinocchio_from_dh`` builds a Pinocchio model straight from DH numbers with
NumPy and Pinocchio's own SE3/Inertia types — it shares no code with krondyn's
kinematics, so agreement means something.
"""
from __future__ import annotations

import numpy as np
import symengine as se


def rz(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def rx(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def tr(x, y, z):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def dh_numbers(robot):
    """The numeric DH rows, joint types and inertial data of a krondyn robot
    (read from the description's fields, evaluated with its parameter values)."""
    vals = {se.Symbol(k): v for k, v in robot.parameters}

    def num(e):
        return float(e.subs(vals)) if e.free_symbols else float(e)

    rows, kinds, inertials = [], [], []
    for link in robot.links:
        dh = link.dh
        rows.append(tuple(num(x) for x in (dh.theta, dh.d, dh.a, dh.alpha)))
        kinds.append(link.joint.value)
        xx, yy, zz, xy, xz, yz = (num(x) for x in link.inertial.inertia)
        inertials.append((num(link.inertial.mass), np.array([num(c) for c in link.inertial.com]),
                          np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])))
    gravity = np.array([num(x) for x in robot.gravity])
    armature = [0.0 if l.actuator is None else num(l.actuator.gear_ratio) ** 2 * num(l.actuator.rotor_inertia)
                for l in robot.links]
    return robot.convention.value, rows, kinds, inertials, gravity, armature


def pinocchio_from_dh(convention, rows, kinds, inertials, gravity, armature=None):
    """A Pinocchio model of a DH chain.

    Standard DH: joint i moves about/along z_{i-1}; link i's frame is the joint
    frame times Rz(θ)Tz(d)Tx(a)Rx(α). Modified DH: the joint frame is link i's
    frame, placed at Rx(α)Tx(a)Rz(θ)Tz(d) in link i-1's frame.
    """
    import pinocchio as pin

    model = pin.Model()
    parent = 0
    prev_tip = np.eye(4)
    for i, ((theta, d, a, alpha), kind, (m, com, I)) in enumerate(zip(rows, kinds, inertials)):
        if convention == "standard":
            placement, tip = prev_tip, rz(theta) @ tr(0, 0, d) @ tr(a, 0, 0) @ rx(alpha)
        else:
            placement, tip = rx(alpha) @ tr(a, 0, 0) @ rz(theta) @ tr(0, 0, d), np.eye(4)
        jm = pin.JointModelRZ() if kind == "revolute" else pin.JointModelPZ()
        jid = model.addJoint(parent, jm, pin.SE3(placement[:3, :3], placement[:3, 3]), f"j{i + 1}")
        inertia = pin.Inertia(m, com, I)
        model.appendBodyToJoint(jid, pin.SE3(tip[:3, :3], tip[:3, 3]).act(inertia), pin.SE3.Identity())
        parent, prev_tip = jid, tip
    model.gravity.linear = np.asarray(gravity, dtype=float)
    if armature is not None:
        model.armature = np.asarray(armature, dtype=float)   # reflected rotor inertia G² Jm
    return model


class PinocchioRef:
    """M, C, g, τ of a Pinocchio model at numeric states."""

    def __init__(self, model):
        import pinocchio as pin
        self.pin, self.model, self.data = pin, model, model.createData()

    def M(self, q):
        M = self.pin.crba(self.model, self.data, q).copy()
        return np.triu(M) + np.triu(M, 1).T

    def C(self, q, qd):
        return self.pin.computeCoriolisMatrix(self.model, self.data, q, qd).copy()

    def g(self, q):
        return self.pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def tau(self, q, qd, qdd):
        return self.pin.rnea(self.model, self.data, q, qd, qdd).copy()


def symbolic_evaluator(model):
    """Evaluate a krondyn symbolic model numerically (SymEngine Lambdify of
    the symbolic matrices themselves, independent of krondyn's codegen)."""
    dyn = model.dynamics
    robot = dyn.robot
    args = list(robot.q) + list(robot.qd)
    n = robot.n
    mats = [dyn.M, dyn.C, dyn.g, dyn.C_christoffel, dyn.C_factor, dyn.U]
    flat = [e for m in mats for e in m]
    f = se.Lambdify(args, flat, cse=True, backend="lambda")

    def ev(q, qd):
        out = np.asarray(f(np.concatenate([q, qd]))).ravel()
        res, k = {}, 0
        for name, m in zip(["M", "C", "g", "C_christoffel", "C_factor", "Mdot"], mats):
            size = m.rows * m.cols
            res[name] = out[k:k + size].reshape((n,) if name == "g" else (n, n))
            k += size
        return res
    return ev


def assert_close(actual, expected, rtol=1e-10, what="", floor=0.0):
    """|actual − expected| ≤ rtol · max(max|expected|, floor), elementwise.

    *floor* is the natural magnitude of the quantity when the expected value
    happens to be zero (e.g. |M|·|q̇|² for C q̇), so that round-off of a zero
    entry is judged against the problem's scale, not against zero.
    """
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    assert actual.shape == expected.shape, (what, actual.shape, expected.shape)
    scale = max(float(np.abs(expected).max(initial=0.0)), floor, 1e-300)
    err = float(np.abs(actual - expected).max(initial=0.0))
    assert err <= rtol * scale, f"{what}: max error {err:.3e} > {rtol:.0e} × {scale:.3e}"


def random_states(n, count=20, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield (rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n), rng.uniform(-3, 3, n))


def friction_slope(robot, qd):
    """∂τ_f,i/∂q̇_i from the robot's numbers: G²B + φ1 φ2 σ(1 − σ), σ = 1/(1 + e^(−φ2(q̇+φ3)))."""
    values = robot.values

    def num(e):
        return float(e.subs({se.Symbol(k): v for k, v in values.items()})) if e.free_symbols else float(e)
    out = np.zeros(robot.n)
    for i, link in enumerate(robot.links):
        a = link.actuator
        if a is None:
            continue
        out[i] = num(a.gear_ratio) ** 2 * num(a.viscous)
        if a.sigmoid is not None:
            p1, p2, p3 = (num(e) for e in a.sigmoid)
            s = 1 / (1 + np.exp(-p2 * (qd[i] + p3)))
            out[i] += p1 * p2 * s * (1 - s)
    return out
