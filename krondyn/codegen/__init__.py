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
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Literal

from ..errors import KrondynError
from ..progress import Progress
from ..robot import Robot
from .numeric_model import NumericModel

__all__ = ["compile", "CompileRequest", "NumericModel", "CompilerWarning", "CacheWarning", "BACKENDS", "METHODS"]

Backend = Literal["c", "numpy", "jax", "casadi"]
Method = Literal["spatial", "closed-form"]


class CompilerWarning(UserWarning):
    """No usable C compiler: the NumPy backend is used instead."""


class CacheWarning(UserWarning):
    """The cache directory cannot be written (read-only, full, not ours): the model is
    built in a temporary directory and not cached."""


@dataclass(frozen=True)
class CompileRequest:
    """Everything :func:`compile` was asked for, validated once at the edge.

    Attributes
    ----------
    robot : Robot
        The description as the caller gave it (the model's ``robot``).
    backend : str
        A key of :data:`BACKENDS` (``"c"``, ``"numpy"``, ``"jax"`` or ``"casadi"``).
    method : str
        A key of :data:`METHODS` (``"spatial"`` or ``"closed-form"``).
    free : None, str or tuple of str
        The runtime parameters, as given (see :func:`krondyn.codegen.prepare.prepare`).
    cse : bool
        Eliminate common subexpressions.
    cache : bool
        Use the on-disk cache.
    cache_dir : str or None
        The cache root (None: ``$KRONDYN_CACHE_DIR`` or the user's cache directory).
    quiet : bool
        No progress display.
    threads : int or None
        Threads for batch calls of the C backend by default (None: every processor the
        process may run on; 1: one thread); not part of the cache key.
    """
    robot: Robot
    backend: str = "c"
    method: str = "spatial"
    free: object = None
    cse: bool = True
    cache: bool = True
    cache_dir: str | None = None
    quiet: bool = False
    threads: int | None = None

    def __post_init__(self):
        if not isinstance(self.robot, Robot):
            from ..io.loader import require_robot
            require_robot(self.robot)                       # the API's one error for what is not a Robot
        if self.backend not in BACKENDS:
            raise KrondynError(f"backend: expected one of {', '.join(map(repr, BACKENDS))}, got {self.backend!r}")
        if self.method not in METHODS:
            raise KrondynError(f"method: expected one of {', '.join(map(repr, METHODS))}, got {self.method!r}")
        if isinstance(self.free, list):
            object.__setattr__(self, "free", tuple(self.free))
        if self.cache_dir is not None:
            object.__setattr__(self, "cache_dir", os.fspath(self.cache_dir))
        if self.threads is not None and (isinstance(self.threads, bool) or not isinstance(self.threads, int)
                                         or self.threads < 1):
            raise KrondynError(f"threads: expected None (every processor) or a positive integer, got {self.threads!r}")

    @property
    def options(self) -> str:
        """The code-generation options that enter the cache key."""
        return f"method={self.method};cse={self.cse}"


# --- methods: name -> function(robot, free, *, cse) -> {kernel name: Program} -----------------

def _spatial(robot, free, *, cse):
    from .spatial import spatial_programs
    return spatial_programs(robot, free, cse=cse)


def _closed_form(robot, free, *, cse):
    from .closed_form import closed_form_programs
    return closed_form_programs(robot, free, cse=cse)


METHODS: dict[str, Callable] = {"spatial": _spatial, "closed-form": _closed_form}


# --- backends: name -> Builder ----------------------------------------------------------------

@dataclass(frozen=True)
class Builder:
    """How one backend finds its tool chain, writes and builds a module, and loads it.

    Attributes
    ----------
    toolchain : callable () -> object or None
        The tool chain (a C compiler), or None where the backend needs none; a
        backend with a tool chain that returns None is unavailable.
    abi : callable (toolchain) -> str
        What, besides the generated code, decides whether a built module can be reused.
    build : callable (programs, prepared, module, build_dir, toolchain, version) -> dict
        Writes (and builds) the module into *build_dir*; returns the manifest entries
        it adds (at least ``file``).
    load : callable (file, manifest, defaults) -> (kernel, width)
        Loads a built module.
    needs_toolchain : bool
        Whether :attr:`toolchain` returning None makes the backend unavailable.
    threaded : bool
        Whether :attr:`load` takes the keyword ``threads`` (the default of batch calls).
    model : callable or None
        Makes the model from the loaded module (``model(module, robot=, free=, params=,
        has_friction=, info=)``); None: a :class:`NumericModel` over the kernel.
    """
    toolchain: Callable
    abi: Callable
    build: Callable
    load: Callable
    needs_toolchain: bool = False
    model: Callable | None = None
    threaded: bool = False


def _c_toolchain():
    from .c_backend import find_compiler
    return find_compiler()


def _c_abi(comp):
    from .c_backend import compiler_key
    return compiler_key(comp)


def _c_build(programs, prepared, module, build_dir, comp, version):
    from .c_backend import build_extension, iter_sources
    from .numeric_model import method_docs
    robot = prepared.robot
    # the units are compiled as they are printed (a long chain's first while the others print)
    sources = iter_sources(programs, n=robot.n, m=len(prepared.free), module=module, robot_name=robot.name,
                           param_names=prepared.free, version=version, docs=method_docs())
    t_cc = time.perf_counter()
    target = build_extension(sources, module, build_dir, comp)
    return {"file": target.name, "compiler": comp.path, "flags": comp.flags(),
            "compile_seconds": round(time.perf_counter() - t_cc, 3)}


def _c_load(file, manifest, defaults, *, threads=None):
    import importlib.machinery
    import importlib.util
    import sys
    name = manifest["module"]
    module = sys.modules.get(name)
    if module is None:
        loader = importlib.machinery.ExtensionFileLoader(name, str(file))
        spec = importlib.util.spec_from_file_location(name, str(file), loader=loader)
        module = importlib.util.module_from_spec(spec)
        loader.exec_module(module)
        sys.modules[name] = module
    kernel = module.Kernel(defaults, threads=threads)
    return kernel, module.width


def _py_abi(_):
    import sys
    return sys.implementation.cache_tag


def _numpy_build(programs, prepared, module, build_dir, _, version):
    from .numpy_backend import generate_module
    robot = prepared.robot
    text = generate_module(programs, n=robot.n, m=len(prepared.free), robot_name=robot.name, version=version,
                           param_names=prepared.free)
    target = build_dir / f"{module}.py"
    target.write_text(text, encoding="utf-8")
    return {"file": target.name}


def _numpy_load(file, manifest, defaults):
    import hashlib

    from .numpy_backend import NumpyKernel, load_module
    data = Path(file).read_bytes()
    if manifest.get("sha256") and hashlib.sha256(data).hexdigest() != manifest["sha256"]:
        raise KrondynError(f"{file}: changed while being loaded; run again")
    module = load_module(manifest["module"], str(file), data)
    return NumpyKernel(module, defaults), None


def _require(backend: str):
    """The JAX / CasADi package, or a one-line error naming the extra to install."""
    from .jax_backend import require
    require(backend, backend)
    return None


def _module_build(backend, programs, prepared, module, build_dir, _, version):
    """Write the JAX or CasADi module (plain Python source, loaded like the NumPy one)."""
    from .casadi_backend import casadi_source
    from .jax_backend import jax_source
    write = {"jax": jax_source, "casadi": casadi_source}[backend]
    robot = prepared.robot
    has_friction = any(link.actuator is not None for link in robot.links)
    from .extras import extra_programs
    from .jax_backend import revolute_flags
    text = write(programs, n=robot.n, m=len(prepared.free), robot_name=robot.name, version=version,
                 param_names=prepared.free, has_friction=has_friction,
                 extra=extra_programs(prepared), revolute=revolute_flags(robot))
    target = build_dir / f"{module}.py"
    target.write_text(text, encoding="utf-8")
    return {"file": target.name}


def _module_load(file, manifest, defaults):
    import hashlib

    from .numpy_backend import load_module
    data = Path(file).read_bytes()
    if manifest.get("sha256") and hashlib.sha256(data).hexdigest() != manifest["sha256"]:
        raise KrondynError(f"{file}: changed while being loaded; run again")
    return load_module(manifest["module"], str(file), data), None


def _module_model(backend, module, **kwargs):
    if backend == "jax":
        from .jax_backend import JaxModel as cls
    else:
        from .casadi_backend import CasadiModel as cls
    return cls(module, **kwargs)


BACKENDS: dict[str, Builder] = {
    "c": Builder(_c_toolchain, _c_abi, _c_build, _c_load, needs_toolchain=True, threaded=True),
    "numpy": Builder(lambda: None, _py_abi, _numpy_build, _numpy_load),
    "jax": Builder(lambda: _require("jax"), _py_abi, lambda *a: _module_build("jax", *a), _module_load,
                   model=lambda *a, **k: _module_model("jax", *a, **k)),
    "casadi": Builder(lambda: _require("casadi"), _py_abi, lambda *a: _module_build("casadi", *a), _module_load,
                      model=lambda *a, **k: _module_model("casadi", *a, **k)),
}
_FALLBACK = "numpy"   # where the C backend cannot be used


def _ops(programs) -> dict:
    return {name: p.ops()["total"] for name, p in programs.items()}


def compile(robot: Robot, backend: Backend | None = None, free=None, *, method: Method = "spatial",
            cse: bool = True, cache: bool = True, cache_dir: str | os.PathLike | None = None,
            quiet: bool = False, threads: int | None = None) -> NumericModel:
    r"""A numeric model of *robot*: M, C, g, τ, q̈, Ṁ, ∂M/∂q for one state or a batch.

    The robot's parameter values are folded into the generated code (exact
    trigonometry for exact angles: α = π/2 gives cos α = 0); the names in
    *free* stay runtime inputs (``params=``).

    Parameters
    ----------
    robot : Robot
        From :func:`krondyn.load`.
    backend : {"c", "numpy", "jax", "casadi"}, optional
        ``"c"`` (default): C built with the machine's compiler into an
        extension module loaded in-process; where no compiler is found (or the
        build fails) a :class:`CompilerWarning` says so and the NumPy backend
        is used. ``"numpy"``: generated Python, vectorised over batches.
        ``"jax"``: pure ``jax.numpy`` functions (a
        :class:`~krondyn.codegen.jax_backend.JaxModel`; ``pip install
        'krondyn[jax]'``). ``"casadi"``: ``casadi.Function`` objects (a
        :class:`~krondyn.codegen.casadi_backend.CasadiModel`; ``pip install
        'krondyn[casadi]'``).
    free : None, "inertial" or sequence of str
        Runtime parameters: names of the robot's parameters, or
        ``"inertial"`` for all ten inertial parameters of every link
        (``m1, c1x, c1y, c1z, I1xx, I1yy, I1zz, I1xy, I1xz, I1yz, m2, …``; the naming scheme of
        ``docs/conventions.md``).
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
    threads : int or None, keyword-only
        C backend: how many threads a batch call uses by default — None (default)
        every processor the process may run on, 1 one thread; each call can
        override it (``model.MCg(Q, QD, threads=1)``). Small batches run in one
        thread whatever this says, and the results do not depend on it (bit for
        bit). The NumPy backend runs in one thread. Not part of the cache key.

    Returns
    -------
    NumericModel

    Raises
    ------
    KrondynError
        Bad *free* names, parameters without values, a bad option;
        :class:`~krondyn.errors.LimitError` for generated source over the size
        limit (``docs/security.md``).

    Warns
    -----
    CompilerWarning
        No C compiler, or the build failed or ran past its time limit: NumPy is used.
    CacheWarning
        The cache cannot be written: the model is built in a temporary directory.

    Examples
    --------
    >>> import numpy as np, krondyn
    >>> model = krondyn.compile(krondyn.load("planar2r"), backend="numpy", cache=False)
    >>> model.M(np.zeros(2)).shape
    (2, 2)
    """
    request = CompileRequest(robot, backend or "c", method, free, cse, cache, cache_dir, quiet, threads)
    return compile_request(request)


def compile_request(request: CompileRequest) -> NumericModel:
    """Run one :class:`CompileRequest`: prepare, look up the cache, generate, build, load.

    Where the C backend has no compiler, or its build fails, a
    :class:`CompilerWarning` says so and the NumPy backend is used.
    """
    from .prepare import prepare

    t0 = time.perf_counter()
    with Progress(quiet=request.quiet) as progress:
        progress.stage("preparing")
        prepared = prepare(request.robot, request.free, options=request.options)
        builder = BACKENDS[request.backend]
        toolchain = builder.toolchain()
        if builder.needs_toolchain and toolchain is None:
            warnings.warn(CompilerWarning(
                "no C compiler found (looked for $CC, the compiler Python was built with, cc, gcc, "
                "clang); using the NumPy backend. Install gcc or clang for the compiled backend."),
                stacklevel=3)
            request = replace(request, backend=_FALLBACK)
        try:
            return _build_or_uncached(request, prepared, toolchain, progress, t0)
        except KrondynError as exc:
            from .c_backend import CompileError
            if request.backend == _FALLBACK or not isinstance(exc, CompileError):
                raise
            warnings.warn(CompilerWarning(f"the C build failed; using the NumPy backend.\n{exc}"), stacklevel=3)
            return _build_or_uncached(replace(request, backend=_FALLBACK), prepared, None, progress, t0)


def _build_or_uncached(request: CompileRequest, prepared, toolchain, progress, t0) -> NumericModel:
    """:func:`_build`; if the cache cannot be written (EROFS, ENOSPC, EACCES, not our
    directory), say so with a :class:`CacheWarning` and build in a temporary directory."""
    from .cache import CacheError
    if not request.cache:
        return _build(request, prepared, toolchain, progress, t0)
    try:
        return _build(request, prepared, toolchain, progress, t0)
    except (OSError, CacheError) as exc:
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        where = getattr(exc, "filename", None) or request.cache_dir or "the cache directory"
        warnings.warn(CacheWarning(f"cannot use the cache ({where}: {why}); building in a temporary "
                                   "directory, not cached"), stacklevel=4)
        return _build(replace(request, cache=False), prepared, toolchain, progress, t0)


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


def _key(prepared, backend: str, toolchain) -> str:
    import hashlib

    from . import cache as cache_mod
    extra = BACKENDS[backend].abi(toolchain)
    text = (f"{prepared.key}\nbackend={backend}\nabi={extra}\ncache-format={cache_mod.FORMAT}"
            f"\ngenerator={generator_hash()}")
    return hashlib.sha256(text.encode()).hexdigest()


def _build(request: CompileRequest, prepared, toolchain, progress, t0) -> NumericModel:
    from .. import __version__ as version
    from . import cache as cache_mod

    from .extras import ExtraRequest

    backend = request.backend
    key = _key(prepared, backend, toolchain)
    robot = prepared.robot
    # the task-space and derivative module, built on first use (codegen/extras.py)
    extra = ExtraRequest(prepared=prepared, backend=backend, compiler=toolchain, cse=request.cse,
                         cache=request.cache, cache_dir=request.cache_dir, key=key, version=version) \
        if backend in ("c", "numpy") else None
    if request.cache:
        root = cache_mod.open_root(request.cache_dir)
        progress.stage("looking up the cache")
        entry, why = cache_mod.lookup(root, key, backend=backend, version=version)
        if entry is not None:
            progress.stage("loading")
            return _load(request, entry.path, entry.manifest, prepared, "hit", time.perf_counter() - t0, extra)
    else:
        root = Path(tempfile.mkdtemp(prefix="krondyn-"))
        os.chmod(root, 0o700)
    build_dir = cache_mod.new_build_dir(root)
    try:
        progress.stage("generating code")
        t_gen = time.perf_counter()
        from .c_backend import check_joint_count
        check_joint_count(robot.n, robot.name)
        programs = METHODS[request.method](robot, prepared.free, cse=request.cse)
        module = cache_mod.module_name(key, "main")
        gen_seconds = time.perf_counter() - t_gen
        manifest = {"krondyn": version, "backend": backend, "module": module, "robot": robot.name,
                    "robot_hash": prepared.robot_hash, "n": robot.n, "free": list(prepared.free),
                    "part": "main", "method": request.method, "cse": request.cse, "ops": _ops(programs),
                    "generate_seconds": round(gen_seconds, 3)}
        progress.stage(f"compiling ({Path(toolchain.path).name})" if toolchain is not None else "writing")
        manifest.update(BACKENDS[backend].build(programs, prepared, module, build_dir, toolchain, version))
        if request.cache:
            entry = cache_mod.publish(root, key, build_dir, manifest)
            progress.stage("loading")
            return _load(request, entry.path, entry.manifest, prepared, "built", time.perf_counter() - t0, extra)
        progress.stage("loading")
        return _load(request, build_dir, dict(manifest, key=key), prepared, "off", time.perf_counter() - t0, extra)
    finally:
        if build_dir.exists() and (not request.cache or build_dir.name.startswith("tmp-")):
            shutil.rmtree(build_dir, ignore_errors=True)
        if not request.cache:
            shutil.rmtree(root, ignore_errors=True)


def _load(request: CompileRequest, path: Path, manifest: dict, prepared, status: str, seconds: float,
          extra=None) -> NumericModel:
    import numpy as np

    defaults = np.array(prepared.defaults, dtype=float)
    builder = BACKENDS[manifest["backend"]]
    options = {"threads": request.threads} if builder.threaded else {}
    kernel, width = builder.load(path / manifest["file"], manifest, defaults, **options)
    has_friction = any(link.actuator is not None for link in prepared.robot.links)
    info = {"key": manifest.get("key"), "cache": status, "path": str(path), "seconds": seconds,
            "method": manifest.get("method"), "width": width, "ops": manifest.get("ops"),
            "compiler": manifest.get("compiler"), "n": manifest["n"], "build_id": manifest.get("build_id"),
            "robot_hash": prepared.robot_hash}
    wrap = BACKENDS[manifest["backend"]].model
    if wrap is not None:
        return wrap(kernel, robot=request.robot, free=prepared.free, params=defaults,
                    has_friction=has_friction, info=info)
    return NumericModel(kernel, backend=manifest["backend"], robot=request.robot,
                        free=prepared.free, has_friction=has_friction, info=info, extra=extra)
