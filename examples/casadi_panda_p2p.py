"""Minimum-effort point-to-point motion of the Franka Panda with CasADi + IPOPT.

    minimise   ∫ τᵀτ dt  over 1.0 s
    subject to M(q) q̈ + C(q, q̇) q̇ + g(q) = τ         (krondyn's model, backend="casadi")
               q(0) = q_start, q(T) = q_goal, q̇(0) = q̇(T) = 0
               joint position, velocity and torque limits of the URDF

by direct collocation: N intervals with piecewise-constant torques, on each
a cubic (Gauss-Legendre, degree 3) polynomial for (q, q̇) whose slope is
(q̇, q̈) at the three collocation points, where krondyn's inverse dynamics
τ(q, q̇, q̈) — the recursive Newton-Euler program, as CasADi SX — must equal
the interval's torque (implicit dynamics: no mass-matrix solve in the NLP). The optimal torques are then applied open loop to an
independent plant — Pinocchio built from the same URDF description —
integrated by ``krondyn.simulate`` (DOP853, rtol 1e-10): it must end within
1e-4 rad of the goal.

Run: ``python examples/casadi_panda_p2p.py [--figure docs/optimal-control-panda.png]``
(needs ``pip install 'krondyn[casadi,validate]' example-robot-data``).
"""
from __future__ import annotations

import argparse
import importlib.metadata
import time

import numpy as np

import krondyn

T = 1.0
Q_START = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])      # the Panda's "ready" pose
Q_GOAL = Q_START + np.array([0.6, 0.4, -0.5, 0.6, 0.7, 0.5, 0.8])


def panda_urdf() -> str:
    """example-robot-data's Panda URDF (fingers are held at zero by krondyn.load)."""
    dist = importlib.metadata.distribution("example-robot-data")
    for f in dist.files or ():
        if str(f).endswith("panda_description/urdf/panda.urdf"):
            return str(dist.locate_file(f))
    raise FileNotFoundError("example-robot-data does not ship panda_description/urdf/panda.urdf")


def effort_limits(path: str, joints) -> np.ndarray:
    """The ``<limit effort>`` of each joint (krondyn keeps position and velocity limits)."""
    import defusedxml.ElementTree as ET
    root = ET.parse(path).getroot()
    effort = {}
    for j in root.iter("joint"):
        limit = j.find("limit")
        if limit is not None and limit.get("effort") is not None:
            effort[j.get("name")] = float(limit.get("effort"))
    return np.array([effort[name] for name in joints])


def solve(*, intervals: int = 25, verbose: bool = False) -> dict:
    """Solve the point-to-point problem; return the solution and its check on Pinocchio."""
    import casadi as ca

    path = panda_urdf()
    robot = krondyn.load(path, tip="panda_hand_tcp")
    t0 = time.perf_counter()
    model = krondyn.compile(robot, backend="casadi", quiet=True)
    n = robot.n
    lim_q = np.array([link.limits.position for link in robot.links])
    lim_qd = np.array([link.limits.velocity for link in robot.links])
    joints = [link.name.replace("link", "joint") for link in robot.links]
    lim_tau = effort_limits(path, joints)

    # Gauss-Legendre collocation of degree 3 (order 6 at the interval ends)
    d = 3
    root = np.append(0.0, ca.collocation_points(d, "legendre"))
    Cd, De = np.zeros((d + 1, d + 1)), np.zeros(d + 1)
    for j in range(d + 1):
        poly = np.poly1d([1.0])
        for r in range(d + 1):
            if r != j:
                poly *= np.poly1d([1.0, -root[r]]) / (root[j] - root[r])
        De[j] = poly(1.0)
        Cd[j] = np.polyder(poly)(root)
    h = T / intervals

    # one interval's residuals: collocation of (q, qd)' = (qd, qdd) and the
    # inverse dynamics tau(q, qd, qdd) = u at each point (krondyn's RNEA in SX)
    xk, xn = ca.SX.sym("xk", 2 * n), ca.SX.sym("xn", 2 * n)
    xc, ac, u = ca.SX.sym("xc", 2 * n, d), ca.SX.sym("ac", n, d), ca.SX.sym("u", n)
    res, pts = [], ca.horzcat(xk, xc)
    for j in range(1, d + 1):
        slope = ca.mtimes(pts, Cd[:, j])
        res.append(slope - h * ca.vertcat(xc[n:, j - 1], ac[:, j - 1]))
        res.append(model.tau(xc[:n, j - 1], xc[n:, j - 1], ac[:, j - 1]) - u)
    res.append(ca.mtimes(pts, De) - xn)
    interval = ca.Function("interval", [xk, xc, ac, u, xn], [ca.vertcat(*res)])

    opti = ca.Opti()
    X = opti.variable(2 * n, intervals + 1)
    XC = opti.variable(2 * n, d * intervals)
    A = opti.variable(n, d * intervals)
    U = opti.variable(n, intervals)
    opti.minimize(ca.sumsqr(U) * h)
    opti.subject_to(X[:, 0] == np.concatenate([Q_START, np.zeros(n)]))
    opti.subject_to(X[:, -1] == np.concatenate([Q_GOAL, np.zeros(n)]))
    opti.subject_to(ca.vec(interval.map(intervals)(X[:, :-1], XC, A, U, X[:, 1:])) == 0)
    for Y in (X, XC):
        opti.subject_to(opti.bounded(lim_q[:, 0], Y[:n, :], lim_q[:, 1]))
        opti.subject_to(opti.bounded(-lim_qd, Y[n:, :], lim_qd))
    opti.subject_to(opti.bounded(-lim_tau, U, lim_tau))
    # initial guess: a straight line in joint space at rest, gravity torques
    s = np.linspace(0.0, 1.0, intervals + 1)
    sc = ((np.arange(intervals)[:, None] + root[None, 1:]) / intervals).ravel()
    opti.set_initial(X[:n, :], Q_START[:, None] * (1 - s) + Q_GOAL[:, None] * s)
    opti.set_initial(XC[:n, :], Q_START[:, None] * (1 - sc) + Q_GOAL[:, None] * sc)
    opti.set_initial(U, np.tile(np.asarray(model.g(Q_START))[:, None], (1, intervals)))
    opti.solver("ipopt", {"print_time": False},
                {"print_level": 5 if verbose else 0, "tol": 1e-10, "constr_viol_tol": 1e-12,
                 "mu_strategy": "adaptive"})
    sol = opti.solve()
    stats = sol.stats()
    seconds = time.perf_counter() - t0
    Xs, Us = np.array(sol.value(X)), np.array(sol.value(U)).reshape(n, intervals)

    # the optimal torques, open loop, on Pinocchio
    from krondyn.validate import pinocchio_plant
    plant = pinocchio_plant(robot)
    dt = T / intervals

    def torque(t, q, qd):
        return Us[:, min(int(t / dt), intervals - 1)]
    t_eval = np.linspace(0.0, T, 201)
    res = krondyn.simulate(plant, torque, (0.0, T), Q_START, np.zeros(n), t_eval=t_eval,
                           max_step=dt / 4)
    return {"robot": robot, "model": model, "X": Xs, "U": Us, "t": np.linspace(0.0, T, intervals + 1),
            "iterations": int(stats["iter_count"]), "status": stats["return_status"], "seconds": seconds,
            "cost": float(sol.value(opti.f)), "limits": (lim_q, lim_qd, lim_tau), "sim": res,
            "goal_error": float(np.abs(res.q[-1] - Q_GOAL).max()),
            "final_speed": float(np.abs(res.qd[-1]).max())}


def figure(out: dict, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res, (lim_q, lim_qd, lim_tau) = out["sim"], out["limits"]
    n = out["U"].shape[0]
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    for i in range(n):
        c = f"C{i}"
        ax[0].plot(res.t, res.q[:, i], color=c, label=f"q{i + 1}")
        ax[0].plot(out["t"], out["X"][i], "o", color=c, ms=2.5)
        ax[1].plot(res.t, res.qd[:, i] / lim_qd[i], color=c)
        ax[2].step(out["t"][:-1], out["U"][i] / lim_tau[i], where="post", color=c)
    ax[0].set(title="q: Pinocchio open loop (lines), NLP nodes (dots)", xlabel="t [s]", ylabel="rad")
    ax[1].set(title="q̇ / velocity limit", xlabel="t [s]", ylim=(-1.05, 1.05))
    ax[2].set(title="τ / torque limit (piecewise constant)", xlabel="t [s]", ylim=(-1.05, 1.05))
    ax[0].legend(fontsize=7, ncol=2)
    fig.suptitle(f"Panda, minimum ∫τᵀτ in {T} s: {out['iterations']} IPOPT iterations, "
                 f"{out['seconds']:.1f} s; goal error on Pinocchio {out['goal_error']:.1e} rad", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--intervals", type=int, default=25)
    ap.add_argument("--figure", metavar="PNG")
    args = ap.parse_args(argv)
    out = solve(intervals=args.intervals)
    print(f"IPOPT: {out['status']}, {out['iterations']} iterations, {out['seconds']:.1f} s "
          f"(compile + solve), cost ∫τᵀτ = {out['cost']:.4f} N²m²s")
    print(f"peak |τ|/limit = {np.abs(out['U'] / out['limits'][2][:, None]).max():.3f}, "
          f"peak |q̇|/limit = {np.abs(out['X'][7:] / out['limits'][1][:, None]).max():.3f}")
    print(f"Pinocchio, open loop: max |q(T) - q_goal| = {out['goal_error']:.2e} rad, "
          f"max |q̇(T)| = {out['final_speed']:.2e} rad/s")
    if args.figure:
        figure(out, args.figure)
        print(f"wrote {args.figure}")
    return 0 if out["goal_error"] < 1e-4 else 1


if __name__ == "__main__":
    raise SystemExit(main())
