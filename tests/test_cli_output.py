"""What the command line prints: built-ins' sources, did-you-mean, missing parameters
named where they are used, --simplify's progress and help, plot labels with units."""
import io
import json
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest

import krondyn
from krondyn.cli import build_parser, main

#: where each built-in's numbers come from (the citations of docs/robots.md)
CITED = {"paper-3link": "Le, Nguyen & Nguyen (2020)", "planar2r": "Spong, Hutchinson & Vidyasagar (2006)",
         "puma560": "Corke & Armstrong-Helouvry (1994)", "stanford": "Paul (1972)", "panda": "Gaz et al. (2019)"}


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def test_robots_prints_each_source_in_text_and_json():
    code, out, _ = run(["robots", "--format", "json"])
    assert code == 0
    rows = {r["name"]: r for r in json.loads(out)}
    for name, cite in CITED.items():
        assert cite in rows[name]["source"], name
    code, out, _ = run(["robots"])
    for name, cite in CITED.items():
        assert cite in out
    assert out.count("source: ") == len(rows)


def test_a_misspelt_builtin_suggests_the_nearest():
    code, _, err = run(["eval", "puma650", "--q", "0"])
    assert code == 2 and "did you mean puma560?" in err and err.count("\n") == 1
    code, _, err = run(["eval", "xyzzy", "--q", "0"])
    assert code == 2 and "did you mean" not in err


def test_missing_values_name_where_they_are_used(tmp_path):
    f = tmp_path / "arm.yaml"
    f.write_text("name: arm\nconvention: standard\nparameters: {l1: 1.0}\nlinks:\n"
                 "  - {joint: revolute, a: l1, mass: m1, com: [-l1/2, 0, 0], inertia: [0.1, 0.1, 0.1]}\n"
                 "  - {joint: revolute, a: l2, mass: 1, com: [-l2/2, 0, 0], inertia: [0.1, 0.1, 0.1]}\n")
    expected = "no value for l2 (used in links[2].a, links[2].com); m1 (used in links[1].mass)"
    for argv in (["eval", str(f), "--q", "0,0"], ["export", str(f), "--lang", "c", "--output", str(tmp_path)]):
        code, _, err = run(argv)
        assert code == 2 and expected in err, (argv, err)
    code, _, err = run(["regressor", str(f), "--q", "0,0"])          # m1 is a regressor unknown, l2 is not
    assert code == 2 and "no value for l2 (used in links[2].a, links[2].com) (the regressor" in err
    code, _, err = run(["eval", str(f), "--q", "0,0", "--set", "l2=0.5", "--set", "m1=2", "--format", "json",
                        "--backend", "numpy"])
    assert code == 0, err


def test_simplify_help_and_progress_stages():
    from krondyn.cli.derive import collect
    p = build_parser()
    sub = next(a for a in p._actions if a.dest == "command").choices["derive"]
    help_text = next(a.help for a in sub._actions if "--simplify" in a.option_strings)
    assert "slow for n >= 6" in help_text

    class Recorder:
        stages = []

        def stage(self, name, fraction=None):
            self.stages.append((name, fraction))
    rec = Recorder()
    collect(krondyn.derive(krondyn.load("planar2r")), set(), True, progress=rec)
    names = [s for s, _ in rec.stages]
    assert names[:3] == ["simplifying M (0/3 entries)", "simplifying M (1/3 entries)", "simplifying M (2/3 entries)"]
    assert "simplifying C (0/4 entries)" in names and "simplifying g (1/2 entries)" in names
    assert all(0 <= f < 1 for _, f in rec.stages)


def test_simplify_progress_shows_on_a_terminal(monkeypatch):
    """On a terminal the stage is redrawn on stderr (krondyn/progress.py); not otherwise."""
    from krondyn.progress import Progress

    class Tty(io.StringIO):
        def isatty(self):
            return True
    tty = Tty()
    with Progress(stream=tty, delay=0.0) as p:
        p.stage("simplifying M (1/3 entries)", 1 / 3)
        import time
        time.sleep(0.5)
    assert "krondyn: simplifying M (1/3 entries)  33%" in tty.getvalue()
    plain = io.StringIO()
    with Progress(stream=plain, delay=0.0) as p:
        p.stage("x")
        time.sleep(0.3)
    assert plain.getvalue() == ""


def _texts(fig):
    out = []
    for ax in fig.axes:
        out += [ax.get_xlabel(), ax.get_ylabel(), ax.get_title()]
        legend = ax.get_legend()
        if legend is not None:
            out += [t.get_text() for t in legend.get_texts()]
    return [t for t in out if t]


def _outside_math(text):
    parts = text.split("$")
    return "".join(parts[::2])


@pytest.mark.parametrize("name,tau_unit,q_units", [("planar2r", "N m", ["rad", "rad"]),
                                                    ("stanford", "N m or N", ["rad", "rad", "m", "rad", "rad", "rad"])])
def test_simulate_plot_labels_have_units_and_no_raw_underscores(tmp_path, monkeypatch, name, tau_unit, q_units):
    import krondyn.experiments.paper as paper
    figures = {}
    monkeypatch.setattr(paper, "save_figure", lambda fig, path: figures.__setitem__(path.name, _texts(fig)))
    code, _, err = run(["simulate", name, "--controller", "computed-torque", "--duration", "0.004",
                        "--sample", "0.002", "--output", str(tmp_path), "--quiet"])
    assert code == 0, err
    assert set(figures) == {"q.png", "error.png", "torque.png"}
    for fname, texts in figures.items():
        for t in texts:
            assert "_" not in _outside_math(t), (fname, t)
    assert f"τ ({tau_unit})" in figures["torque.png"]
    assert [t for t in figures["q.png"] if t.startswith("q") and "(" in t][:len(q_units)] == \
        [f"q{j + 1} ({u})" for j, u in enumerate(q_units)]


def test_paper_figures_name_runs_without_underscores(tmp_path, monkeypatch):
    import krondyn.experiments.paper as paper
    figures = {}
    monkeypatch.setattr(paper, "save_figure", lambda fig, path: figures.__setitem__(path.name, _texts(fig)))
    result = paper.experiment(duration=0.01, plants=("pinocchio", "mujoco_rk4_hold"))
    paper.figure_torques(result, tmp_path / "torques.png")
    paper.figure_tracking(result, tmp_path / "tracking.png")
    for texts in figures.values():
        for t in texts:
            assert "_" not in _outside_math(t), t
    assert "τ (N m)" in figures["torques.png"]
    assert any(t.startswith("MuJoCo RK4, torque held per step") for t in figures["tracking.png"])


def test_help_of_compile_shows_its_signature_and_docstring():
    import inspect
    import pydoc
    sig = inspect.signature(krondyn.compile)
    assert {"robot", "backend", "free", "method", "cse", "cache", "cache_dir", "quiet"} <= set(sig.parameters)
    assert sig.parameters["method"].kind is inspect.Parameter.KEYWORD_ONLY
    text = pydoc.render_doc(krondyn.compile, renderer=pydoc.plaintext)
    for part in ("Parameters", "backend : {", "method : {\"spatial\", \"closed-form\"}", "Returns", "NumericModel"):
        assert part in text, part
