"""Point-to-point motion of the paper's 3-link arm by gradient-based shooting in JAX.

The torque is piecewise constant over K steps of RK4 (a ``jax.lax.scan``
over krondyn's forward dynamics, ``backend="jax"``); the loss

    L(u) = dt Σ |u_k|² / τ₀²  +  w_q |q(T) − q_goal|²  +  w_v |q̇(T)|²

is minimised by L-BFGS (scipy) with its gradient from ``jax.grad`` through all
K steps. The optimal torques are then replayed open loop on krondyn's C model
by ``krondyn.simulate`` (DOP853, rtol 1e-10) as a check of the rollout.

Run: ``python examples/jax_paper_arm.py [--figure docs/optimal-control-paper-arm.png]``
(needs ``pip install 'krondyn[jax]'``).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import krondyn

T = 1.0
Q_START = np.zeros(3)
Q_GOAL = np.array([1.2, -0.8, 0.6])


def solve(*, steps: int = 100, maxiter: int = 400) -> dict:
    """Optimise the torques; return them, the rollout, iterations and wall time."""
    import jax
    import jax.numpy as jnp
    from scipy.optimize import minimize

    jax.config.update("jax_enable_x64", True)
    robot = krondyn.load("paper-3link")
    model = krondyn.compile(robot, backend="jax", quiet=True)
    n, dt = robot.n, T / steps
    tau0 = float(np.abs(np.asarray(model.g(Q_GOAL))).max())       # torque scale
    w_q, w_v = 1e4, 1e3

    def f(x, u):
        return jnp.concatenate([x[n:], model.qdd(x[:n], x[n:], u)])

    def rk4(x, u):
        k1 = f(x, u)
        k2 = f(x + dt / 2 * k1, u)
        k3 = f(x + dt / 2 * k2, u)
        k4 = f(x + dt * k3, u)
        return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    def rollout(U):
        def step(x, u):
            y = rk4(x, u)
            return y, y
        x0 = jnp.concatenate([jnp.asarray(Q_START), jnp.zeros(n)])
        xT, xs = jax.lax.scan(step, x0, U)
        return xT, jnp.concatenate([x0[None], xs])

    def loss(z):
        U = z.reshape(steps, n) * tau0
        xT, _ = rollout(U)
        return (dt * jnp.sum(U ** 2) / tau0 ** 2 + w_q * jnp.sum((xT[:n] - Q_GOAL) ** 2)
                + w_v * jnp.sum(xT[n:] ** 2))

    value_and_grad = jax.jit(jax.value_and_grad(loss))
    t0 = time.perf_counter()
    z0 = np.tile(np.asarray(model.g(Q_START)) / tau0, steps)
    value_and_grad(z0)                                              # trace + compile once
    t_compile = time.perf_counter() - t0

    def fun(z):
        v, g = value_and_grad(z)
        return float(v), np.asarray(g, dtype=float)
    t1 = time.perf_counter()
    opt = minimize(fun, z0, jac=True, method="L-BFGS-B", options={"maxiter": maxiter, "gtol": 1e-9})
    t_opt = time.perf_counter() - t1
    U = opt.x.reshape(steps, n) * tau0
    xT, xs = (np.asarray(a) for a in jax.jit(rollout)(U))

    # replay open loop on the C backend, integrated by DOP853
    c_model = krondyn.compile(robot, quiet=True)

    def torque(t, q, qd):
        return U[min(int(t / dt), steps - 1)]
    sim = krondyn.simulate(c_model, torque, (0.0, T), Q_START, np.zeros(n), t_eval=np.linspace(0, T, 201),
                           max_step=dt / 4)
    return {"U": U, "X": xs, "t": np.linspace(0.0, T, steps + 1), "iterations": int(opt.nit),
            "evaluations": int(opt.nfev), "message": str(opt.message), "compile_seconds": t_compile,
            "seconds": t_opt, "loss": float(opt.fun), "goal_error": float(np.abs(xT[:n] - Q_GOAL).max()),
            "final_speed": float(np.abs(xT[n:]).max()), "sim": sim,
            "sim_vs_rollout": float(np.abs(sim.q[-1] - xT[:n]).max()),
            "value_and_grad": value_and_grad, "loss_fn": loss, "z": opt.x}


def figure(out: dict, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    sim = out["sim"]
    for i in range(out["U"].shape[1]):
        ax[0].plot(sim.t, sim.q[:, i], color=f"C{i}", label=f"q{i + 1} (C model, DOP853)")
        ax[0].plot(out["t"][::5], out["X"][::5, i], "o", ms=3, color=f"C{i}")
        ax[0].axhline(Q_GOAL[i], color=f"C{i}", lw=0.6, ls=":")
        ax[1].step(out["t"][:-1], out["U"][:, i], where="post", color=f"C{i}", label=f"τ{i + 1}")
    ax[0].set(title="q: JAX RK4 rollout (dots), replay open loop (lines)", xlabel="t [s]", ylabel="rad")
    ax[1].set(title="optimal torques", xlabel="t [s]", ylabel="N m")
    ax[0].legend(fontsize=7)
    ax[1].legend(fontsize=7)
    fig.suptitle(f"paper-3link, gradient shooting through {len(out['U'])} RK4 steps: {out['iterations']} L-BFGS "
                 f"iterations, {out['seconds']:.1f} s (+ {out['compile_seconds']:.1f} s jit); goal error "
                 f"{out['goal_error']:.1e} rad", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--figure", metavar="PNG")
    args = ap.parse_args(argv)
    out = solve(steps=args.steps)
    print(f"L-BFGS: {out['message']}; {out['iterations']} iterations, {out['evaluations']} loss+gradient "
          f"evaluations, {out['seconds']:.2f} s (jit: {out['compile_seconds']:.1f} s)")
    print(f"max |q(T) - q_goal| = {out['goal_error']:.2e} rad, max |q̇(T)| = {out['final_speed']:.2e} rad/s; "
          f"open-loop replay on the C model differs from the rollout by {out['sim_vs_rollout']:.1e} rad")
    if args.figure:
        figure(out, args.figure)
        print(f"wrote {args.figure}")
    return 0 if out["goal_error"] < 1e-2 else 1


if __name__ == "__main__":
    raise SystemExit(main())
