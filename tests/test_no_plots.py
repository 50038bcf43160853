"""Without matplotlib, and with --no-plots: the commands write everything else and say which plots
they skipped; commands whose output is a picture refuse before any work.

matplotlib is made unimportable in a subprocess by a ``sitecustomize`` shim on PYTHONPATH
(``sys.modules['matplotlib'] = None``: ``import matplotlib`` raises ImportError). The results
written without it are compared with the same commands run with matplotlib installed.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def shim(tmp_path_factory):
    d = tmp_path_factory.mktemp("no_matplotlib")
    (d / "sitecustomize.py").write_text("import sys\nsys.modules['matplotlib'] = None\n")
    return d


def krondyn(args, cwd, shim=None):
    path = ([str(shim)] if shim else []) + [str(ROOT)]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(path))
    res = subprocess.run([sys.executable, "-m", "krondyn", *map(str, args)], capture_output=True, text=True,
                         cwd=cwd, env=env, timeout=600)
    return res.returncode, res.stdout, res.stderr


def test_the_shim_hides_matplotlib(shim, tmp_path):
    res = subprocess.run([sys.executable, "-c", "import matplotlib"], capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=str(shim)))
    assert res.returncode != 0 and "import of matplotlib halted" in res.stderr


@pytest.fixture(scope="module")
def trajectory(tmp_path_factory):
    d = tmp_path_factory.mktemp("traj")
    code, _, err = krondyn(["excite", "paper-3link", "--duration", "4", "--harmonics", "2", "--time-limit", "3",
                            "--random", "5", "--output", d / "traj.csv", "--quiet"], d)
    assert code == 0, err
    return d / "traj.csv"


def _simulate(out, trajectory, shim=None, *extra):
    return krondyn(["simulate", "paper-3link", "--controller", "computed-torque", "--reference", trajectory,
                    "--duration", "4", "--sample", "0.01", "--output", out, "--quiet", *extra], out.parent, shim)


@pytest.mark.slow
def test_simulate_and_identify_without_matplotlib_write_everything_else(shim, trajectory, tmp_path):
    code, out, err = _simulate(tmp_path / "sim", trajectory, shim)
    assert code == 0, err
    assert sorted(p.name for p in (tmp_path / "sim").iterdir()) == ["run.csv", "summary.json"]
    assert "skipped the plots q.png, error.png, torque.png" in err and "pip install 'krondyn[plot]'" in err
    assert "wrote " in out and "q.png" not in out
    # the same run with matplotlib: the same numbers, and the plots
    code, _, err2 = _simulate(tmp_path / "sim2", trajectory)
    assert code == 0, err2
    assert {"q.png", "error.png", "torque.png"} <= {p.name for p in (tmp_path / "sim2").iterdir()}
    assert (tmp_path / "sim" / "run.csv").read_text() == (tmp_path / "sim2" / "run.csv").read_text()

    code, out, err = krondyn(["identify", "paper-3link", "--data", tmp_path / "sim" / "run.csv", "--format", "json",
                              "--output", tmp_path / "rep"], tmp_path, shim)
    assert code == 0, err
    assert sorted(p.name for p in (tmp_path / "rep").iterdir()) == ["report.json", "report.md"]
    assert "skipped the plots torque_fit.png" in err
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "![" not in md and "(torque plots not drawn)" in md
    with_plots = tmp_path / "rep2"
    code, out2, err2 = krondyn(["identify", "paper-3link", "--data", tmp_path / "sim" / "run.csv", "--format", "json",
                                "--output", with_plots], tmp_path)
    assert code == 0, err2
    assert (with_plots / "torque_fit.png").stat().st_size > 1000
    assert json.loads(out)["ls"] == json.loads(out2)["ls"]                 # the same estimate either way
    assert json.loads((tmp_path / "rep" / "report.json").read_text()) == json.loads(out)


@pytest.mark.slow
def test_no_plots_skips_them_without_a_warning(shim, trajectory, tmp_path):
    for env in (None, shim):
        out = tmp_path / ("a" if env is None else "b")
        code, stdout, err = _simulate(out, trajectory, env, "--no-plots")
        assert code == 0, err
        assert sorted(p.name for p in out.iterdir()) == ["run.csv", "summary.json"]
        assert "warning" not in err
        code, _, err = krondyn(["identify", "paper-3link", "--data", out / "run.csv", "--no-plots",
                                "--output", out / "rep", "--no-consistent"], tmp_path, env)
        assert code == 0, err
        assert sorted(p.name for p in (out / "rep").iterdir()) == ["report.json", "report.md"]
        assert "warning" not in err and "wrote " in err


def test_pictures_asked_for_fail_before_the_work(shim, trajectory, tmp_path):
    code, _, err = krondyn(["excite", "paper-3link", "--duration", "4", "--output", tmp_path / "t.csv",
                            "--plot", tmp_path / "t.png"], tmp_path, shim)
    assert code == 2 and err.count("\n") == 1
    assert err.startswith("krondyn: error: --plot: matplotlib is needed") and not (tmp_path / "t.csv").exists()
    code, _, err = _simulate(tmp_path / "anim", trajectory, shim, "--animate")
    assert code == 2 and err.startswith("krondyn: error: --animate: matplotlib is needed")
    assert not (tmp_path / "anim").exists()
    code, _, err = krondyn(["show", "planar2r", "--output", tmp_path / "arm.png"], tmp_path, shim)
    assert code == 2 and "matplotlib is needed" in err and err.count("\n") == 1


@pytest.mark.slow
def test_paper_without_matplotlib_writes_the_report_and_results(shim, tmp_path):
    code, out, err = krondyn(["paper", "--output", tmp_path / "p", "--duration", "0.2", "--quiet"], tmp_path, shim)
    assert code == 0, err
    assert sorted(p.name for p in (tmp_path / "p").iterdir()) == ["report.md", "results.json"]
    assert "skipped the plots torques.png, tracking.png" in err
    md = (tmp_path / "p" / "report.md").read_text()
    assert "## Figures" not in md and "torques.png" not in md and "## The closed-form model" in md
    results = json.loads((tmp_path / "p" / "results.json").read_text())
    assert max(results["max_tracking_error"][k] for k in ("pinocchio", "mujoco")) < 1e-10      # the paper's bound
