"""Solo12 standing on four feet: whole-body inverse dynamics with contact forces, simulated in the
contact-constrained dynamics and checked against Pinocchio.

Solo12 (example-robot-data's URDF, floating base: q = [p_WB, quaternion xyzw, 12 joints], v =
[v_B, ω_B, q̇], docs/conventions.md "Floating bases") stands on point contacts at FL_FOOT,
FR_FOOT, HL_FOOT and HR_FOOT, which stay where they are at t = 0 (the ground z = 0). The base
moves its height by ±3 cm at 1 Hz and sideways by ±1.5 cm at 1.5 Hz, and rolls by ±0.15 rad
at 0.5 Hz, while the feet stay put.

**Controller** (whole-body inverse dynamics, at every evaluation, on krondyn's compiled model):

1. Base task, a PD in the world frame: p̈* = p̈_d + Kd (ṗ_d − ṗ) + Kp (p_d − p) and
   ω̇* = ω̇_d + Kd (ω_d − ω) + Kp log(R_d R_WBᵀ), turned into the base's v̇ entries
   v̇_B = R_WBᵀ p̈* − ω_B × v_B, ω̇_B = R_WBᵀ ω̇*.
2. Feet fixed: J_c v̇ + J̇_c v = 0 (J_c: the feet's `jacobians`, position rows, 12 × 18; J̇_c v
   from `jacobian_dot_qd`) gives the 12 joint accelerations (the legs' 3 × 3 blocks).
3. Contact forces f (4 × 3, world frame): the base's six rows of the equations of motion,
   M_b v̇* + h_b = J_c,bᵀ f (h = C v + g from `MCg`), with friction pyramids fz ≥ 0,
   |fx|, |fy| ≤ μ fz; the QP min |f|² subject to them. Its unconstrained optimum (minimum norm,
   closed form) is its solution whenever it lies inside the pyramids — the run counts the
   evaluations where it did not and SLSQP (scipy) solved the QP instead (none here).
4. τ_J = M_J v̇* + h_J − J_c,Jᵀ f: the 12 joint torques (the base is unactuated: τ_B = 0).

**Plant**: the plants of krondyn.validate have no contact model, so this one (`ContactPlant`, a
plant for `krondyn.simulate`: n, nq, nv, M, qdd) solves the constrained forward dynamics
[M, −J_cᵀ; J_c, 0] [v̇; f] = [Sᵀ τ − C v − g; −J̇_c v] on krondyn's model, and
`krondyn.simulate` integrates it on the manifold (DOP853, rtol = atol = 1e-10). With an exact
model the KKT solution is the controller's (v̇*, f), so the base errors obey ë + Kd ė + Kp e = 0:
from rest with the reference already moving, e(t) = ė(0) t exp(−ω t) (Kp = ω², Kd = 2ω).

**Checks** (printed, and asserted):

* the KKT solution against Pinocchio at a few states of the run: its own model of the URDF,
  ``pinocchio.constraintDynamics`` with four 3-D contacts (LOCAL_WORLD_ALIGNED), and the KKT
  system of Pinocchio's M, nle, frame Jacobians and classical accelerations: within 1e-9;
* the centroidal momentum rate: A_G v̇ + Ȧ_G v (`centroidal_map`, `centroidal_map_dot_v`) equals
  [Σ f_i + m g; Σ (p_i − c) × f_i], the contact wrench about the centre of mass plus gravity;
* the base height and roll errors against the closed form; the feet do not drift;
* the friction pyramids hold (min fz, margin min(μ fz − |fx|, μ fz − |fy|)).

Run: python examples/solo12_standing.py [FIGURE.png] [--duration S] [--static] [--json PATH]
(``--static``: the reference holds the initial pose; the contact forces then carry the weight,
Σ fz = m g.)
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

import krondyn
from krondyn.codegen.floating import base_gravity_numbers
from krondyn.lie import quat_to_matrix, so3_log

FEET = ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")
URDF = "solo_description/robots/solo12.urdf"
#: example-robot-data's "standing" pose (srdf/solo.srdf), joints FL, FR, HL, HR × (HAA, HFE, KFE)
JOINTS_STANDING = np.array([0.1, 0.8, -1.6, -0.1, 0.8, -1.6, 0.1, -0.8, 1.6, -0.1, -0.8, 1.6])
MU = 0.7                                   # friction coefficient of the linearised cones
OMEGA = 10.0                               # base PD: Kp = ω², Kd = 2ω (critically damped)
KP, KD = OMEGA ** 2, 2 * OMEGA
HEIGHT = (0.03, 1.0)                       # base height: amplitude (m), frequency (Hz)
SWAY = (0.015, 1.5)                        # base sideways (y): amplitude (m), frequency (Hz)
ROLL = (0.15, 0.5)                         # base roll: amplitude (rad), frequency (Hz)
PINOCCHIO_STATES = 5                       # states of the run checked against Pinocchio
TOLERANCE = 1e-9


def solo12_urdf() -> Path:
    """Solo12's URDF from the installed example-robot-data (as tests/test_urdf.py finds it: the
    package's files under cmeel.prefix/share, else its Python module's ``getModelPath``)."""
    import importlib.metadata
    try:
        dist = importlib.metadata.distribution("example-robot-data")
        for f in dist.files or ():
            if str(f).endswith(URDF):
                return Path(dist.locate_file(f))
    except importlib.metadata.PackageNotFoundError:
        pass
    try:
        import example_robot_data
        path = Path(example_robot_data.getModelPath(URDF)) / URDF        # the directory holding URDF
        if path.exists():
            return path
    except (ImportError, AttributeError, OSError, ValueError):
        pass
    raise SystemExit("solo12_standing: needs example-robot-data's Solo12 URDF "
                     f"({URDF}); install it with: pip install example-robot-data")


def standing_configuration(model) -> np.ndarray:
    """The standing pose with the base at the height that puts the feet on z = 0."""
    q = np.zeros(model.nq)
    q[6] = 1.0
    q[7:] = JOINTS_STANDING
    q[2] = -np.mean([model.fk(q, foot)[2, 3] for foot in FEET])
    return q


# ---- the reference: base height and roll -------------------------------------------------------

class BaseReference:
    """p_d(t) = p0 + (0, a_y sin 2π f_y t, a_z sin 2π f_z t), R_d(t) = R_x(a_r sin 2π f_r t) R0,
    with their world-frame velocities and accelerations."""

    def __init__(self, p0, R0, height=HEIGHT, sway=SWAY, roll=ROLL):
        self.p0, self.R0 = np.asarray(p0, float), np.asarray(R0, float)
        self.height, self.sway, self.roll = height, sway, roll

    @staticmethod
    def _sine(amplitude, frequency, t):
        w = 2 * np.pi * frequency
        return amplitude * np.sin(w * t), amplitude * w * np.cos(w * t), -amplitude * w * w * np.sin(w * t)

    def __call__(self, t):
        y, yd, ydd = self._sine(*self.sway, t)
        z, zd, zdd = self._sine(*self.height, t)
        phi, phid, phidd = self._sine(*self.roll, t)
        c, s = np.cos(phi), np.sin(phi)
        Rx = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
        ex = np.array([1.0, 0.0, 0.0])
        return (self.p0 + np.array([0.0, y, z]), np.array([0.0, yd, zd]), np.array([0.0, ydd, zdd]),
                Rx @ self.R0, phid * ex, phidd * ex)

    def initial_rates(self):
        """(ẏ_d(0), ż_d(0), φ̇_d(0)): the robot starts at rest, so these are the errors' initial rates."""
        return tuple(2 * np.pi * a * f for a, f in (self.sway, self.height, self.roll))


# ---- the contact kinematics and dynamics at (q, v), shared by the controller and the plant ------

class Contacts:
    """M, h = C v + g, J_c (12 × nv, the feet's position rows, world frame) and J̇_c v at (q, v)
    from krondyn's compiled model; the last state is remembered (the controller and the plant ask
    at the same state)."""

    def __init__(self, model, feet=FEET):
        self.model, self.feet = model, list(feet)
        self._key, self._value = None, None

    def __call__(self, q, v):
        q, v = np.asarray(q, float), np.asarray(v, float)
        key = q.tobytes() + v.tobytes()
        if key != self._key:
            M, C, g = self.model.MCg(q, v)
            Jc = self.model.jacobians(q, self.feet)[:, :3, :].reshape(-1, self.model.nv)
            Jdv = np.concatenate([self.model.jacobian_dot_qd(q, v, foot)[:3] for foot in self.feet])
            self._key, self._value = key, (M, C @ v + g, Jc, Jdv)
        return self._value

    def constrained(self, q, v, tau):
        """The contact-constrained forward dynamics: (v̇, f) of
        [M, −J_cᵀ; J_c, 0] [v̇; f] = [τ − h; −J̇_c v], f the feet's forces on the robot (world)."""
        M, h, Jc, Jdv = self(q, v)
        nv, k = M.shape[0], Jc.shape[0]
        K = np.block([[M, -Jc.T], [Jc, np.zeros((k, k))]])
        x = np.linalg.solve(K, np.concatenate([tau - h, -Jdv]))
        return x[:nv], x[nv:].reshape(-1, 3)


class ContactPlant:
    """A plant for krondyn.simulate (n, nq, nv, M, qdd): krondyn's model with the feet held by
    bilateral point contacts — qdd is the v̇ of the constrained dynamics."""

    name = "krondyn + 4 point contacts"

    def __init__(self, model, contacts):
        self.model, self.contacts = model, contacts
        self.robot = model.robot                       # the potential energy of the run's record
        self.n, self.nq, self.nv = model.n, model.nq, model.nv

    def M(self, q):
        return self.model.M(q)

    def qdd(self, q, v, tau):
        q, v, tau = np.asarray(q, float), np.asarray(v, float), np.asarray(tau, float)
        if q.ndim == 1:
            return self.contacts.constrained(q, v, tau)[0]
        return np.array([self.contacts.constrained(*s)[0] for s in zip(q, v, tau)])


# ---- the controller: whole-body inverse dynamics -----------------------------------------------

def pyramid_margins(f, mu=MU):
    """Per foot min(fz, μ fz − |fx|, μ fz − |fy|): ≥ 0 inside the linearised cone."""
    f = np.asarray(f).reshape(-1, 3)
    return np.minimum(f[:, 2], np.minimum(mu * f[:, 2] - np.abs(f[:, 0]), mu * f[:, 2] - np.abs(f[:, 1])))


def distribute(A, b, mu=MU):
    """The contact forces: min |f|² s.t. A f = b (the base's rows) and the friction pyramids.
    Returns (f, used_qp): the minimum-norm solution when it is inside every pyramid (it is then the
    QP's optimum: the constraints are inactive), else SLSQP's."""
    f = A.T @ np.linalg.solve(A @ A.T, b)
    if pyramid_margins(f, mu).min() >= 0:
        return f, False
    from scipy.optimize import minimize
    k = len(f) // 3
    G = np.zeros((5 * k, 3 * k))                  # G f ≥ 0: fz, μ fz ∓ fx, μ fz ∓ fy
    for i in range(k):
        x, y, z = 3 * i, 3 * i + 1, 3 * i + 2
        G[5 * i, z] = 1.0
        G[5 * i + 1, [x, z]] = (-1.0, mu)
        G[5 * i + 2, [x, z]] = (1.0, mu)
        G[5 * i + 3, [y, z]] = (-1.0, mu)
        G[5 * i + 4, [y, z]] = (1.0, mu)
    res = minimize(lambda x: 0.5 * x @ x, f, jac=lambda x: x, method="SLSQP",
                   constraints=[{"type": "eq", "fun": lambda x: A @ x - b, "jac": lambda x: A},
                                {"type": "ineq", "fun": lambda x: G @ x, "jac": lambda x: G}],
                   options={"ftol": 1e-14, "maxiter": 200})
    if not res.success:
        raise RuntimeError(f"contact-force QP: {res.message}")
    return res.x, True


class WholeBodyController:
    """tau = ctrl(t, q, v): zeros for the base, then τ_J of the whole-body inverse dynamics."""

    def __init__(self, model, contacts, reference, mu=MU):
        self.model, self.contacts, self.reference, self.mu = model, contacts, reference, mu
        self.qp_solves = 0

    def base_acceleration(self, t, q, v):
        """v̇* of the base (6): the PD in the world frame, in the base's coordinates."""
        p_d, pd_d, pdd_d, R_d, w_d, wd_d = self.reference(t)
        R, p = quat_to_matrix(q[3:7]), q[:3]
        vB, wB = v[:3], v[3:6]
        pdd = pdd_d + KD * (pd_d - R @ vB) + KP * (p_d - p)
        wd = wd_d + KD * (w_d - R @ wB) + KP * so3_log(R_d @ R.T)
        return np.concatenate([R.T @ pdd - np.cross(wB, vB), R.T @ wd])

    def solve(self, t, q, v):
        """(v̇*, τ_J, f (4 × 3), used_qp) at (t, q, v)."""
        q, v = np.asarray(q, float), np.asarray(v, float)
        M, h, Jc, Jdv = self.contacts(q, v)
        aB = self.base_acceleration(t, q, v)
        aJ = np.linalg.solve(Jc[:, 6:], -Jdv - Jc[:, :6] @ aB)
        a = np.concatenate([aB, aJ])
        f, used_qp = distribute(Jc[:, :6].T, M[:6] @ a + h[:6], self.mu)
        tau_J = M[6:] @ a + h[6:] - Jc[:, 6:].T @ f
        return a, tau_J, f.reshape(-1, 3), used_qp

    def __call__(self, t, q, v):
        a, tau_J, f, used_qp = self.solve(t, q, v)
        self.qp_solves += used_qp
        return np.concatenate([np.zeros(6), tau_J])


# ---- Pinocchio: the constrained dynamics of its own model of the URDF ---------------------------

def pinocchio_contact_dynamics(path, states, gravity):
    """For each (q, v, τ): the largest deviations of the KKT solution of krondyn's model from
    (1) pinocchio.constraintDynamics with 3-D contacts at the feet and (2) the KKT system of
    Pinocchio's M, nle, frame Jacobians and classical accelerations — both on Pinocchio's own
    model of the URDF (free-flyer root), with the robot's gravity (krondyn's default g = 9.80665,
    Pinocchio's 9.81). Returns (dev_constraint_dynamics, dev_own_kkt), each
    max over states of max(|Δv̇|, |Δf|), and Pinocchio's total mass."""
    import pinocchio as pin
    pmodel = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    pmodel.gravity.linear = np.asarray(gravity, float)
    data = pmodel.createData()
    ids = [pmodel.getFrameId(foot) for foot in FEET]
    models = pin.StdVec_RigidConstraintModel()
    for i in ids:
        frame = pmodel.frames[i]
        models.append(pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, pmodel, frame.parentJoint,
                                               frame.placement, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))
    datas = pin.StdVec_RigidConstraintData()
    for m in models:
        datas.append(m.createData())
    pin.initConstraintDynamics(pmodel, data, models, datas)
    prox = pin.ProximalSettings(1e-14, 0.0, 1)        # μ = 0: the exact KKT solve, no regularisation
    dev_cd = dev_kkt = 0.0
    for q, v, tau, (a, f) in states:
        a_pin = pin.constraintDynamics(pmodel, data, q, v, tau, models, datas, prox)
        f_pin = np.asarray(data.lambda_c).reshape(-1, 3)
        dev_cd = max(dev_cd, np.abs(a_pin - a).max(), np.abs(f_pin - f).max())
        M = pin.crba(pmodel, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(pmodel, data, q, v)
        pin.forwardKinematics(pmodel, data, q, v, np.zeros(pmodel.nv))
        pin.computeJointJacobians(pmodel, data, q)
        pin.updateFramePlacements(pmodel, data)
        J = np.vstack([pin.getFrameJacobian(pmodel, data, i, pin.LOCAL_WORLD_ALIGNED)[:3] for i in ids])
        gamma = np.concatenate([pin.getFrameClassicalAcceleration(pmodel, data, i, pin.LOCAL_WORLD_ALIGNED).linear
                                for i in ids])
        K = np.block([[M, -J.T], [J, np.zeros((len(gamma), len(gamma)))]])
        x = np.linalg.solve(K, np.concatenate([tau - h, -gamma]))
        dev_kkt = max(dev_kkt, np.abs(x[:pmodel.nv] - a).max(), np.abs(x[pmodel.nv:].reshape(-1, 3) - f).max())
    return dev_cd, dev_kkt, float(pin.computeTotalMass(pmodel))


# ---- the run ------------------------------------------------------------------------------------

def stand(duration=2.0, static=False, samples_per_s=200):
    """Simulate the closed loop; returns a dict of the run's arrays and its key numbers."""
    path = solo12_urdf()
    robot = krondyn.load(str(path), floating=True)
    model = krondyn.compile(robot, quiet=True)
    q0 = standing_configuration(model)
    R0 = quat_to_matrix(q0[3:7])
    still = (0.0, 1.0)
    reference = BaseReference(q0[:3], R0, height=still if static else HEIGHT, sway=still if static else SWAY,
                              roll=still if static else ROLL)
    contacts = Contacts(model)
    plant = ContactPlant(model, contacts)
    controller = WholeBodyController(model, contacts, reference)
    t_eval = np.linspace(0.0, duration, int(round(duration * samples_per_s)) + 1)
    start = time.monotonic()
    res = krondyn.simulate(plant, controller, (0.0, duration), q0, np.zeros(model.nv),
                           rtol=1e-10, atol=1e-10, t_eval=t_eval)
    if not res.success:
        raise RuntimeError(res.message)
    wall = time.monotonic() - start

    # at the samples: the controller's (v̇*, f) and the plant's constrained (v̇, f)
    N = len(res.t)
    f = np.empty((N, 4, 3))
    f_plant = np.empty((N, 4, 3))
    vdot_gap = 0.0
    for k in range(N):
        a, tau_J, f[k], _ = controller.solve(res.t[k], res.q[k], res.qd[k])
        a_plant, f_plant[k] = contacts.constrained(res.q[k], res.qd[k], res.tau[k])
        vdot_gap = max(vdot_gap, np.abs(a_plant - a).max())
    force_gap = np.abs(f_plant - f).max()

    # base sway, height and roll against the reference and the closed form ė(0) t exp(−ω t)
    R = quat_to_matrix(res.q[:, 3:7])
    sway, height = res.q[:, 1], res.q[:, 2]
    roll = np.arctan2(R[:, 2, 1], R[:, 2, 2])
    refs = [reference(t) for t in res.t]
    sway_ref = np.array([r[0][1] for r in refs])
    height_ref = np.array([r[0][2] for r in refs])
    roll_ref = np.array([so3_log(r[3] @ R0.T)[0] for r in refs])
    e_sway, e_height, e_roll = sway_ref - sway, height_ref - height, roll_ref - roll
    closed = res.t * np.exp(-OMEGA * res.t)
    error_gap = np.max([np.abs(e - rate * closed)
                        for e, rate in zip((e_sway, e_height, e_roll), reference.initial_rates())], axis=0)
    closed_form_dev = error_gap.max()
    # the base's other three coordinates stay on the reference (x, pitch, yaw)
    off_axis = max(np.abs(res.q[:, 0] - q0[0]).max(), np.abs(so3_log(R @ R0.T)[:, 1:]).max())

    # the centroidal momentum rate: A_G v̇ + Ȧ_G v = [Σ f + m g; Σ (p_i − c) × f_i]
    m = model.mass()
    g_W = base_gravity_numbers(robot, ())                             # (0, 0, −9.81)
    feet0 = np.array([model.fk(q0, foot)[:3, 3] for foot in FEET])
    centroidal_dev = drift = 0.0
    for k in range(N):
        q, v = res.q[k], res.qd[k]
        hdot = model.centroidal_map(q) @ res.qdd[k] + model.centroidal_map_dot_v(q, v)
        c = model.com(q)
        feet = np.array([model.fk(q, foot)[:3, 3] for foot in FEET])
        wrench = np.concatenate([f_plant[k].sum(axis=0) + m * g_W, np.cross(feet - c, f_plant[k]).sum(axis=0)])
        centroidal_dev = max(centroidal_dev, np.abs(hdot - wrench).max())
        drift = max(drift, np.abs(feet - feet0).max())

    # Pinocchio at a few states of the run
    picks = np.linspace(0, N - 1, PINOCCHIO_STATES).round().astype(int)
    states = [(res.q[k], res.qd[k], res.tau[k], contacts.constrained(res.q[k], res.qd[k], res.tau[k]))
              for k in picks]
    dev_cd, dev_kkt, m_pin = pinocchio_contact_dynamics(path, states, g_W)

    margins = np.array([pyramid_margins(fk) for fk in f_plant])          # (N, 4)
    ratio = np.linalg.norm(f_plant[:, :, :2], axis=2) / f_plant[:, :, 2]
    summary = {
        "duration_s": float(duration), "static": bool(static), "samples": int(N),
        "wall_time_s": round(wall, 3), "nfev": int(res.nfev),
        "mass_kg": m, "mass_pinocchio_kg": m_pin, "weight_N": -m * float(g_W[2]),
        "max_height_error_m": float(np.abs(e_height).max()),
        "max_sway_error_m": float(np.abs(e_sway).max()),
        "max_roll_error_rad": float(np.abs(e_roll).max()),
        "max_error_minus_closed_form": float(closed_form_dev),
        "max_off_axis_base_motion": float(off_axis),
        "max_foot_drift_m": float(drift),
        "min_normal_force_N": float(f_plant[:, :, 2].min()),
        "max_normal_force_N": float(f_plant[:, :, 2].max()),
        "friction_pyramid_margin_N": float(margins.min()),
        "max_tangential_over_normal": float(ratio.max()),
        "mu": MU,
        "sum_fz_N": [float(x) for x in f_plant[[0, -1], :, 2].sum(axis=1)],
        "max_abs_sum_fz_minus_weight_N": float(np.abs(f_plant[:, :, 2].sum(axis=1) + m * g_W[2]).max()),
        "max_abs_joint_torque_Nm": float(np.abs(res.tau[:, 6:]).max()),
        "max_abs_base_wrench": float(np.abs(res.tau[:, :6]).max()),
        "qp_solves": int(controller.qp_solves),
        "controller_vs_plant_vdot": float(vdot_gap),
        "controller_vs_plant_force_N": float(force_gap),
        "centroidal_rate_identity_dev": float(centroidal_dev),
        "pinocchio_states": int(len(picks)),
        "pinocchio_constraint_dynamics_dev": float(dev_cd),
        "pinocchio_kkt_dev": float(dev_kkt),
    }
    return {"t": res.t, "height": height, "height_ref": height_ref, "sway": sway, "sway_ref": sway_ref,
            "error_gap": error_gap, "roll": roll, "roll_ref": roll_ref,
            "forces": f_plant, "tau": res.tau[:, 6:], "summary": summary, "result": res}


def plot(run, path):
    """Base height, sway and roll with their references, the errors against the closed form, the
    feet's normal forces and friction ratios, the joint torques."""
    from krondyn.experiments.paper import save_figure
    from krondyn.viz import agg_figure
    t, s = run["t"], run["summary"]
    colors = dict(zip(("FL", "FR", "HL", "HR"), ("C0", "C1", "C2", "C3")))
    styles = {"FL": "-", "FR": "-", "HL": "--", "HR": "--"}
    fig = agg_figure((10.0, 9.5))
    ax = fig.subplots(3, 2, sharex=True)
    z0, y0 = run["height_ref"][0], run["sway_ref"][0]
    ax[0, 0].plot(t, 1e3 * (run["height_ref"] - z0), "k--", lw=1, label="references")
    ax[0, 0].plot(t, 1e3 * (run["sway_ref"] - y0), "k--", lw=1)
    ax[0, 0].plot(t, 1e3 * (run["height"] - z0), "C0", lw=1.3, label=f"height − {1e3 * z0:.1f} mm")
    ax[0, 0].plot(t, 1e3 * (run["sway"] - y0), "C1", lw=1.3, label="sway (y)")
    ax[0, 0].set_ylabel("base position (mm)")
    ax[0, 0].set_ylim(-40, 50)
    ax[0, 0].set_title(f"max |e|: height {1e3 * s['max_height_error_m']:.2f} mm, "
                       f"sway {1e3 * s['max_sway_error_m']:.2f} mm", fontsize=9)
    ax[0, 1].plot(t, run["roll_ref"], "k--", lw=1, label="reference")
    ax[0, 1].plot(t, run["roll"], "C2", lw=1.3, label="base roll")
    ax[0, 1].set_ylabel("base roll (rad)")
    ax[0, 1].set_title(f"max |e| {s['max_roll_error_rad']:.4f} rad", fontsize=9)
    for i, foot in enumerate(FEET):
        leg = foot[:2]
        ax[1, 0].plot(t, run["forces"][:, i, 2], color=colors[leg], ls=styles[leg], lw=1.2, label=foot)
        ratio = np.linalg.norm(run["forces"][:, i, :2], axis=1) / run["forces"][:, i, 2]
        ax[2, 1].plot(t, ratio, color=colors[leg], ls=styles[leg], lw=1.2, label=foot)
    ax[1, 0].axhline(s["weight_N"] / 4, color="k", ls=":", lw=1, label="m g / 4")
    ax[1, 0].set_ylabel("normal force f_z (N)")
    ax[1, 0].set_title(f"min f_z {s['min_normal_force_N']:.2f} N; pyramid margin "
                       f"{s['friction_pyramid_margin_N']:.2f} N", fontsize=9)
    ax[2, 1].axhline(MU, color="k", ls=":", lw=1, label=f"μ = {MU}")
    ax[2, 1].set_ylim(0, 1.1 * MU)
    ax[2, 1].set_ylabel("|f_t| / f_z")
    ax[2, 1].set_title("friction: tangential over normal force", fontsize=9)
    for i in range(12):
        leg, joint = ("FL", "FR", "HL", "HR")[i // 3], ("HAA", "HFE", "KFE")[i % 3]
        ax[1, 1].plot(t, run["tau"][:, i], color=colors[leg], ls=(":", "--", "-")[i % 3], lw=1,
                      label=f"{leg}_{joint}")
    ax[1, 1].set_ylabel("joint torque τ_J (N m)")
    ax[1, 1].set_title(f"max |τ_J| {s['max_abs_joint_torque_Nm']:.2f} N m (base wrench 0)", fontsize=9)
    for key, label, color in (("height", "height (m)", "C0"), ("sway", "sway (m)", "C1"), ("roll", "roll (rad)", "C2")):
        ax[2, 0].semilogy(t, np.maximum(np.abs(run[key + "_ref"] - run[key]), 1e-16), color=color, lw=1.2,
                          label=f"|e| {label}")
    ax[2, 0].semilogy(t, np.maximum(run["error_gap"], 1e-16), "k", lw=0.8, label="|e − e′(0) t exp(−10 t)|, each")
    ax[2, 0].set_ylim(1e-15, 0.1)
    ax[2, 0].set_ylabel("tracking error")
    ax[2, 0].set_title("errors, and their deviation from the closed form", fontsize=9)
    for a in ax.flat:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=6, ncol=3 if a is ax[1, 1] else 2)
    for a in ax[2]:
        a.set_xlabel("t (s)")
    fig.suptitle("Solo12 standing on four point contacts: whole-body inverse dynamics on krondyn's model, "
                 "constrained dynamics, DOP853", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("figure", nargs="?", help="write the figure (PNG) here")
    parser.add_argument("--duration", type=float, default=2.0, help="seconds (default 2)")
    parser.add_argument("--static", action="store_true", help="hold the initial pose (Σ fz = m g)")
    parser.add_argument("--json", help="write the key numbers here")
    args = parser.parse_args(argv)
    run = stand(args.duration, static=args.static)
    s = run["summary"]
    print(f"Solo12, {s['duration_s']:g} s{' (static)' if s['static'] else ''}: {s['samples']} samples, "
          f"{s['nfev']} evaluations, {s['wall_time_s']:.1f} s; mass {s['mass_kg']:.4f} kg")
    print(f"tracking error: height {s['max_height_error_m']:.3e} m, sway {s['max_sway_error_m']:.3e} m, "
          f"roll {s['max_roll_error_rad']:.3e} rad; "
          f"|error - closed form| {s['max_error_minus_closed_form']:.3e}; foot drift {s['max_foot_drift_m']:.3e} m")
    print(f"normal force min {s['min_normal_force_N']:.3f} N, max {s['max_normal_force_N']:.3f} N; "
          f"friction-pyramid margin {s['friction_pyramid_margin_N']:.3f} N (mu = {MU}, "
          f"max |f_t|/f_z {s['max_tangential_over_normal']:.3f}); QP solves {s['qp_solves']}")
    print(f"sum f_z: {s['sum_fz_N'][0]:.6f} N at t = 0, {s['sum_fz_N'][1]:.6f} N at the end; weight m g = "
          f"{s['weight_N']:.6f} N (sum f_z = m (g + c_z''), equal to the weight when static: --static)")
    print(f"centroidal rate identity: {s['centroidal_rate_identity_dev']:.3e}; "
          f"controller vs constrained dynamics: {s['controller_vs_plant_vdot']:.3e} (v̇), "
          f"{s['controller_vs_plant_force_N']:.3e} N")
    print(f"KKT vs Pinocchio ({s['pinocchio_states']} states): constraintDynamics "
          f"{s['pinocchio_constraint_dynamics_dev']:.3e}, own KKT of Pinocchio's M, nle, J "
          f"{s['pinocchio_kkt_dev']:.3e}")
    assert max(s["pinocchio_constraint_dynamics_dev"], s["pinocchio_kkt_dev"]) < TOLERANCE, s
    assert s["centroidal_rate_identity_dev"] < TOLERANCE, s
    assert s["friction_pyramid_margin_N"] > 0 and s["min_normal_force_N"] > 0, s
    if args.json:
        Path(args.json).write_text(json.dumps(s, indent=1) + "\n")
        print(f"wrote {args.json}")
    if args.figure:
        plot(run, args.figure)
        print(f"wrote {args.figure}")
    return run


if __name__ == "__main__":
    main(sys.argv[1:])
