"""LQR about a non-trivial equilibrium of the paper's arm, run on the MuJoCo plant.

At q* = (0.4, −0.7, 1.1) rad the arm is held by τ* = g(q*); the linearisation
ẋ ≈ A (x − x*) + B (τ − τ*) of x = (q, q̇) (krondyn's exact ``linearize``)
has an unstable eigenvalue (the arm falls). An LQR, K from
scipy.linalg.solve_continuous_are, stabilises it: τ = τ* − K (x − x*) drives
MuJoCo's forward dynamics (``mj_forward``, integrated by DOP853) back to x*
from a perturbation of 0.25 rad. For small perturbations ε the nonlinear run
differs from the linear prediction expm((A − BK) t) δx₀ by O(ε²) — a check
that A and B are right.

Run: python examples/lqr_paper_arm.py
"""
import numpy as np
import scipy.linalg

import krondyn
from krondyn.validate import mujoco_plant

Q_STAR = np.array([0.4, -0.7, 1.1])
PERTURBATION = np.array([0.2, -0.15, 0.25, 0.0, 0.0, 0.0])   # rad, rad/s


def design():
    """A, B at the equilibrium, the LQR gain K and the equilibrium (x*, τ*)."""
    robot = krondyn.load("paper-3link")
    model = krondyn.compile(robot)
    n = robot.n
    tau_star = model.g(Q_STAR)
    A, B = model.linearize(Q_STAR, np.zeros(n), tau_star)
    Q = np.diag([100.0] * n + [1.0] * n)
    R = 0.1 * np.eye(n)
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ P)
    return robot, A, B, K, np.concatenate([Q_STAR, np.zeros(n)]), tau_star


def regulate(robot, K, x_star, tau_star, dx0, duration, *, tol=1e-10):
    """τ = τ* − K (x − x*) on the MuJoCo plant from x* + dx0; returns the run and x(t) − x*."""
    n = robot.n
    plant = mujoco_plant(robot)
    controller = lambda t, q, qd: tau_star - K @ (np.concatenate([q, qd]) - x_star)   # noqa: E731
    res = krondyn.simulate(plant, controller, (0.0, duration), x_star[:n] + dx0[:n], dx0[n:], rtol=tol, atol=tol,
                           t_eval=np.linspace(0.0, duration, int(100 * duration) + 1))
    return res, np.column_stack([res.q, res.qd]) - x_star


if __name__ == "__main__":
    robot, A, B, K, x_star, tau_star = design()
    print("open loop: max Re(eig A) =", f"{np.linalg.eigvals(A).real.max():+.3f}",
          "; closed loop: max Re(eig(A - BK)) =", f"{np.linalg.eigvals(A - B @ K).real.max():+.3f}")
    res, dx = regulate(robot, K, x_star, tau_star, PERTURBATION, 3.0)
    dist = np.linalg.norm(dx, axis=1)
    print(f"MuJoCo plant: |x - x*| = {dist[0]:.3f} at t = 0, {dist[100]:.2e} at 1 s, {dist[-1]:.2e} at 3 s; "
          f"max |tau - tau*| = {np.abs(res.tau - tau_star).max():.2f} N m")
    Acl = A - B @ K
    for eps in (1e-2, 1e-3):
        d0 = PERTURBATION * eps / np.abs(PERTURBATION).max()
        res, dx = regulate(robot, K, x_star, tau_star, d0, 1.0, tol=1e-12)
        linear = np.array([scipy.linalg.expm(Acl * t) @ d0 for t in res.t])
        dev = np.abs(dx - linear).max()
        print(f"perturbation {eps:.0e}: max |nonlinear - linear| = {dev:.2e} ({dev / eps**2:.3f} eps^2)")
