"""The task-space and derivative kernels, built on first use.

:func:`krondyn.compile` builds only M, C, g, τ, q̈ (the main module), so that
it stays as fast as before. The first call of ``fk``, ``jacobian``,
``jacobian_dot_qd``, ``tau_derivatives``, ``qdd_derivatives`` or ``linearize``
on a model builds a second module — a C extension or a NumPy module like the
first, from the programs of :mod:`krondyn.codegen.taskspace` and
:mod:`krondyn.codegen.spatial` (``kin``, ``M``, ``tau``, ``friction`` and
``dtau``, :func:`krondyn.codegen.derivatives.rnea_derivatives`) — and caches it on disk under its
own key (the main key + ``part=extra``), so that later processes load it in
milliseconds.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from ..robot import JointType

__all__ = ["ExtraRequest", "extra_programs", "load_extra"]


@dataclass(frozen=True)
class ExtraRequest:
    """What the extra module of one compiled model is built from."""
    prepared: object          # krondyn.codegen.prepare.Prepared
    backend: str              # "c" | "numpy"
    compiler: object          # c_backend.Compiler or None
    cse: bool
    cache: bool
    cache_dir: object
    key: str                  # the main module's key
    version: str


def extra_programs(prepared, *, cse: bool = True) -> dict:
    """The programs of the extra module (name → Program): ``kin``, ``M``,
    ``tau``, ``friction``, ``dtau`` (:func:`~krondyn.codegen.spatial.spatial_programs`
    with ``derivatives=True``), ``fk``, ``fkd`` (:mod:`krondyn.codegen.taskspace`)."""
    from .spatial import spatial_programs
    from .taskspace import taskspace_programs

    robot, free = prepared.robot, prepared.free
    programs = {k: v for k, v in spatial_programs(robot, free, cse=cse, derivatives=True).items()
                if k in ("kin", "M", "tau", "friction", "dtau")}
    programs.update(taskspace_programs(robot, free, cse=cse))
    return programs


def _method_docs() -> dict:
    from .numeric_model import method_docs
    return method_docs()


def load_extra(req: ExtraRequest):
    """The extra module's kernel class for *req*: a callable ``params → kernel``
    (built, or loaded from the cache)."""
    from . import cache as cache_mod

    key = hashlib.sha256(f"{req.key}\npart=extra".encode()).hexdigest()
    if req.cache:
        root = cache_mod.open_root(req.cache_dir)
        entry, _ = cache_mod.lookup(root, key, backend=req.backend, version=req.version)
        if entry is not None:
            return _load(entry.path, entry.manifest)
    else:
        root = Path(tempfile.mkdtemp(prefix="krondyn-"))
        os.chmod(root, 0o700)
    build_dir = cache_mod.new_build_dir(root)
    try:
        t0 = time.perf_counter()
        prepared = req.prepared
        robot = prepared.robot
        programs = extra_programs(prepared, cse=req.cse)
        n, m = robot.n, len(prepared.free)
        revolute = tuple(link.joint is JointType.REVOLUTE for link in robot.links)
        module = cache_mod.module_name(key, "extra")
        manifest = {"krondyn": req.version, "backend": req.backend, "module": module, "robot": robot.name,
                    "robot_hash": prepared.robot_hash, "n": n, "free": list(prepared.free), "part": "extra",
                    "ops": {k: p.ops()["total"] for k, p in programs.items()},
                    "generate_seconds": round(time.perf_counter() - t0, 3)}
        if req.backend == "c":
            from .c_backend import build_extension, generate_sources
            sources = generate_sources(programs, n=n, m=m, module=module, robot_name=robot.name,
                                       param_names=prepared.free, version=req.version, part="extra",
                                       docs=_method_docs(), revolute=revolute)
            t_cc = time.perf_counter()
            target = build_extension(sources, module, build_dir, req.compiler)
            manifest.update(file=target.name, compiler=req.compiler.path, flags=req.compiler.flags(),
                            compile_seconds=round(time.perf_counter() - t_cc, 3))
        else:
            from .numpy_backend import generate_module
            text = generate_module(programs, n=n, m=m, robot_name=robot.name, version=req.version,
                                   param_names=prepared.free, part="extra", revolute=revolute)
            target = build_dir / f"{module}.py"
            target.write_text(text, encoding="utf-8")
            manifest.update(file=target.name)
        if req.cache:
            entry = cache_mod.publish(root, key, build_dir, manifest)
            return _load(entry.path, entry.manifest)
        return _load(build_dir, manifest)
    finally:
        if build_dir.exists() and (not req.cache or build_dir.name.startswith("tmp-")):
            shutil.rmtree(build_dir, ignore_errors=True)
        if not req.cache:
            shutil.rmtree(root, ignore_errors=True)


def _load(path: Path, manifest: dict):
    import sys

    file = path / manifest["file"]
    name = manifest["module"]
    if manifest["backend"] == "c":
        import importlib.machinery
        import importlib.util
        module = sys.modules.get(name)
        if module is None:
            loader = importlib.machinery.ExtensionFileLoader(name, str(file))
            spec = importlib.util.spec_from_file_location(name, str(file), loader=loader)
            module = importlib.util.module_from_spec(spec)
            loader.exec_module(module)
            sys.modules[name] = module
        cls = module.Kernel
        return lambda params, threads=None: cls(params, threads=threads)
    from ..errors import KrondynError
    from .numpy_backend import NumpyExtraKernel, load_module
    data = file.read_bytes()
    if manifest.get("sha256") and hashlib.sha256(data).hexdigest() != manifest["sha256"]:
        raise KrondynError(f"{file}: changed while being loaded; run again")
    module = load_module(name, str(file), data)
    return lambda params: NumpyExtraKernel(module, params)
