"""The stacked contact Jacobians of a legged robot's feet: ``jacobians`` (one kinematic pass) against
one ``jacobian`` call per foot, and against Pinocchio (``computeJointJacobians`` once, then
``getFrameJacobian`` per foot, LOCAL_WORLD_ALIGNED) — Solo12 from example-robot-data, fixed base,
the whole tree, C backend, from Python.

Run: ``python benchmarks/bench_contacts.py`` (about a minute); prints a Markdown table of medians
(µs per call for one state, µs per state for a batch of 1000), interleaved rounds.
"""
from __future__ import annotations

import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

FEET = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]


def _time(f, repeat: int) -> float:
    t0 = time.perf_counter()
    for _ in range(repeat):
        f()
    return (time.perf_counter() - t0) / repeat * 1e6


def main() -> None:
    import pinocchio as pin

    import krondyn
    from test_urdf import example_robot_data
    path = example_robot_data("solo_description/robots/solo12.urdf")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        robot = krondyn.load(path, massless_ok=True)
    model = krondyn.compile(robot, "c", quiet=True)
    pmodel = pin.buildModelFromUrdf(str(path))
    data = pmodel.createData()
    ids = [pmodel.getFrameId(name) for name in FEET]
    LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    rng = np.random.default_rng(0)
    q = rng.uniform(-1, 1, robot.n)
    Q = rng.uniform(-1, 1, (1000, robot.n))
    model.jacobians(q, FEET)            # build the part made on first use

    def pinocchio_one():
        pin.computeJointJacobians(pmodel, data, q)
        pin.updateFramePlacements(pmodel, data)
        return [pin.getFrameJacobian(pmodel, data, i, LWA) for i in ids]

    def pinocchio_batch():
        for x in Q:
            pin.computeJointJacobians(pmodel, data, x)
            pin.updateFramePlacements(pmodel, data)
            for i in ids:
                pin.getFrameJacobian(pmodel, data, i, LWA)

    cases = {
        "one state": {
            "krondyn jacobians (4 feet)": (lambda: model.jacobians(q, FEET), 5000, 1),
            "krondyn jacobian x 4": (lambda: [model.jacobian(q, link=f) for f in FEET], 5000, 1),
            "Pinocchio computeJointJacobians + getFrameJacobian x 4": (pinocchio_one, 5000, 1),
        },
        "batch of 1000": {
            "krondyn jacobians (4 feet)": (lambda: model.jacobians(Q, FEET), 50, 1000),
            "krondyn jacobian x 4": (lambda: [model.jacobian(Q, link=f) for f in FEET], 50, 1000),
            "Pinocchio loop": (pinocchio_batch, 3, 1000),
        },
    }
    rows = {(c, k): [] for c, d in cases.items() for k in d}
    for _ in range(7):
        for c, d in cases.items():
            for k, (f, repeat, per) in d.items():
                rows[(c, k)].append(_time(f, repeat) / per)
    print("| case | candidate | µs (median of 7) |\n|---|---|---|")
    for (c, k), v in rows.items():
        print(f"| {c} | {k} | {statistics.median(v):.2f} |")


if __name__ == "__main__":
    main()
