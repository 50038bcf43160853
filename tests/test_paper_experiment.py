"""The paper's Section 5 experiment (krondyn paper) and the ``krondyn simulate`` command.

The full 2 s run drives Pinocchio and MuJoCo (both built in krondyn.validate
from the robot description, checked against krondyn in test_plants.py) open
loop with krondyn's feedforward torques (72) along (73): the tracking error
must stay within 1e-10 rad on both. The errors are measured here again from
the written results against the reference (73) written out in the test.
"""
import json
from pathlib import Path

import numpy as np
import pytest

import matplotlib  # noqa: F401  test dependencies (pyproject [test]): never skipped
import mujoco  # noqa: F401
import pinocchio  # noqa: F401

import krondyn
import krondyn.experiments.paper as paper
from krondyn.cli import main



def _png(path):
    from matplotlib.image import imread
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    img = imread(path)
    assert img.shape[0] > 300 and img.shape[1] > 500
    assert img[..., :3].std() > 0.05            # not a blank canvas


def test_paper_run_tracks_within_1e_10_on_both_plants(tmp_path):
    result = paper.run(tmp_path, quiet=True)
    data = json.loads((tmp_path / "results.json").read_text())
    err = data["max_tracking_error"]
    assert err["pinocchio"] <= 1e-10 and err["mujoco"] <= 1e-10
    assert err["mujoco_rk4"] <= 1e-10 and err["krondyn"] <= 1e-10
    assert err["mujoco_rk4_hold"] > 1e-4               # torque held per step: 1st order, as reported
    # recompute from the runs against (73) written out here
    t = result.results["pinocchio"].t
    assert t[0] == 0 and t[-1] == pytest.approx(2.0)
    w = 2 * np.pi
    q_r = np.column_stack([1 - np.cos(w * t), 0.75 * (1 - np.cos(w * t)), 0.5 * (1 - np.cos(w * t))])
    for key in ("pinocchio", "mujoco"):
        e = np.abs(result.results[key].q - q_r).max()
        assert e == pytest.approx(err[key], rel=1e-6, abs=1e-15)
    # Figure 5's torques are the true arm's inverse dynamics along (73) (Pinocchio RNEA)
    from krondyn.validate import pinocchio_plant
    plant = pinocchio_plant(krondyn.load("paper-3link"))
    res = result.results["pinocchio"]
    from krondyn.sim.control import SineReference
    q, qd, qdd = SineReference.paper().sample(res.t[::50])
    np.testing.assert_allclose(res.tau[::50], plant.tau(q, qd, qdd), rtol=1e-10, atol=1e-10)
    report = (tmp_path / "report.md").read_text()
    for needle in ("## Tracking error per plant", "`pinocchio`", "`mujoco`", "`mujoco_rk4`",
                   "integrated by DOP853", "MuJoCo's own stepping", "## The closed-form model",
                   "$$ M_{11} =", "$$ g_{2} =", "## Errata", "torques.png", "tracking.png"):
        assert needle in report, needle
    errata = paper.errata_section()
    assert errata.strip() in report
    _png(tmp_path / "torques.png")
    _png(tmp_path / "tracking.png")
    assert data["model_agreement_relative"]["mujoco"]["M"] < 1e-12


def test_errata_section_is_verbatim_or_says_missing(tmp_path):
    """The report's errata come from package data (an installed wheel has no docs/), which
    must be docs/errata.md verbatim."""
    docs = (Path(__file__).parents[1] / "docs" / "errata.md").read_text(encoding="utf-8")
    assert paper.errata_section() == docs.rstrip() + "\n"
    assert "missing" in paper.errata_section(tmp_path / "nope.md")
    (tmp_path / "e.md").write_text("| eq | printed | correct |\n|---|---|---|\n| (67) | 2 | 1 |\n")
    assert paper.errata_section(tmp_path / "e.md") == "| eq | printed | correct |\n|---|---|---|\n| (67) | 2 | 1 |\n"


def test_paper_experiment_uses_the_closed_form_model(monkeypatch):
    """The feedforward torques come from method="closed-form" (the paper's (52) path)."""
    seen = []
    real = paper.numeric_model

    def spy(robot, **kw):
        seen.append(kw.get("method"))
        return real(robot, **kw)
    monkeypatch.setattr(paper, "numeric_model", spy)
    run = paper.experiment(duration=0.01, plants=("pinocchio",))
    assert seen == ["closed-form"]
    assert run.errors["pinocchio"] < paper.TARGET


def test_cli_paper_short_run(tmp_path, capsys):
    out = tmp_path / "paper"
    assert main(["paper", "--output", str(out), "--duration", "0.25", "--quiet"]) == 0
    data = json.loads((out / "results.json").read_text())
    assert set(data["max_tracking_error"]) >= {"pinocchio", "mujoco"}
    assert data["max_tracking_error"]["pinocchio"] <= 1e-10 and data["max_tracking_error"]["mujoco"] <= 1e-10
    assert {p.name for p in out.iterdir()} == {"report.md", "torques.png", "tracking.png", "results.json"}
    assert "pinocchio" in capsys.readouterr().out


def _sim(tmp_path, *extra):
    out = tmp_path / "sim"
    try:
        code = main(["simulate", *extra, "--output", str(out), "--quiet"])
    except SystemExit as exc:          # an option refused while parsing (exit status 2)
        code = exc.code
    return code, out


def test_cli_simulate_slotine_li_on_pinocchio(tmp_path, capsys):
    code, out = _sim(tmp_path, "paper-3link", "--controller", "slotine-li", "--duration", "0.5",
                     "--plant", "pinocchio", "--q0", "0.1,0,0", "--rtol", "1e-8", "--atol", "1e-8")
    assert code == 0
    assert {p.name for p in out.iterdir()} == {"q.png", "error.png", "torque.png", "run.csv", "summary.json"}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] and summary["plant"] == "pinocchio" and summary["controller"] == "slotine-li"
    lines = (out / "run.csv").read_text().splitlines()
    assert lines[:3] == ["# krondyn run", "# robot: paper-3link", "# joints: link1, link2, link3"]
    rows = np.loadtxt(out / "run.csv", delimiter=",", comments="#", skiprows=4)
    header = lines[3].split(",")
    assert rows.shape == (501, len(header)) and header[:4] == ["t", "q1", "q2", "q3"]
    assert {"qd1", "qdd1", "tau1", "q_r1", "e1", "energy"} <= set(header)
    e1 = rows[:, header.index("e1")]
    assert abs(e1[0] + 0.1) < 1e-12 and abs(e1[-1]) < 0.01
    e = rows[:, [header.index(f"e{j}") for j in (1, 2, 3)]]
    assert max(summary["max_abs_error"]) == pytest.approx(np.abs(e).max(), rel=1e-12)
    for name in ("q.png", "error.png", "torque.png"):
        assert (out / name).read_bytes()[:4] == b"\x89PNG"
    assert "max |e|" in capsys.readouterr().out


def test_cli_simulate_csv_reference_on_mujoco(tmp_path):
    t = np.linspace(0, 0.4, 41)
    q = np.column_stack([0.3 * t ** 2, -0.2 * t ** 2, 0.1 * t])
    ref = tmp_path / "ref.csv"
    ref.write_text("t,q1,q2,q3\n" + "\n".join(",".join(f"{x:.17g}" for x in row)
                                             for row in np.column_stack([t, q])) + "\n")
    code, out = _sim(tmp_path, "paper-3link", "--controller", "computed-torque", "--reference", str(ref),
                     "--duration", "0.4", "--plant", "mujoco")
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] and max(summary["max_abs_error"]) < 1e-3


def test_cli_simulate_errors(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,q1,q2,q3\n0,0,0,0\n0.1,0,x,0\n")
    code, _ = _sim(tmp_path, "paper-3link", "--controller", "feedforward", "--reference", str(bad))
    assert code == 2 and f"{bad}: line 3, column 3 (q2): 'x' is not a number" in capsys.readouterr().err
    code, _ = _sim(tmp_path, "paper-3link", "--controller", "feedforward", "--duration", "-1")
    assert code == 2 and "--duration" in capsys.readouterr().err
    code, _ = _sim(tmp_path, "paper-3link", "--controller", "bang-bang")
    assert code == 2 and "--controller" in capsys.readouterr().err


def test_cli_simulate_mujoco_puma_says_what_it_cannot_take(tmp_path, capsys):
    code, _ = _sim(tmp_path, "puma560", "--controller", "pd-gravity", "--duration", "0.05", "--plant", "mujoco")
    err = capsys.readouterr().err
    assert code == 2 and "MuJoCo cannot take this robot as it is" in err and "link 1" in err
    code, out = _sim(tmp_path, "puma560", "--controller", "pd-gravity", "--duration", "0.05", "--plant", "mujoco",
                     "--regularize")
    err = capsys.readouterr().err
    assert code == 0 and "MuJoCo plant regularised: link 1" in err
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["regularization"]) == 2 and summary["regularization_effect"]["M"] > 0
