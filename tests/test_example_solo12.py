"""examples/solo12_standing.py — Solo12 on four point contacts, whole-body inverse dynamics in the
contact-constrained dynamics — on shortened runs, against values computed here:

* the example as a program (a subprocess, ``--json``): its KKT solutions agree with Pinocchio's
  ``constraintDynamics`` (1e-9), the errors follow the closed form, the feet stay put, the forces
  stay inside the friction pyramids; held static, the feet carry the weight: Σ fz = m g with m
  from ``pinocchio.computeTotalMass`` of Pinocchio's own model of the URDF and krondyn's
  standard gravity 9.80665 m/s²;
* the run (in process): Pinocchio's centroidal momentum rate (``computeCentroidalMomentumTimeVariation``
  at the run's q, v, v̇) equals the contact wrench about Pinocchio's centre of mass plus m g, with
  the feet placed by Pinocchio's frames — independent of krondyn's ``centroidal_map``;
* the contact-force QP where the minimum-norm forces leave a pyramid (a sideways push): SLSQP's
  forces balance the base and sit inside every pyramid.
"""
from __future__ import annotations

import json
import runpy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

ROOT = Path(__file__).parents[1]
EXAMPLE = ROOT / "examples" / "solo12_standing.py"
G = 9.80665


@pytest.fixture(scope="module")
def ex():
    module = runpy.run_path(str(EXAMPLE))
    try:
        module["solo12_urdf"]()
    except SystemExit as exc:
        pytest.skip(str(exc))
    return module


def run_example(tmp_path, *args):
    out = tmp_path / "summary.json"
    proc = subprocess.run([sys.executable, str(EXAMPLE), *args, "--json", str(out)], capture_output=True,
                          text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return json.loads(out.read_text()), proc.stdout


def pinocchio_model(ex):
    model = pin.buildModelFromUrdf(str(ex["solo12_urdf"]()), pin.JointModelFreeFlyer())
    model.gravity.linear = np.array([0.0, 0.0, -G])
    return model


def test_the_example_agrees_with_pinocchio_and_tracks(ex, tmp_path):
    s, out = run_example(tmp_path, "--duration", "0.5")
    assert "KKT vs Pinocchio" in out and "friction-pyramid margin" in out
    assert s["pinocchio_states"] == 5
    assert s["pinocchio_constraint_dynamics_dev"] < 1e-9          # measured 7.1e-13
    assert s["pinocchio_kkt_dev"] < 1e-9                          # measured 1.3e-13
    assert abs(s["mass_kg"] - pin.computeTotalMass(pinocchio_model(ex))) < 1e-12
    assert s["max_error_minus_closed_form"] < 1e-9                # measured 1.2e-11
    assert 5e-3 < s["max_height_error_m"] < 1e-2                  # the transient: ė(0)/(ω e) = 6.9 mm
    assert s["max_off_axis_base_motion"] < 1e-9 and s["max_foot_drift_m"] < 1e-9
    assert s["centroidal_rate_identity_dev"] < 1e-9
    assert s["controller_vs_plant_vdot"] < 1e-9 and s["controller_vs_plant_force_N"] < 1e-9
    assert s["min_normal_force_N"] > 1.0 and s["friction_pyramid_margin_N"] > 0.5
    assert s["max_tangential_over_normal"] < s["mu"]
    assert s["max_abs_base_wrench"] == 0.0 and s["qp_solves"] == 0


def test_standing_still_the_feet_carry_the_weight(ex, tmp_path):
    s, _ = run_example(tmp_path, "--duration", "0.2", "--static")
    weight = pin.computeTotalMass(pinocchio_model(ex)) * G
    assert s["static"] and abs(s["weight_N"] - weight) < 1e-12
    for total in s["sum_fz_N"]:                                    # at t = 0 and at the end
        assert abs(total - weight) < 1e-9 * weight
    assert s["max_abs_sum_fz_minus_weight_N"] < 1e-9 * weight
    assert s["max_height_error_m"] < 1e-12 and s["max_roll_error_rad"] < 1e-12
    assert s["pinocchio_constraint_dynamics_dev"] < 1e-9


def test_the_centroidal_momentum_rate_by_pinocchio(ex):
    run = ex["stand"](duration=0.3, samples_per_s=50)
    res, forces = run["result"], run["forces"]
    model = pinocchio_model(ex)
    data = model.createData()
    m = pin.computeTotalMass(model)
    ids = [model.getFrameId(foot) for foot in ex["FEET"]]
    worst = 0.0
    for q, v, a, f in zip(res.q, res.qd, res.qdd, forces):
        dh = pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)
        c = data.com[0].copy()
        pin.updateFramePlacements(model, data)
        feet = np.array([data.oMf[i].translation for i in ids])
        wrench = np.concatenate([f.sum(axis=0) + m * model.gravity.linear, np.cross(feet - c, f).sum(axis=0)])
        worst = max(worst, np.abs(np.concatenate([dh.linear, dh.angular]) - wrench).max())
    assert worst < 1e-9                                            # measured ~1e-14
    assert np.abs(forces[:, :, 2]).min() > 1.0


def test_the_force_qp_when_the_minimum_norm_forces_slip(ex):
    from krondyn.lie import skew
    feet = np.array([[0.19, 0.15, 0.0], [0.19, -0.15, 0.0], [-0.19, 0.15, 0.0], [-0.19, -0.15, 0.0]])
    c = np.array([0.0, 0.0, 0.22])
    # the base's rows: total force and moment about c, b a strong sideways push on a light load
    A = np.hstack([np.vstack([np.eye(3), skew(p - c)]) for p in feet])
    b = np.array([6.0, 1.0, 24.5, 0.3, -0.2, 0.1])
    f0 = A.T @ np.linalg.solve(A @ A.T, b)
    assert ex["pyramid_margins"](f0, 0.25).min() < 0                 # the minimum-norm forces slip
    f, used_qp = ex["distribute"](A, b, 0.25)
    assert used_qp
    assert np.abs(A @ f - b).max() < 1e-8
    assert ex["pyramid_margins"](f, 0.25).min() > -1e-8
    assert f @ f >= f0 @ f0                     # the QP's optimum costs at least the unconstrained one
    f1, used = ex["distribute"](A, np.array([0.0, 0.0, 24.5, 0.0, 0.0, 0.0]), 0.25)
    assert not used and abs(f1[2::3].sum() - 24.5) < 1e-12


def test_without_example_robot_data_one_line(monkeypatch):
    import importlib.metadata

    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)
    module = runpy.run_path(str(EXAMPLE))
    monkeypatch.setattr(importlib.metadata, "distribution", missing)
    monkeypatch.setitem(sys.modules, "example_robot_data", None)      # import fails
    with pytest.raises(SystemExit) as exc:
        module["solo12_urdf"]()
    message = str(exc.value)
    assert "\n" not in message and "example-robot-data" in message and "pip install" in message
