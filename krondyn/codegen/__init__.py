"""Fast numeric models: generated C (a CPython extension) or NumPy code for
M, C, g, τ, forward dynamics, Ṁ and ∂M/∂q, cached on disk.

>>> import numpy as np, krondyn
>>> model = krondyn.compile(krondyn.load("paper-3link"), backend="numpy", cache=False)
>>> q = np.array([0.1, 0.2, 0.3])
>>> M, C, g = model.MCg(q, np.zeros(3))
>>> bool(np.allclose(model.tau(q, np.zeros(3), np.zeros(3)), g))
True

See ``docs/codegen.md``.
"""
from __future__ import annotations

import functools
import os
import shutil
import tempfile
import time
import warnings
from pathlib import Path
from typing import Literal

from ..errors import KrondynError
from ..progress import Progress
from ..robot import Robot
from .numeric_model import NumericModel

__all__ = ["compile", "NumericModel", "CompilerWarning"]

Backend = Literal["c", "numpy"]
Method = Literal["spatial", "closed-form"]


class CompilerWarning(UserWarning):
    """No usable C compiler: the NumPy backend is used instead."""


def _programs(prepared, method: str, cse: bool):
    if method == "spatial":
        from .spatial import spatial_programs
        return spatial_programs(prepared.robot, prepared.free, cse=cse)
    from .closed_form import closed_form_programs
    return closed_form_programs(prepared.robot, prepared.free, cse=cse)


def _ops(programs) -> dict:
    return {name: p.ops()["total"] for name, p in programs.items()}


def compile(robot: Robot, backend: Backend | None = None, free=None, *, method: Method = "spatial",
            cse: bool = True, cache: bool = True, cache_dir: str | os.PathLike | None = None,
            quiet: bool = False) -> NumericModel:
    r"""A numeric model of *robot*: M, C, g, τ, q̈, Ṁ, ∂M/∂q for one state or a batch.

    The robot's parameter values are folded into the generated code (exact
    trigonometry for exact angles: α = π/2 gives cos α = 0); the names in
    *free* stay runtime inputs (``params=``).

    Parameters
    ----------
    robot : Robot
        From :func:`krondyn.load`.
    backend : {"c", "numpy"}, optional
        ``"c"`` (default): C built with the machine's compiler into an
        extension module loaded in-process; where no compiler is found (or the
        build fails) a :class:`CompilerWarning` says so and the NumPy backend
        is used. ``"numpy"``: generated Python, vectorised over batches.
    free : None, "inertial" or sequence of str
        Runtime parameters: names of the robot's parameters, or
        ``"inertial"`` for all ten inertial parameters of every link
        (``m1, cx1, cy1, cz1, Ixx1, Iyy1, Izz1, Ixy1, Ixz1, Iyz1, m2, …``).
    method : {"spatial", "closed-form"}, keyword-only
        How the kernels are written: along the chain in 6-D form (default,
        compact and fast), or from the expanded closed-form M and ∂M/∂q with
        C assembled by the Kronecker formula (52) (a cross-check; slow to
        build past 4–5 joints). Both give the same matrices.
    cse : bool, keyword-only
        Eliminate common subexpressions (default True).
    cache : bool, keyword-only
        Use the on-disk cache (default True).
    cache_dir : path-like, optional, keyword-only
        The cache root; default ``$KRONDYN_CACHE_DIR`` or the user's cache directory.
    quiet : bool, keyword-only
        No progress display (it only shows on a terminal, after 1 s).

    Returns
    -------
    NumericModel

    Raises
    ------
    KrondynError
        Bad *free* names, parameters without values, a bad option.
    """
    from .. import __version__
    from .prepare import prepare

    if backend not in (None, "c", "numpy"):
        raise KrondynError(f"backend: expected 'c' or 'numpy', got {backend!r}")
    if method not in ("spatial", "closed-form"):
        raise KrondynError(f"method: expected 'spatial' or 'closed-form', got {method!r}")
    if not isinstance(robot, Robot):
        raise KrondynError(f"robot: expected a krondyn Robot (from krondyn.load), got {type(robot).__name__}")
    t0 = time.perf_counter()
    with Progress(quiet=quiet) as progress:
        progress.stage("preparing")
        prepared = prepare(robot, free, options=f"method={method};cse={cse}")
        comp = None
        want = backend or "c"
        if want == "c":
            from .c_backend import find_compiler
            comp = find_compiler()
            if comp is None:
                warnings.warn(CompilerWarning(
                    "no C compiler found (looked for $CC, the compiler Python was built with, cc, gcc, "
                    "clang); using the NumPy backend. Install gcc or clang for the compiled backend."),
                    stacklevel=2)
                want = "numpy"
        try:
            return _compile(robot, prepared, want, comp, method, cse, cache, cache_dir, progress, t0, __version__)
        except KrondynError as exc:
            from .c_backend import CompileError
            if want != "c" or not isinstance(exc, CompileError):
                raise
            warnings.warn(CompilerWarning(f"the C build failed; using the NumPy backend.\n{exc}"), stacklevel=2)
            return _compile(robot, prepared, "numpy", None, method, cse, cache, cache_dir, progress, t0, __version__)


@functools.lru_cache(maxsize=None)
def generator_hash() -> str:
    """sha256 of the code generator's own sources (``krondyn/codegen/*.py``, its C templates and the
    stages it reads): a changed generator — an edited development install — never
    reuses entries built by another one of the same version number."""
    import hashlib
    h = hashlib.sha256()
    here = Path(__file__).resolve().parent
    files = (sorted(here.glob("*.py")) + sorted((here / "templates").glob("*.c")) + [here.parent / "robot.py"]
             + sorted((here.parent / "symbolic").glob("*.py")))
    for f in files:
        try:
            h.update(f.name.encode() + b"\0" + f.read_bytes())
        except OSError:
            pass
    return h.hexdigest()


def _key(prepared, backend, comp) -> str:
    import hashlib
    import sys

    from . import cache as cache_mod
    from .c_backend import compiler_key
    extra = compiler_key(comp) if backend == "c" else f"{sys.implementation.cache_tag}"
    text = (f"{prepared.key}\nbackend={backend}\nabi={extra}\ncache-format={cache_mod.FORMAT}"
            f"\ngenerator={generator_hash()}")
    return hashlib.sha256(text.encode()).hexdigest()


def _compile(source_robot, prepared, backend, comp, method, cse, use_cache, cache_dir, progress, t0, version):
    from . import cache as cache_mod

    from .extras import ExtraRequest

    key = _key(prepared, backend, comp)
    robot = prepared.robot
    extra = ExtraRequest(prepared=prepared, backend=backend, compiler=comp, cse=cse, cache=use_cache,
                         cache_dir=cache_dir, key=key, version=version)
    if use_cache:
        root = cache_mod.open_root(cache_dir)
        progress.stage("looking up the cache")
        entry, why = cache_mod.lookup(root, key, backend=backend, version=version)
        if entry is not None:
            progress.stage("loading")
            return _load(source_robot, entry.path, entry.manifest, prepared, "hit", time.perf_counter() - t0,
                         extra=extra)
    else:
        root = Path(tempfile.mkdtemp(prefix="krondyn-"))
        os.chmod(root, 0o700)
    build_dir = cache_mod.new_build_dir(root)
    try:
        progress.stage("generating code")
        t_gen = time.perf_counter()
        programs = _programs(prepared, method, cse)
        n, m = robot.n, len(prepared.free)
        module = f"_kd_{key[:20]}"
        gen_seconds = time.perf_counter() - t_gen
        manifest = {"krondyn": version, "backend": backend, "module": module, "robot": robot.name,
                    "robot_hash": prepared.robot_hash, "n": n, "free": list(prepared.free),
                    "method": method, "cse": cse, "ops": _ops(programs), "generate_seconds": round(gen_seconds, 3)}
        if backend == "c":
            from .c_backend import build_extension, generate_sources
            from .numeric_model import method_docs
            sources = generate_sources(programs, n=n, m=m, module=module, robot_name=robot.name,
                                       param_names=prepared.free, version=version, docs=method_docs())
            progress.stage(f"compiling ({Path(comp.path).name})")
            t_cc = time.perf_counter()
            target = build_extension(sources, module, build_dir, comp)
            manifest.update(file=target.name, compiler=comp.path, flags=comp.flags(),
                            compile_seconds=round(time.perf_counter() - t_cc, 3))
        else:
            from .numpy_backend import generate_module
            text = generate_module(programs, n=n, m=m, robot_name=robot.name, version=version,
                                   param_names=prepared.free)
            target = build_dir / f"{module}.py"
            target.write_text(text, encoding="utf-8")
            manifest.update(file=target.name)
        if use_cache:
            entry = cache_mod.publish(root, key, build_dir, manifest)
            progress.stage("loading")
            return _load(source_robot, entry.path, entry.manifest, prepared, "built", time.perf_counter() - t0,
                         extra=extra)
        progress.stage("loading")
        return _load(source_robot, build_dir, dict(manifest, key=key), prepared, "off", time.perf_counter() - t0,
                     extra=extra)
    finally:
        if build_dir.exists() and (not use_cache or build_dir.name.startswith("tmp-")):
            shutil.rmtree(build_dir, ignore_errors=True)
        if not use_cache:
            shutil.rmtree(root, ignore_errors=True)


def _load(source_robot, path: Path, manifest: dict, prepared, status: str, seconds: float, *,
          extra=None) -> NumericModel:
    import numpy as np

    file = path / manifest["file"]
    name = manifest["module"]
    defaults = np.array(prepared.defaults, dtype=float)
    if manifest["backend"] == "c":
        import importlib.machinery
        import importlib.util
        import sys
        module = sys.modules.get(name)
        if module is None:
            loader = importlib.machinery.ExtensionFileLoader(name, str(file))
            spec = importlib.util.spec_from_file_location(name, str(file), loader=loader)
            module = importlib.util.module_from_spec(spec)
            loader.exec_module(module)
            sys.modules[name] = module
        kernel = module.Kernel(defaults) if len(defaults) else module.Kernel()
        width = module.width
    else:
        from .numpy_backend import NumpyKernel, load_module
        import hashlib
        data = file.read_bytes()
        if manifest.get("sha256") and hashlib.sha256(data).hexdigest() != manifest["sha256"]:
            raise KrondynError(f"{file}: changed while being loaded; run again")
        module = load_module(name, str(file), data)
        kernel = NumpyKernel(module, defaults)
        width = None
    has_friction = any(link.actuator is not None for link in prepared.robot.links)
    info = {"key": manifest.get("key"), "cache": status, "path": str(path), "seconds": seconds,
            "method": manifest.get("method"), "width": width, "ops": manifest.get("ops"),
            "compiler": manifest.get("compiler"), "n": manifest["n"], "build_id": manifest.get("build_id"),
            "robot_hash": prepared.robot_hash}
    return NumericModel(kernel, backend=manifest["backend"], robot=source_robot,
                        free=prepared.free, has_friction=has_friction, info=info, extra=extra)
