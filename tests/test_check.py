"""krondyn check: the checks that could fail come first and do fail on a wrong model (a
U that is not Ṁ, an asymmetric sum in eq. 28, a model that disagrees with Pinocchio);
the identities true by construction are labelled so; the output says when and why the
symbolic part is skipped."""
import dataclasses
import io
from contextlib import redirect_stderr, redirect_stdout

import pytest
import symengine as se

import krondyn
from krondyn.cli import main
from krondyn.symbolic.checks import check_model, symbolic_skip_reason

import pinocchio  # noqa: F401  a test dependency: never skipped


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def test_output_puts_the_meaningful_checks_first_and_labels_the_rest():
    code, out, _ = run(["check", "paper-3link", "--states", "4"])
    assert code == 0
    i_real = out.index("Checks that could fail if the model were wrong:")
    i_cons = out.index("True by construction")
    real, cons = out[i_real:i_cons], out[i_cons:]
    for item in ("M positive definite", "M symmetric before mirroring", "U = Mdot (eq. 40) against central finite",
                 "agreement with Pinocchio (M, C qd, g)"):
        assert item in real
    for item in ("M symmetric (upper triangle mirrored)", "Mdot - 2C skew (eq. 55", "(52) equals the Christoffel C",
                 "symbolically (by expansion): Mdot - 2C skew: ok"):
        assert item in cons
    assert "FAILED" not in out


def test_the_output_says_why_the_symbolic_part_is_skipped(tmp_path):
    from krondyn.io.convert import robot_to_urdf
    code, out, _ = run(["check", "puma560", "--quiet", "--states", "3"])
    assert code == 0 and "symbolically: not checked: n = 6 > 4" in out and "numeric checks only" in out
    f = tmp_path / "arm.urdf"                           # a URDF: numbers only, 2 joints
    f.write_text(robot_to_urdf(krondyn.load("planar2r")))
    code, out, _ = run(["check", str(f), "--states", "3"])
    assert code == 0 and "symbolically: not checked: floating-point coefficients" in out


def test_skip_reasons():
    assert symbolic_skip_reason(krondyn.derive(krondyn.load("paper-3link"))) is None
    assert symbolic_skip_reason(krondyn.derive(krondyn.load("paper-3link"), numeric=True)).startswith("floating")
    puma = krondyn.load("puma560")          # its documented quirks do not warn (test_cli_options)
    assert symbolic_skip_reason(krondyn.derive(puma)).startswith("n = 6 > 4")


def test_a_U_that_is_not_Mdot_fails_the_finite_difference_check():
    model = krondyn.derive(krondyn.load("planar2r"))
    good = check_model(model, states=3, symbolic=False)
    assert good.ok and good.Mdot_fd_error < 1e-6
    dyn = model.dynamics
    wrong = dataclasses.replace(model, dynamics=dataclasses.replace(dyn, U=se.ImmutableMatrix(dyn.U * 1.001)))
    bad = check_model(wrong, states=3, symbolic=False)
    assert bad.Mdot_fd_error > 1e-4 and not bad.ok


def test_an_asymmetric_sum_fails_the_check_before_mirroring(monkeypatch):
    from krondyn.symbolic import dynamics
    real = dynamics.inertia_matrix

    def skewed(kin, *, mirror=True):
        M = real(kin, mirror=mirror)
        if not mirror:
            M[0, 1] = M[0, 1] + 1e-3 * se.cos(kin.robot.q[1])
        return M
    monkeypatch.setattr(dynamics, "inertia_matrix", skewed)
    report = check_model(krondyn.derive(krondyn.load("planar2r")), states=3, symbolic=False)
    assert report.raw_symmetric_error > 1e-5 and not report.ok
    assert report.symmetric_error == 0            # the mirrored M hides it: true by construction


def test_disagreement_with_pinocchio_fails(monkeypatch):
    import krondyn.validate as validate
    from krondyn.cli.check import pinocchio_agreement
    robot = krondyn.load("planar2r")
    line, failed = pinocchio_agreement(robot, states=3, seed=0)
    assert not failed and line.endswith("(ok)")
    real = validate.pinocchio_plant
    monkeypatch.setattr(validate, "pinocchio_plant", lambda r: real(r.with_parameters(m2=0.81)))
    line, failed = pinocchio_agreement(robot, states=3, seed=0)
    assert failed and line.endswith("(FAILED)")
