"""Controllers and references (krondyn.sim.control), checked on the independent Pinocchio plant.

The Slotine–Li test is the issue's: krondyn's model with a 20 % error in every
mass and inertia drives the true arm (Pinocchio, built from the correct
numbers); feedforward (72) alone drifts by ~1 rad, Slotine–Li tracks to a few
milliradians. Its stability argument is V = ½ sᵀ M s with V̇ = −sᵀ K s, which
holds because Ṁ − 2C is skew: checked along a run, and shown to fail with a C
that has the same C q̇ but is not skew (U − Vᵀ/2 of refs [11, 12]).
"""
import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

import pinocchio  # noqa: F401  (a test dependency, pyproject [test]: no skip)

import krondyn
from engines import symbolic_evaluator
from krondyn.sim.control import (ComputedTorque, CsvReference, Feedforward, PDGravity, ReferenceFileError, SineReference,
                             SlotineLi, read_reference_csv)
from krondyn.sim.integrate import simulate
from compiled import numeric_model
from krondyn.validate import pinocchio_plant


@pytest.fixture(scope="module")
def robot():
    return krondyn.load("paper-3link")


@pytest.fixture(scope="module")
def model(robot):
    return numeric_model(robot)


@pytest.fixture(scope="module")
def plant(robot):
    return pinocchio_plant(robot)


def wrong_robot(robot):
    """Every mass +20 %, link 1's inertias +20 %, links 2 and 3's −20 %."""
    v = robot.values
    changes = {f"m{i}": 1.2 * v[f"m{i}"] for i in (1, 2, 3)}
    for i, f in ((1, 1.2), (2, 0.8), (3, 0.8)):
        for ax in ("xx", "yy", "zz"):
            changes[f"I{i}{ax}"] = f * v[f"I{i}{ax}"]
    return robot.with_parameters(**changes)


# ---------------------------------------------------------------- references

def test_paper_reference_is_eq_73():
    ref = SineReference.paper()
    for t in np.linspace(0, 2, 17):
        w = 2 * np.pi
        q, qd, qdd = ref(t)
        np.testing.assert_allclose(q, [1 - np.cos(w * t), 0.75 * (1 - np.cos(w * t)), 0.5 * (1 - np.cos(w * t))],
                                   rtol=0, atol=1e-15)
        np.testing.assert_allclose(qd, [2 * np.pi * np.sin(w * t), 1.5 * np.pi * np.sin(w * t),
                                        np.pi * np.sin(w * t)], rtol=0, atol=1e-14)
        h = 1e-5
        np.testing.assert_allclose(qdd, (ref(t + h)[1] - ref(t - h)[1]) / (2 * h), rtol=1e-7, atol=1e-6)
    q0, qd0, _ = ref(0.0)
    assert np.all(q0 == 0) and np.all(qd0 == 0)


def _write(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize("blocks, tol, tol_d", [(1, 2e-5, 2e-3), (2, 1e-7, 2e-5), (3, 1e-9, 1e-7)])
def test_csv_reference_interpolates(tmp_path, blocks, tol, tol_d):
    ref = SineReference.paper()
    t = np.linspace(0, 1, 101)
    q, qd, qdd = ref.sample(t)
    cols = [q, qd, qdd][:blocks]
    header = ",".join(["t"] + [f"{p}{j}" for p in ("q", "qd", "qdd")[:blocks] for j in (1, 2, 3)])
    body = "\n".join(",".join(repr(float(x)) for x in row) for row in np.column_stack([t] + cols))
    path = _write(tmp_path / "ref.csv", f"# a comment\n{header}\n\n{body}\n")
    csv = read_reference_csv(path, n=3)
    assert isinstance(csv, CsvReference) and csv.n == 3 and csv.t_end == 1.0
    for s in np.linspace(0.1, 0.9, 7):
        got, want = csv(s), ref(s)
        np.testing.assert_allclose(got[0], want[0], rtol=0, atol=tol)
        np.testing.assert_allclose(got[1], want[1], rtol=0, atol=tol_d)
    with pytest.raises(krondyn.KrondynError, match="covers t = 0 … 1"):
        csv(1.5)


@pytest.mark.parametrize("text, where", [
    ("t,q1,q2\n0,0,0\n0.1,abc,0\n", "line 3, column 2 (q1): 'abc' is not a number"),
    ("t,q1,q2\n0,0,0\n0.1,nan,0\n", "line 3, column 2 (q1): 'nan' is not a number"),
    ("t,q1,q2\n0,0,0\n0.1,1e999,0\n", "line 3, column 2 (q1): '1e999' is out of range"),
    ("t,q1,q2\n0,0,0\n0.1,2*pi,0\n", "line 3, column 2 (q1): '2*pi' is not a number"),
    ("t,q1,q2\n0,0,0\n0.1,0\n", "line 3: expected 3 values"),
    ("t,q1,q2\n0,0,0\n0,1,1\n", "line 3, column 1 (t): time 0 does not increase"),
    ("time,q1,q2\n0,0,0\n", "line 1, column 1: unknown column 'time'"),
    ("q1,q2\n0,0\n", "line 1: the header has no column t"),
    ("t,q1,x2\n0,0,0\n1,1,1\n", "line 1, column 3: unknown column 'x2'"),
    ("t,q1,q3\n0,0,0\n1,1,1\n", "the q columns do not match q1..q2: the header lacks q2"),
    ("t,q1,q2,qd1\n0,0,0,0\n1,1,1,1\n", "the qd columns do not match q1..q2: the header lacks qd2"),
    ("t,q1,q2,q1\n0,0,0,0\n1,1,1,1\n", "line 1, column 4: column 'q1' appears twice"),
    ("t,q1,q2\n0,0,0\n", "need at least two samples"),
    ("# nothing\n", "no header line"),
    ("t,q1\n0,0\n1,1\n", "line 1: 1 joints in the run (q1..q1), the robot has 2"),
])
def test_csv_errors_name_file_line_column(tmp_path, text, where):
    path = _write(tmp_path / "bad.csv", text)
    with pytest.raises(ReferenceFileError) as info:
        read_reference_csv(path, n=2)
    assert str(info.value).startswith(str(path)) and where in str(info.value), str(info.value)


def test_missing_csv_is_an_error(tmp_path):
    with pytest.raises(ReferenceFileError, match="cannot read"):
        read_reference_csv(tmp_path / "none.csv")


# ---------------------------------------------------------------- controllers

def test_controllers_are_frozen_and_check_arguments(model):
    ref = SineReference.paper()
    c = SlotineLi(model, ref, lam=[5, 6, 7], k=np.eye(3))
    assert c.lam[1][1] == 6.0 and c.k[0][0] == 1.0
    with pytest.raises(AttributeError):
        c.k = 3
    with pytest.raises(krondyn.KrondynError, match="kp: expected a number, 3 numbers or an 3×3 matrix"):
        ComputedTorque(model, ref, kp=[1, 2])
    with pytest.raises(krondyn.KrondynError, match="reference: has 2 joints"):
        PDGravity(model, SineReference((1.0, 1.0)))


def test_feedforward_is_eq_72(model, plant):
    """τ of eq. (72) equals the inverse dynamics of the true arm along the reference."""
    ref = SineReference.paper()
    ff = Feedforward(model, ref)
    for t in (0.0, 0.13, 0.77, 1.5):
        q, qd, qdd = ref(t)
        np.testing.assert_allclose(ff(t, None, None), plant.tau(q, qd, qdd), rtol=1e-11, atol=1e-12)


def test_computed_torque_converges_from_an_offset(model, plant):
    ref = SineReference.paper()
    ct = ComputedTorque(model, ref, kp=100.0, kd=20.0)
    res = simulate(plant, ct, (0, 1.5), [0.2, -0.2, 0.1], [0, 0, 0], rtol=1e-10, atol=1e-10,
                   t_eval=np.linspace(0, 1.5, 151))
    e = np.abs(res.q - ref.sample(res.t)[0])
    assert res.success and e[0].max() == pytest.approx(0.2)
    # exact model: e'' + 20 e' + 100 e = 0, e(t) = (e0 + 10 e0 t) exp(-10 t)
    t = res.t[-1]
    assert e[-1].max() == pytest.approx(0.2 * (1 + 10 * t) * np.exp(-10 * t), rel=1e-6)


def test_pd_gravity_regulates_to_a_set_point(robot, model, plant):
    target = np.array([0.5, -0.4, 0.8])
    const = CsvReference(t=(0.0, 10.0), q=(tuple(target), tuple(target)), qd=((0, 0, 0), (0, 0, 0)))
    pd = PDGravity(model, const, kp=20.0, kd=2.0)
    res = simulate(plant, pd, (0, 6.0), np.zeros(3), np.zeros(3), rtol=1e-9, atol=1e-9,
                   t_eval=np.linspace(0, 6, 61))
    assert res.success
    assert np.abs(res.q[-1] - target).max() < 1e-4
    assert np.abs(res.q[0] - target).max() == pytest.approx(0.8)


def test_slotine_li_tracks_under_20_percent_parameter_error(robot, plant):
    """The issue's test: 20 % model error; the true arm is Pinocchio's."""
    wrong = numeric_model(wrong_robot(robot))
    ref = SineReference.paper()
    t = np.linspace(0, 2, 201)
    errors = {}
    for ctrl in (Feedforward(wrong, ref), SlotineLi(wrong, ref, lam=10.0, k=20.0)):
        res = simulate(plant, ctrl, (0, 2), np.zeros(3), np.zeros(3), rtol=1e-8, atol=1e-8, t_eval=t)
        assert res.success
        errors[ctrl.name] = np.abs(res.q - ref.sample(res.t)[0]).max(axis=1)
    ff, sl = errors["feedforward"], errors["slotine-li"]
    assert ff.max() > 0.3                       # open loop drifts
    assert ff[-100:].max() > 0.3                # and does not come back
    assert sl.max() < 1e-2                      # Slotine–Li tracks
    assert sl.max() * 50 < ff.max()


K = 0.5


def _lyapunov_run(model, C_of, robot):
    """V = ½ sᵀ M s and ∫ sᵀ K s along a Slotine–Li run whose C is C_of(q, qd)."""
    class WithC:
        n = model.n

        def M(self, q):
            return model.M(q)

        def g(self, q):
            return model.g(q)

        def C(self, q, qd):
            return C_of(q, qd)

    ref = SineReference.paper()
    sl = SlotineLi(WithC(), ref, lam=3.0, k=K)
    t = np.linspace(0, 1.0, 2001)
    res = simulate(model, sl, (0, 1.0), [0.3, -0.2, 0.4], [0.5, 0.5, -0.5], rtol=1e-12, atol=1e-12, t_eval=t)
    assert res.success
    s = np.array([sl.sliding(tk, q, qd)[2] for tk, q, qd in zip(res.t, res.q, res.qd)])
    V = 0.5 * np.einsum("ni,nij,nj->n", s, model.M(res.q), s)
    dissipated = cumulative_simpson(K * np.einsum("ni,ni->n", s, s), x=res.t, initial=0.0)
    return V, dissipated


def test_slotine_li_lyapunov_identity_rests_on_skew_symmetry(robot, model):
    """Exact model: V(t) − V(0) = −∫ sᵀ K s dt. With C' = U − Vᵀ/2 (same C q̇, not skew) it fails."""
    V, dis = _lyapunov_run(model, model.C, robot)
    assert np.abs(V - V[0] + dis).max() <= 1e-7 * V[0]
    assert V[-1] < 0.5 * V[0]
    ev = symbolic_evaluator(krondyn.derive(robot, numeric=True))
    V2, dis2 = _lyapunov_run(model, lambda q, qd: ev(q, qd)["C_factor"], robot)
    assert np.abs(V2 - V2[0] + dis2).max() > 1e-3 * V2[0]


def test_friction_compensation_is_opt_in():
    class Stub:                       # M = 2·1, C = 0, g = 1, friction = 0.5 q̇ (checks the algebra only)
        n = 2

        def M(self, q):
            return 2 * np.eye(2)

        def C(self, q, qd):
            return np.zeros((2, 2))

        def g(self, q):
            return np.ones(2)

        def friction(self, qd):
            return 0.5 * np.asarray(qd)

    ref = SineReference((1.0, 0.5))
    q, qd = np.array([0.1, 0.2]), np.array([1.0, -2.0])
    q_r, qd_r, qdd_r = ref(0.3)
    m = Stub()
    np.testing.assert_allclose(Feedforward(m, ref)(0.3, q, qd), 2 * qdd_r + 1)
    np.testing.assert_allclose(Feedforward(m, ref, friction=True)(0.3, q, qd), 2 * qdd_r + 1 + 0.5 * qd_r)
    for cls in (ComputedTorque, PDGravity, SlotineLi):
        plain, comp = cls(m, ref), cls(m, ref, friction=True)
        np.testing.assert_allclose(comp(0.3, q, qd) - plain(0.3, q, qd), 0.5 * qd)
