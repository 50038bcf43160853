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
import time
import warnings
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Literal

from ..errors import CacheWarning, CompilerWarning, KrondynError, OptionError
from ..progress import Progress
from ..robot import Robot
from .backend import PartRequest, part_key
from .extras import extra_programs
from .limits import check_joint_count
from .mimic import mimic_programs
from .front import CompiledModel
from .numeric_model import NumericModel
from .pysource import revolute_flags, support_flags
from ..version import __version__

__all__ = ["compile", "CompileRequest", "CompiledModel", "NumericModel", "CompilerWarning", "CacheWarning", "BACKENDS", "METHODS"]

Backend = Literal["c", "numpy", "jax", "casadi"]
Method = Literal["spatial", "closed-form"]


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
            from ..robot import require_robot
            require_robot(self.robot)                       # the API's one error for what is not a Robot
        if self.robot.floating:
            _check_floating(self.robot, self.method)
        if self.backend not in BACKENDS:
            raise OptionError(f"backend: expected one of {', '.join(map(repr, BACKENDS))}, got {self.backend!r}")
        if self.method not in METHODS:
            raise OptionError(f"method: expected one of {', '.join(map(repr, METHODS))}, got {self.method!r}")
        if isinstance(self.free, list):
            object.__setattr__(self, "free", tuple(self.free))
        if self.cache_dir is not None:
            object.__setattr__(self, "cache_dir", os.fspath(self.cache_dir))
        if self.threads is not None and (isinstance(self.threads, bool) or not isinstance(self.threads, int)
                                         or self.threads < 1):
            raise OptionError(f"threads: expected None (every processor) or a positive integer, got {self.threads!r}")

    @property
    def options(self) -> str:
        """The code-generation options that enter the cache key."""
        return f"method={self.method};cse={self.cse}"


def _check_floating(robot, method) -> None:
    """What a floating base does not take yet: the closed-form method, mimic joints."""
    from ..errors import FloatingBaseError
    if method != "spatial":
        raise OptionError(f"method: {method!r} takes a fixed base only; a floating base is compiled by "
                          "method='spatial' (the default)")
    if robot.has_mimic:
        raise FloatingBaseError(f"{robot.source}: base: floating bases with mimic joints are not compiled yet "
                                "(load the robot with mimic=False: the mimic joints become independent joints)")


# --- methods: name -> function(robot, free, *, cse) -> {kernel name: Program} -----------------

def _spatial(robot, free, *, cse):
    from .spatial import spatial_programs
    return spatial_programs(robot, free, cse=cse)


def _closed_form(robot, free, *, cse):
    from .closed_form import closed_form_programs
    return closed_form_programs(robot, free, cse=cse)


METHODS: dict[str, Callable] = {"spatial": _spatial, "closed-form": _closed_form}


# --- backends: name -> Backend (the contract: krondyn/codegen/backend.py) --------------------

def _sources_of(part):
    """What a C or NumPy module of *part* is printed from: n, m, names, the joints' kinds."""
    robot = part.prepared.robot
    revolute = revolute_flags(robot) if part.name == "extra" else ()
    support = support_flags(robot) if part.name == "extra" else ()
    return dict(n=robot.nv, m=len(part.prepared.free), robot_name=robot.name, param_names=part.prepared.free,
                version=part.version, part=part.name, revolute=revolute, support=support)


class _CBackend:
    """The C extension (:mod:`krondyn.codegen.c_backend`): threaded batches, both parts."""
    name, needs_toolchain, threaded, parts = "c", True, True, ("main", "extra")

    def toolchain(self):
        from .c_backend import find_compiler
        return find_compiler()

    def abi(self, comp):
        from .c_backend import compiler_key
        return compiler_key(comp)

    def write(self, part, build_dir, comp):
        from .c_backend import build_extension, iter_sources
        from .numeric_model import method_docs
        # the units are compiled as they are printed (a long chain's first while the others print)
        kwargs = _sources_of(part)
        robot = part.prepared.robot
        if robot.floating:          # its methods also take q (nq entries): templates/common.c
            from .floating import base_gravity_numbers
            kwargs["world_gravity"] = tuple(base_gravity_numbers(robot, part.prepared.free))
        if part.name == "extra":    # the names its link argument takes (codegen/taskspace.py)
            from .taskspace import frame_numbers
            kwargs["frame_names"] = frame_numbers(robot)
        sources = iter_sources(part.programs, module=part.module, docs=method_docs(), **kwargs)
        t_cc = time.perf_counter()
        target = build_extension(sources, part.module, build_dir, comp)
        return {"file": target.name, "compiler": comp.path, "flags": comp.flags(),
                "compile_seconds": round(time.perf_counter() - t_cc, 3)}

    def kernel(self, module, part, params, *, threads=None):
        return module.Kernel(params, threads=threads)


class _PythonModule:
    """A generated Python module, loaded from its verified bytes: what the NumPy, JAX and CasADi
    backends share."""
    needs_toolchain, threaded = False, False

    def toolchain(self):
        return None

    def abi(self, _):
        import sys
        return sys.implementation.cache_tag

    def write(self, part, build_dir, _):
        target = build_dir / f"{part.module}.py"
        target.write_text(self.source(part), encoding="utf-8")
        return {"file": target.name}


class _NumpyBackend(_PythonModule):
    """Generated NumPy (:mod:`krondyn.codegen.numpy_backend`), both parts."""
    name, parts = "numpy", ("main", "extra")

    def source(self, part):
        from .numpy_backend import generate_module
        return generate_module(part.programs, **_sources_of(part))

    def kernel(self, module, part, params, *, threads=None):
        from .numpy_backend import NumpyExtraKernel, NumpyKernel
        return (NumpyKernel if part == "main" else NumpyExtraKernel)(module, params)


class _TracedBackend(_PythonModule):
    """JAX or CasADi: one module with every method; its model class is the kernel."""
    parts = ("main",)

    def __init__(self, name):
        self.name = name

    def toolchain(self):
        """The JAX / CasADi package, or a one-line error naming the extra to install."""
        from .pysource import require
        require(self.name, self.name)
        return None

    def source(self, part):
        from .casadi_backend import casadi_source
        from .extras import extra_programs
        from .jax_backend import jax_source
        write = {"jax": jax_source, "casadi": casadi_source}[self.name]
        robot = part.prepared.robot
        return write(part.programs, n=robot.nv, m=len(part.prepared.free), robot_name=robot.name,
                     version=part.version, param_names=part.prepared.free, has_friction=_has_friction(robot),
                     extra=extra_programs(part.prepared), revolute=revolute_flags(robot),
                     support=support_flags(robot))

    def model(self, module, **kwargs):
        if self.name == "jax":
            from .jax_backend import JaxModel as cls
        else:
            from .casadi_backend import CasadiModel as cls
        return cls(module, **kwargs)


def _has_friction(robot) -> bool:
    return any(link.actuator is not None for link in robot.links)


BACKENDS: dict[str, object] = {"c": _CBackend(), "numpy": _NumpyBackend(), "jax": _TracedBackend("jax"),
                               "casadi": _TracedBackend("casadi")}
_FALLBACK = "numpy"   # where the C backend cannot be used


def compile(robot: Robot, backend: Backend | None = None, free=None, *, method: Method = "spatial",
            cse: bool = True, cache: bool = True, cache_dir: str | os.PathLike | None = None,
            quiet: bool = False, threads: int | None = None) -> CompiledModel:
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
    CompiledModel
        A :class:`~krondyn.codegen.numeric_model.NumericModel` (C, NumPy), a
        :class:`~krondyn.codegen.jax_backend.JaxModel` or a
        :class:`~krondyn.codegen.casadi_backend.CasadiModel`: one interface,
        :class:`~krondyn.codegen.front.CompiledModel`.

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


def compile_request(request: CompileRequest) -> CompiledModel:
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


def _build_or_uncached(request: CompileRequest, prepared, toolchain, progress, t0) -> CompiledModel:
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


def _with_mimic(model, request: CompileRequest):
    """A model of a robot with mimic joints answers fk, jacobian and jacobian_dot_qd of every
    frame from the model of its full robot, same backend, made on first use
    (:meth:`CompiledModel._mimic_frames`)."""
    if request.robot.has_mimic:
        made = []

        def full():
            if not made:
                made.append(compile_request(replace(request, robot=request.robot.without_mimic(), quiet=True)))
            return made[0]
        model._mimic = full
    return model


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


def _build(request: CompileRequest, prepared, toolchain, progress, t0) -> CompiledModel:
    """Build (or load from the cache) the main part of the model; the others are built on
    first use through the same path (:func:`krondyn.codegen.backend.build_part`)."""
    from .backend import build_part

    backend = BACKENDS[request.backend]
    key = _key(prepared, request.backend, toolchain)
    robot = prepared.robot
    check_joint_count(robot.n, robot.name)
    base = {"krondyn": __version__, "backend": backend.name, "robot": robot.name,
            "robot_hash": prepared.robot_hash, "n": robot.nv, "free": list(prepared.free)}
    # mimic joints: the programs of the full robot, projected onto the coordinates (codegen/mimic.py)
    main = PartRequest(backend, "main", lambda: mimic_programs(
                           robot, lambda r: METHODS[request.method](r, prepared.free, cse=request.cse)),
                       prepared, toolchain, key, request.cache, request.cache_dir, __version__,
                       dict(base, method=request.method, cse=request.cse))
    module, manifest, path, status = build_part(main, progress)
    # the task-space and derivative part, built on first use (codegen/extras.py)
    extra = None
    if "extra" in backend.parts:
        extra = replace(main, part="extra", key=part_key(key, "extra"),
                        programs=lambda: extra_programs(prepared, cse=request.cse),
                        manifest=dict(base, part="extra"))
    return _load(request, module, manifest, path, prepared, status, time.perf_counter() - t0, extra)


def _load(request: CompileRequest, module, manifest: dict, path: Path, prepared, status: str, seconds: float,
          extra=None) -> CompiledModel:
    import numpy as np

    defaults = np.array(prepared.defaults, dtype=float)
    backend = BACKENDS[manifest["backend"]]
    has_friction = _has_friction(prepared.robot)
    info = {"key": manifest.get("key"), "cache": status, "path": str(path), "seconds": seconds,
            "method": manifest.get("method"), "width": getattr(module, "width", None), "ops": manifest.get("ops"),
            "compiler": manifest.get("compiler"), "n": manifest["n"], "build_id": manifest.get("build_id"),
            "robot_hash": prepared.robot_hash}
    if hasattr(backend, "model"):
        model = backend.model(module, robot=request.robot, free=prepared.free, params=defaults,
                              has_friction=has_friction, info=info)
    else:
        threads = {"threads": request.threads} if backend.threaded else {}
        kernel = backend.kernel(module, "main", defaults, **threads)
        model = NumericModel(kernel, backend=backend.name, robot=request.robot, free=prepared.free,
                             has_friction=has_friction, info=info, extra=extra)
    if request.robot.floating:
        return _floating(model, request)
    return _with_mimic(model, request)


def _floating(inner, request: CompileRequest):
    """The model of a floating robot: :class:`~krondyn.codegen.floating.FloatingModel` over the
    kernels of z = [g_B, 0, joints] (*inner*; its frames from the same kernels' fk program)."""
    from .floating import FloatingModel
    return FloatingModel(inner)
