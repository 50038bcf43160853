"""A grammar fuzzer for robot files and URDFs (docs/security.md).

Hypothesis generates robot files (YAML; one in six on a floating base, then evaluated at
q = [p, a unit quaternion, joints] with v of nq − 1) and URDFs with hostile strings in every
text field (name, source, notes, link and joint names, parameter names,
expressions) and random numbers in every numeric field (sane, huge, tiny,
negative, non-finite), then runs the command line in-process in a sandbox
directory: load → compile (NumPy; C on a sample) → ``eval --format json`` →
``export`` in every language, importing the Python export and compiling the C
export with ``cc -c`` (on a sample), Octave when it is installed. Asserted for
every case:

* the command returns 0 or 2 (argparse usage errors: 2), never raises: any
  exception escaping :func:`krondyn.cli.main` is a traceback a user would see;
* exit 0 only with strictly valid JSON, finite values and shapes (n, n), (n,);
  exit 2 with exactly one line ``krondyn: error: ...`` on stderr;
* no file appears outside the sandbox, and the payload in the names (which
  would create a marker file outside the sandbox if it ran) never runs;
* each case finishes within a time budget.

Profiles: in the suite, 90 cases, the same every run (about 20 s); with
``KRONDYN_FUZZ=big``, ``KRONDYN_FUZZ_EXAMPLES`` cases (default 10 500), new ones for each
``--hypothesis-seed`` (.ci/run fixes it),
exporting on one case in 20 and compiling C on one in 200 — the separate CI step of
``.ci/run`` (figures in docs/security.md).
"""
import contextlib
import io
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
import zlib
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from hostile import HOSTILE, payload
from krondyn.cli import main

BIG = os.environ.get("KRONDYN_FUZZ") == "big"
#: cases in all: two thirds robot files, one third URDFs
EXAMPLES = int(os.environ.get("KRONDYN_FUZZ_EXAMPLES", "10500")) if BIG else 90
#: in the big profile, one case in EXPORT_EVERY exports, one in C_EVERY compiles C
EXPORT_EVERY, C_EVERY = (20, 200) if BIG else (5, 25)
#: seconds one case may take (a budget, far above the usual 0.1-1 s)
CASE_BUDGET = 120.0

# in the suite the same cases every run (derandomized); the big fuzz: the cases of --hypothesis-seed
settings.register_profile("krondyn-fuzz", max_examples=max(2 * EXAMPLES // 3, 1), deadline=None,
                          derandomize=not BIG, suppress_health_check=list(HealthCheck), database=None,
                          print_blob=True)

CC = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc") or shutil.which("clang")
OCTAVE = shutil.which("octave")

# --------------------------------------------------------------------------- the grammar

OUTSIDE = Path(tempfile.mkdtemp(prefix="krondyn-fuzz-outside-"))
MARKER = OUTSIDE / "pwned"

hostile = st.one_of(st.sampled_from(HOSTILE), st.just(payload(MARKER)), st.text(max_size=24))
names = st.one_of(st.from_regex(r"[A-Za-z][A-Za-z0-9_]{0,8}", fullmatch=True), hostile)
sane = st.floats(-2.0, 2.0, allow_nan=False)
wild = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                 st.sampled_from([0.0, -0.0, 1e308, -1e308, 1e-308, 5e-324, 1e200, 1e-200, 1e154]),
                 st.integers(-10**70, 10**70))
PARAMS = {"a": 0.3, "b": 0.7, "L": 0.5, "m1": 1.5}


def _pick(draw, wild_mode, tame, wild_strategy):
    """A tame value, or (in a wild case, one field in four) a wild one."""
    if wild_mode and draw(st.integers(0, 3)) == 0:
        return draw(wild_strategy)
    return draw(tame)


@st.composite
def expression(draw, wild_mode, tame=sane):
    """A number, or an expression of the whitelist (and, wild, beyond it) over the parameters."""
    if draw(st.integers(0, 3)):
        return _pick(draw, wild_mode, tame, wild)
    atoms = st.one_of(st.sampled_from(sorted(PARAMS)), st.sampled_from(["pi", "1", "0.5", "2"]))
    x, y = draw(atoms), draw(atoms)
    if wild_mode and draw(st.integers(0, 2)) == 0:
        op = draw(st.sampled_from(["/", "**", "**64*", ")**(", "__import__('os')", "-", "+"]))
        form = draw(st.sampled_from(["{x}{op}{y}", "sqrt({x}{op}{y})", "-({x}{op}{y})/2",
                                     "(({x}+{y})**20)**{k}", "{x}*1e300*{y}*1e300"]))
        return form.format(x=x, y=y, op=op, k=draw(st.integers(0, 8)))
    form = draw(st.sampled_from(["{x}*{c}", "{c}*cos({x})", "sqrt({x})*{c}", "({x}+{y})*{c}/4"]))
    return form.format(x=x, y=y, c=repr(draw(st.floats(0.05, 1.0))))


@st.composite
def robot_file(draw):
    wild_mode = draw(st.integers(0, 2)) == 0
    n = draw(st.integers(1, 2 if BIG else 3))
    general = draw(st.booleans())
    links = []
    for i in range(n):
        d = [draw(st.floats(0.01, 1.0)) for _ in range(3)]
        # principal moments that satisfy the triangle inequality: sums of two of three positives
        tame_inertia = [d[1] + d[2], d[0] + d[2], d[0] + d[1]]
        link = {"joint": _pick(draw, wild_mode, st.sampled_from(["revolute", "prismatic"]),
                               st.sampled_from(["spherical", "", "fixed"])),
                "mass": _pick(draw, wild_mode, st.floats(0.1, 3.0), wild),
                "com": [draw(expression(wild_mode)) for _ in range(3)],
                "inertia": [_pick(draw, wild_mode, st.just(x), wild) for x in tame_inertia]}
        if draw(st.booleans()):
            link["name"] = draw(names)
        if general:
            link["origin"] = {"xyz": [_pick(draw, wild_mode, sane, wild) for _ in range(3)],
                              "rpy": [_pick(draw, wild_mode, sane, wild) for _ in range(3)]}
            link["axis"] = _pick(draw, wild_mode, st.sampled_from([[0, 0, 1], [1, 0, 0], [0, -1, 0]]),
                                 st.lists(expression(True), min_size=3, max_size=3))
        else:
            for key in ("theta", "d", "a", "alpha"):
                if draw(st.booleans()):
                    link[key] = draw(expression(wild_mode))
        if draw(st.integers(0, 3)) == 0:
            link["actuator"] = {"gear_ratio": _pick(draw, wild_mode, st.floats(1, 100), wild),
                                "rotor_inertia": _pick(draw, wild_mode, st.floats(0, 1e-3), wild),
                                "viscous": _pick(draw, wild_mode, st.floats(0, 1e-2), wild),
                                "coulomb": [_pick(draw, wild_mode, st.floats(0, 0.5), wild),
                                            -draw(st.floats(0, 0.5))]}
        if i > 0 and draw(st.integers(0, 4)) == 0:          # a mimic joint: tame, or any leader and numbers
            link["mimic"] = {"joint": _pick(draw, wild_mode, st.sampled_from([f"link{k + 1}" for k in range(i)]),
                                            st.one_of(names, st.sampled_from([f"link{i + 1}", "link9"]))),
                             "multiplier": _pick(draw, wild_mode, st.floats(-3, 3).filter(lambda x: abs(x) > 0.1),
                                                 wild),
                             "offset": _pick(draw, wild_mode, st.floats(-1, 1), wild)}
        links.append(link)
    doc = {"name": draw(names), "links": links, "source": draw(hostile),
           "notes": draw(st.lists(hostile, max_size=2)), "parameters": dict(PARAMS)}
    if not general:
        doc["convention"] = _pick(draw, wild_mode, st.sampled_from(["standard", "modified"]),
                                  st.sampled_from(["craig", "", "Standard"]))
    if wild_mode and draw(st.booleans()):
        doc["parameters"][draw(st.sampled_from(sorted(PARAMS) + ["q1", "pi", "bad name"]))] = draw(wild)
    if draw(st.integers(0, 5)) == 0:
        doc["gravity"] = [draw(expression(wild_mode)) for _ in range(3)]
    if draw(st.integers(0, 5)) == 0:                # a floating base, massless or with a body
        base = {"type": _pick(draw, wild_mode, st.just("floating"), st.sampled_from(["free", "", "fixed"]))}
        if draw(st.booleans()):
            base.update({"mass": _pick(draw, wild_mode, st.floats(0.1, 5.0), wild),
                         "com": [draw(expression(wild_mode)) for _ in range(3)],
                         "inertia": [_pick(draw, wild_mode, st.floats(0.05, 0.5), wild) for _ in range(3)]})
        doc["base"] = base
    return doc


def _num(x) -> str:
    return repr(float(x)) if not isinstance(x, int) else str(x)


@st.composite
def urdf(draw):
    wild_mode = draw(st.integers(0, 2)) == 0
    number = st.one_of(sane, wild) if wild_mode else sane
    positive = st.one_of(st.floats(0.05, 1.0), wild) if wild_mode else st.floats(0.05, 1.0)
    n = draw(st.integers(1, 3))

    def xml_name(prefix):
        text = draw(names)
        if not wild_mode:          # XML 1.0 cannot hold most control characters: tame cases leave them out
            text = "".join(c for c in text if c.isprintable() and not 0xD800 <= ord(c) <= 0xDFFF)
        return f"{prefix}{text}"
    link_names = [xml_name(f"L{k}") for k in range(n + 1)]
    parts = [f"<robot name={quoteattr(xml_name('R'))}>"]
    for k, name in enumerate(link_names):
        if k == 0 or (wild_mode and draw(st.integers(0, 3)) == 0):
            parts.append(f"<link name={quoteattr(name)}/>")
            continue
        ii = draw(positive)
        inertia = " ".join(f"{a}={quoteattr(_num(ii if a in ('ixx', 'iyy', 'izz') else 0.0))}"
                           for a in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"))
        parts.append(f"<link name={quoteattr(name)}><inertial><origin xyz=\"{_num(draw(number))} 0 "
                     f"{_num(draw(number))}\"/><mass value={quoteattr(_num(draw(positive)))}/>"
                     f"<inertia {inertia}/></inertial></link>")
    joint_names = []
    for k in range(1, n + 1):
        kind = draw(st.sampled_from(["revolute", "continuous", "prismatic", "fixed", "revolute"]
                                    + (["floating", "planar", "weird"] if wild_mode else [])))
        axis = " ".join(_num(draw(number)) for _ in range(3)) if wild_mode else \
            draw(st.sampled_from(["0 0 1", "1 0 0", "0 1 1", "0 0 -2"]))
        name = xml_name(f'J{k}')
        joint_names.append(name)
        mimic = ""
        if k > 1 and draw(st.integers(0, 4)) == 0:          # a mimic joint: an earlier joint, or any name
            leader = draw(st.sampled_from(joint_names[:-1])) if not wild_mode else \
                draw(st.one_of(st.sampled_from(joint_names), names))
            mimic = (f"<mimic joint={quoteattr(leader)} multiplier={quoteattr(_num(draw(number)))} "
                     f"offset={quoteattr(_num(draw(number)))}/>")
        parts.append(f"<joint name={quoteattr(name)} type=\"{kind}\"><parent link={quoteattr(link_names[k - 1])}/>"
                     f"<child link={quoteattr(link_names[k])}/><origin xyz=\"0 0 {_num(draw(number))}\" "
                     f"rpy=\"{_num(draw(number))} 0 0\"/><axis xyz=\"{axis}\"/>{mimic}</joint>")
    parts.append("</robot>")
    text = "".join(parts)
    if wild_mode and draw(st.integers(0, 6)) == 0:
        text = '<?xml version="1.0" encoding="%s"?>' % draw(st.sampled_from(["utf-8", "klingon", "latin-1"])) + text
    return text


# --------------------------------------------------------------------------- running one case

def _cli(argv):
    """Run the command line in-process: (exit status, stdout, stderr). Any exception propagates."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as exc:           # argparse: a usage error
            rc = exc.code
    return rc, out.getvalue(), err.getvalue()


def _one_line_error(rc, err, argv):
    assert rc == 2, (argv, rc, err)
    lines = [ln for ln in err.splitlines() if ln.startswith("krondyn: error:")]
    assert len(lines) == 1, (argv, err)
    assert "Traceback" not in err


def _strict_json(text):
    def bad(c):
        raise AssertionError(f"invalid JSON constant {c}")
    return json.loads(text, parse_constant=bad)


def _listing(root: Path):
    return sorted(str(p) for p in root.rglob("*")) if root.exists() else []


def _run_case(path: Path, sandbox: Path, case: int):
    """One case; *case* (from the input's hash, so that a rerun does the same) picks the samples."""
    t0 = time.monotonic()
    rc, out, err = _cli(["eval", str(path), "--q", "0.1", "--quiet", "--backend", "numpy"])
    n = None
    if rc == 2 and "--q: expected" in err:
        n = int(err.split("expected ")[1].split()[0])
    elif rc != 0:
        _one_line_error(rc, err, "eval")
        event("refused with a one-line error")
        return
    q_list = [0.3] * (n or 1)
    q, qd = ",".join(["0.3"] * (n or 1)), ",".join(["-0.7"] * (n or 1))
    rc, out, err = _cli(["eval", str(path), "--q", q, "--qd", qd, "--qdd", q, "--format", "json", "--quiet",
                         "--backend", "numpy"])
    if rc == 2 and "--qd: expected" in err and n and n > 7:
        # a floating base: q = [p, a unit quaternion, joints] (nq = n), v and v-dot of nq - 1
        q_list = [0.3, -0.2, 0.1, 0.0, 0.6, 0.0, 0.8] + [0.3] * (n - 7)
        q, qd = ",".join(map(repr, q_list)), ",".join(["-0.7"] * (n - 1))
        rc, out, err = _cli(["eval", str(path), "--q", q, "--qd", qd, "--qdd", qd, "--format", "json", "--quiet",
                             "--backend", "numpy"])
        event("a floating base")
    if rc != 0:
        _one_line_error(rc, err, "eval json")
        event("refused with a one-line error (at the state)")
        return
    event("evaluated")
    data = _strict_json(out)
    n = len(data["g"])
    assert np.shape(data["M"]) == (n, n) and np.shape(data["C"]) == (n, n) and np.shape(data["tau"]) == (n,)
    for v in data.values():
        assert np.all(np.isfinite(np.asarray(v, dtype=float)))
    qdd = qd if len(q_list) != n else q
    if case % C_EVERY == 0 and CC:
        rc, out2, err = _cli(["eval", str(path), "--q", q, "--qd", qd, "--qdd", qdd, "--format", "json",
                              "--quiet", "--backend", "c"])
        assert rc == 0, err
        event("evaluated by the C backend")
        np.testing.assert_allclose(_strict_json(out2)["tau"], data["tau"], rtol=1e-9, atol=1e-9)
    if case % EXPORT_EVERY == 0:
        event("exported")
        for lang in ("python", "c", "octave", "julia", "jax", "casadi"):
            dest = sandbox / f"export-{lang}"
            rc, out, err = _cli(["export", str(path), "--lang", lang, "--output", str(dest), "--quiet"])
            assert rc == 0, (lang, err)
            assert all(line.startswith("wrote ") for line in out.splitlines()), out
            files = [Path(line.removeprefix("wrote ")) for line in out.splitlines()]
            assert files and all(f.parent == dest for f in files)
            if lang == "python":
                import importlib.util
                spec = importlib.util.spec_from_file_location(f"fuzz_export_{case}", files[0])
                mod = importlib.util.module_from_spec(spec)
                spec.loader.exec_module(mod)
                M = np.array(mod.M(q_list))
                np.testing.assert_allclose(M, data["M"], rtol=1e-9, atol=1e-12)
            if lang in ("jax", "casadi"):
                import ast
                for f in files:
                    tree = ast.parse(f.read_text())
                    assert [nd for nd in tree.body if isinstance(nd, ast.Expr)] == tree.body[:1]
            if lang == "c" and CC and case % C_EVERY == 0:
                src = [f for f in files if f.suffix == ".c"][0]
                subprocess.run([CC, "-std=c99", "-Wall", "-Wextra", "-Werror", "-c", str(src), "-o",
                                str(dest / "x.o")], check=True, capture_output=True, timeout=CASE_BUDGET)
            if lang == "octave" and OCTAVE and case % C_EVERY == 0:
                fn = [f.stem for f in files if f.stem.endswith("_M")][0]
                subprocess.run([OCTAVE, "--no-gui", "--quiet", "--eval", f"addpath('{dest}'); {fn}({q_list});"],
                               check=True, capture_output=True, timeout=CASE_BUDGET)
    assert time.monotonic() - t0 < CASE_BUDGET


def _case(write):
    parent = Path(tempfile.mkdtemp(prefix="krondyn-fuzz-"))
    sandbox = parent / "sandbox"
    sandbox.mkdir()
    before_parent = _listing(parent)
    before_outside = _listing(OUTSIDE)
    old_env = os.environ.get("KRONDYN_CACHE_DIR")
    old_cwd = os.getcwd()
    os.environ["KRONDYN_CACHE_DIR"] = str(sandbox / "cache")
    os.chdir(sandbox)
    try:
        path = write(sandbox)
        case = zlib.crc32(path.read_bytes())
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _run_case(path, sandbox, case)
    finally:
        os.chdir(old_cwd)
        if old_env is None:
            os.environ.pop("KRONDYN_CACHE_DIR", None)
        else:
            os.environ["KRONDYN_CACHE_DIR"] = old_env
    assert not MARKER.exists(), "text from the file ran as code"
    assert _listing(OUTSIDE) == before_outside
    created = set(_listing(parent)) - set(before_parent)
    assert all(p.startswith(str(sandbox)) for p in created), created - {p for p in created
                                                                      if p.startswith(str(sandbox))}
    shutil.rmtree(parent, ignore_errors=True)


@settings(settings.get_profile("krondyn-fuzz"))
@given(robot_file())
def test_fuzz_robot_files(doc):
    def write(sandbox):
        path = sandbox / "robot.yaml"
        path.write_text(yaml.safe_dump(doc, allow_unicode=True), encoding="utf-8")
        return path
    _case(write)


@settings(settings.get_profile("krondyn-fuzz"), max_examples=max(EXAMPLES // 3, 1))
@given(urdf())
def test_fuzz_urdf(text):
    def write(sandbox):
        path = sandbox / "robot.urdf"
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
        return path
    _case(write)
