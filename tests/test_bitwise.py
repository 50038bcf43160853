"""Every backend's results, bit for bit, against numbers saved from an earlier build.

The compiled-model layer is restructured from time to time (one backend contract, one
assembly); such a change must not move a single bit. This test evaluates every method of
every backend (C, NumPy, JAX with float64, CasADi) — one state and a batch — on the
built-in robots and on a seeded random chain with actuators, and compares with
``np.array_equal`` against ``tests/data/bitwise/values.npz`` (loaded with
``allow_pickle=False``). It also compares the text of the standalone exports (all six
languages) and of the generated C kernels and NumPy modules against ``tests/data/bitwise/src/``
(the C module glue, ``kd_module.c``, is checked by its results only).

Bit for bit holds on the machine and library versions that wrote the reference
(``tests/data/bitwise/machine.json``: the CPU as the C backend's cache key sees it, the C
compiler, glibc, NumPy, JAX, CasADi, SymEngine). Elsewhere the last bits may move with the
platform, not with krondyn: the code is compiled with ``-march=native``. Once they did, and it
was a compiler bug: on an AVX-512 machine 6 of 1 152 arrays differed from a reference written on
another CPU (the C backend's C and Ṁ of the Puma 560, by 2.2e-19 in entries of size 1e-18) —
GCC 12's SLP vectoriser with 512-bit vectors, which also gave Tiago's M wrong entries; with the
vectoriser held to 256 bits (``c_backend.Compiler.flags``) the two machines agree bit for bit
again. On another machine the values must agree to ``FOREIGN_RTOL`` × the array's largest entry
(at least 1) — thousands of times the platform's round-off, and millions of times smaller than
any change of a formula — and the generated text, which depends on no CPU, stays exact.

The reference was written by the code this test guards, before a refactor::

    python tests/test_bitwise.py --save

(run it again only for a change that is meant to change results or generated text, and say
so in the commit).
"""
from __future__ import annotations

import json
import platform
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import krondyn

DATA = Path(__file__).parent / "data" / "bitwise"
VALUES = DATA / "values.npz"
MACHINE = DATA / "machine.json"
#: agreement asked of a machine other than the reference's (relative to the array's scale)
FOREIGN_RTOL = 1e-12
SOURCES = DATA / "src"

BACKENDS = ("c", "numpy", "jax", "casadi")
ROBOTS = ("paper-3link", "planar2r", "puma560", "stanford", "panda", "random")
#: robots whose generated text is compared (small, and with / without actuators)
TEXT_ROBOTS = ("planar2r", "puma560", "random")
LANGS = ("c", "python", "octave", "julia", "jax", "casadi")


def random_chain(seed: int = 20261218, n: int = 5):
    """A seeded random DH chain with revolute and prismatic joints and actuators on some links."""
    from krondyn.io.robotfile import robot_from_mapping
    rng = np.random.default_rng(seed)
    links = []
    for i in range(n):
        a, b = rng.uniform(0.01, 1.0, 2)
        c = rng.uniform(abs(a - b) + 0.005, a + b - 0.001)
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        I = Q @ np.diag([a, b, c]) @ Q.T
        link = dict(joint="prismatic" if i == 2 else "revolute",
                    theta=float(rng.uniform(-1, 1)), d=float(rng.uniform(-1, 1)), a=float(rng.uniform(-1, 1)),
                    alpha="pi/2" if i % 2 else float(rng.uniform(-3, 3)),
                    mass=float(rng.uniform(0.1, 10)), com=rng.uniform(-1, 1, 3).tolist(),
                    inertia=[I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])
        if i != 1:
            link["actuator"] = dict(gear_ratio=float(rng.uniform(-100, 100)), rotor_inertia=float(rng.uniform(1e-5, 1e-3)),
                                    viscous=float(rng.uniform(0, 1e-3)),
                                    coulomb=[float(rng.uniform(0, 0.5)), float(-rng.uniform(0, 0.5))])
        links.append(link)
    return robot_from_mapping(dict(name="random", convention="modified", gravity=rng.uniform(-10, 10, 3).tolist(),
                                   links=links, tool=dict(xyz=[0.1, -0.05, 0.2], rpy=[0.3, 0.0, -0.2])))


def robot_named(name):
    if name == "random":
        return random_chain()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        return krondyn.load(name)


def states(n: int, seed: int):
    """One state and a batch of three (q, q̇, q̈, τ)."""
    rng = np.random.default_rng(seed)
    one = tuple(rng.uniform(-1.5, 1.5, n) for _ in range(4))
    batch = tuple(rng.uniform(-1.5, 1.5, (3, n)) for _ in range(4))
    return {"one": one, "batch": batch}


def calls(model):
    """name → thunk for every method the model has (multi-output methods give tuples)."""
    n = model.n
    out = {}
    for shape, (q, qd, qdd, tau) in states(n, seed=7 + n).items():
        table = {
            "M": lambda: model.M(q), "C": lambda: model.C(q, qd), "g": lambda: model.g(q),
            "MCg": lambda: model.MCg(q, qd), "tau": lambda: model.tau(q, qd, qdd),
            "qdd": lambda: model.qdd(q, qd, tau), "Mdot": lambda: model.Mdot(q, qd),
            "dM_dq": lambda: model.dM_dq(q), "friction": lambda: model.friction(qd),
            "fk": lambda: model.fk(q), "fk_tool": lambda: model.fk(q, link="tool"),
            "fk_2": lambda: model.fk(q, link=2),
            "jacobian": lambda: model.jacobian(q), "jacobian_2": lambda: model.jacobian(q, link=2),
            "jacobian_dot_qd": lambda: model.jacobian_dot_qd(q, qd),
            "jacobian_dot_qd_2": lambda: model.jacobian_dot_qd(q, qd, link=2),
            "tau_derivatives": lambda: model.tau_derivatives(q, qd, qdd),
            "qdd_derivatives": lambda: model.qdd_derivatives(q, qd, tau),
            "linearize": lambda: model.linearize(q, qd, tau),
        }
        for name, thunk in table.items():
            method = name.split("_tool")[0]
            method = method[:-2] if method.endswith("_2") else method
            if hasattr(model, method):
                out[f"{name}/{shape}"] = thunk
    return out


def evaluate(model) -> dict:
    """key → ndarray (a tuple result stored as key#0, key#1, ...)."""
    arrays = {}
    for key, thunk in calls(model).items():
        value = thunk()
        if isinstance(value, tuple):
            for i, v in enumerate(value):
                arrays[f"{key}#{i}"] = np.asarray(v)
        else:
            arrays[key] = np.asarray(value)
    return arrays


def compiled(name, backend, cache_dir=None):
    if backend == "jax":
        import jax
        jax.config.update("jax_enable_x64", True)
    return krondyn.compile(robot_named(name), backend, quiet=True, cache_dir=cache_dir)


def generated_texts(name, tmp: Path) -> dict:
    """relative path → text: the standalone exports and the compiled modules' source."""
    from krondyn import __version__
    from krondyn.codegen.c_backend import generate_sources
    from krondyn.codegen.export import export
    from krondyn.codegen.numpy_backend import generate_module
    from krondyn.codegen.numeric_model import method_docs
    from krondyn.codegen.prepare import prepare
    from krondyn.codegen.spatial import spatial_programs

    robot = robot_named(name)
    texts = {}
    for lang in LANGS:
        for path in export(robot, lang, tmp / f"{name}-{lang}", quiet=True):
            texts[f"{name}/export-{lang}/{path.name}"] = path.read_text(encoding="utf-8")
    prepared = prepare(robot, None, options="method=spatial;cse=True")
    programs = spatial_programs(prepared.robot, prepared.free, cse=True)
    for file, text in generate_sources(programs, n=robot.n, m=0, module="_kd_bitwise", robot_name=robot.name,
                                       param_names=(), version=__version__, docs=method_docs()).items():
        texts[f"{name}/c/{file}"] = text
    texts[f"{name}/numpy/module.py"] = generate_module(programs, n=robot.n, m=0, robot_name=robot.name,
                                                       version=__version__, param_names=())
    return texts


def machine() -> dict:
    """What the last bits of the results depend on besides krondyn's code."""
    from importlib.metadata import PackageNotFoundError, version

    from krondyn.codegen.c_backend import _cpu_identity, find_compiler
    out = {"cpu": _cpu_identity(), "libc": " ".join(platform.libc_ver())}
    compiler = find_compiler()
    if compiler is not None:
        res = subprocess.run([compiler.path, "--version"], capture_output=True, text=True, timeout=30)
        out["cc"] = res.stdout.splitlines()[0] if res.stdout else ""
    for package in ("numpy", "jax", "jaxlib", "casadi", "symengine"):
        try:
            out[package] = version(package)
        except PackageNotFoundError:
            out[package] = None
    return out


def _saved_values():
    with np.load(VALUES, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


@pytest.fixture(scope="module")
def saved():
    return _saved_values()


@pytest.fixture(scope="module")
def same_machine():
    """Whether this is the machine (and library versions) that wrote the reference."""
    try:
        return json.loads(MACHINE.read_text(encoding="utf-8")) == machine()
    except (OSError, ValueError):
        return False


@pytest.mark.slow
@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", ROBOTS)
def test_every_method_is_bit_identical(saved, same_machine, name, backend):
    model = compiled(name, backend)
    if backend == "c" and model.backend != "c":
        pytest.fail("no C compiler: the C backend cannot be checked")
    got = evaluate(model)
    prefix = f"{name}/{backend}/"
    expected = {k[len(prefix):]: v for k, v in saved.items() if k.startswith(prefix)}
    assert expected, f"no saved values for {prefix}"
    missing = sorted(set(expected) - set(got))
    assert not missing, f"{name} {backend}: methods no longer computed: {missing}"
    for key, want in expected.items():
        have = got[key]
        assert have.shape == want.shape and have.dtype == want.dtype, f"{prefix}{key}: {have.shape} vs {want.shape}"
        if same_machine:
            assert np.array_equal(have, want), \
                f"{prefix}{key}: not bit-identical (max |diff| {np.max(np.abs(have - want)):.3g})"
        else:
            bound = FOREIGN_RTOL * max(1.0, float(np.max(np.abs(want), initial=0.0)))
            diff = float(np.max(np.abs(have - want), initial=0.0))
            assert np.all(np.isfinite(have) == np.isfinite(want)) and diff <= bound, \
                f"{prefix}{key}: differs by {diff:.3g} > {bound:.3g} (another machine than {MACHINE.name}'s)"


#: generated text a restructuring may change (checked by the numbers above only): the C module
#: glue (``templates/*.c`` in ``kd_module.c``; the kernels, ``kd.h`` and the exports stay)
GLUE = ("c/kd_module.c",)


@pytest.mark.parametrize("name", TEXT_ROBOTS)
def test_generated_text_is_unchanged(tmp_path, name):
    texts = generated_texts(name, tmp_path)
    saved = {str(p.relative_to(SOURCES)): p.read_text(encoding="utf-8")
             for p in (SOURCES / name).rglob("*") if p.is_file()}
    assert set(texts) == set(saved)
    for key, text in texts.items():
        if not key.endswith(GLUE):
            assert text == saved[key], f"{key}: generated text changed"


def save():  # pragma: no cover - run by hand
    import tempfile
    arrays = {}
    for name in ROBOTS:
        for backend in BACKENDS:
            model = compiled(name, backend)
            assert model.backend == backend
            for key, value in evaluate(model).items():
                arrays[f"{name}/{backend}/{key}"] = value
            print(name, backend, file=sys.stderr)
    DATA.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(VALUES, **arrays)
    MACHINE.write_text(json.dumps(machine(), indent=1, sort_keys=True) + "\n", encoding="utf-8")
    with tempfile.TemporaryDirectory() as tmp:
        for name in TEXT_ROBOTS:
            for key, text in generated_texts(name, Path(tmp)).items():
                target = SOURCES / key
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_text(text, encoding="utf-8")


if __name__ == "__main__":  # pragma: no cover
    if sys.argv[1:] == ["--save"]:
        save()
    else:
        raise SystemExit("usage: python tests/test_bitwise.py --save")
