"""The Panda's tool tracks a Cartesian circle: task-space inverse dynamics on the Pinocchio plant.

The controller (krondyn.sim.taskspace) uses krondyn's compiled model — M, C, g
and the tool's fk, Jacobian and J̇q̇ — and drives Pinocchio's ABA, integrated
by DOP853. The circle (radius 0.1 m, period 2 s, horizontal) starts 2 cm
above the tool, so the run begins with a transient; with an exact model the
error obeys ë + Kd ė + Kp e = 0, here e(t) = e(0) (1 + 10 t) exp(−10 t), and
then stays at the integrator's tolerance. The position (3 rows) is tracked;
the 4 redundant joints are damped in the task's null space.

Run: python examples/opspace_panda.py [FIGURE.png]
"""
import sys

import numpy as np

import krondyn
from krondyn.sim.taskspace import CartesianCircle, TaskSpaceInverseDynamics, tool_positions
from krondyn.validate import pinocchio_plant

Q_READY = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
OFFSET = np.array([0.0, 0.0, 0.02])          # the circle starts 2 cm above the tool
KP, KD = 100.0, 20.0                          # critically damped at 10 rad/s


def track(duration=4.0, samples_per_s=200):
    """Run the circle on the Pinocchio plant; returns the run, the reference and the tool errors."""
    robot = krondyn.load("panda")
    model = krondyn.compile(robot)
    x0 = model.fk(Q_READY, link="tool")[:3, 3]
    reference = CartesianCircle.through(x0 + OFFSET, radius=0.1, period=2.0, ramp=0.5)
    controller = TaskSpaceInverseDynamics(model, reference, kp=KP, kd=KD, null_kd=10.0)
    t_eval = np.linspace(0.0, duration, int(duration * samples_per_s) + 1)
    res = krondyn.simulate(pinocchio_plant(robot), controller, (0.0, duration), Q_READY, np.zeros(7),
                           rtol=1e-10, atol=1e-10, t_eval=t_eval)
    e = reference.sample(res.t)[0] - tool_positions(model, res.q)
    w = np.sqrt(KP)
    predicted = np.linalg.norm(OFFSET) * (1 + w * res.t) * np.exp(-w * res.t)
    return res, reference, np.linalg.norm(e, axis=1), predicted


def plot(res, error, predicted, path):
    """|e(t)| against the closed form, log scale."""
    from krondyn.experiments.paper import pyplot, save_figure
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.8))
    ax.semilogy(res.t, np.maximum(error, 1e-16), lw=1.3, label="|x_d − x|, Pinocchio plant")
    ax.semilogy(res.t, predicted, "k--", lw=1, label="e(0) (1 + 10 t) exp(−10 t)")
    ax.set_ylim(1e-14, 0.1)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("tool-position error (m)")
    ax.set_title("Panda, task-space inverse dynamics: circle r = 0.1 m, T = 2 s")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


if __name__ == "__main__":
    res, reference, error, predicted = track()
    settled = res.t >= 2.0
    print(f"{res.message}; {len(res.t)} samples, {res.wall_time:.2f} s")
    print(f"tool-position error: start {error[0]:.3e} m, max after 2 s {error[settled].max():.3e} m")
    print(f"max |error - closed form| {np.abs(error - predicted).max():.3e} m")
    print(f"max |qd| {np.abs(res.qd).max():.3f} rad/s, max |tau| {np.abs(res.tau).max():.2f} N m")
    if len(sys.argv) > 1:
        plot(res, error, predicted, sys.argv[1])
        print(f"wrote {sys.argv[1]}")
