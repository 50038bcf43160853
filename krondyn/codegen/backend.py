"""The backend contract: how a set of programs becomes callables, and the one path every
compiled part takes through the cache.

A compiled model has *parts*, each a set of programs built into one module:

* ``"main"`` — M, C, g, τ, q̈, Ṁ, ∂M/∂q, friction (built by :func:`krondyn.compile`);
* ``"extra"`` — fk, Jacobians, J̇q̇, ∂τ/∂q, ∂τ/∂q̇ (:mod:`krondyn.codegen.extras`), built on
  the first call that needs it (the C and NumPy backends; the JAX and CasADi modules hold
  both parts in one module).

A :class:`Backend` says how to find its tool chain, what besides the code decides whether a
built module can be reused (:meth:`Backend.abi`), how to write (and build) a part into a
directory (:meth:`Backend.write`) and how to make a part's kernel from the loaded module
(:meth:`Backend.kernel`). :func:`build_part` is the one way a part is looked up in the cache,
generated, built, published and loaded (:func:`load_module`: one hash check before loading,
for every backend and part).
"""
from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import os
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Protocol

from ..errors import KrondynError

__all__ = ["Backend", "Part", "PartRequest", "build_part", "load_module", "load_source", "part_key"]

class Backend(Protocol):
    """What a backend is (each backend module's adapter in :data:`krondyn.codegen.BACKENDS`).

    Attributes
    ----------
    name : str
        ``"c"``, ``"numpy"``, ``"jax"`` or ``"casadi"``.
    needs_toolchain : bool
        Whether :meth:`toolchain` returning None makes the backend unavailable (C: no compiler).
    threaded : bool
        Whether kernels take the keyword ``threads`` (the default of batch calls).
    parts : tuple of str
        The parts it builds (``("main", "extra")``, or ``("main",)`` where the main module
        holds everything).
    """
    name: str
    needs_toolchain: bool
    threaded: bool
    parts: tuple

    def toolchain(self) -> object | None:
        """The tool chain (a C compiler), or None where the backend needs none."""

    def abi(self, toolchain) -> str:
        """What, besides the generated code, decides whether a built module can be reused."""

    def write(self, part: "Part", build_dir: Path, toolchain) -> dict:
        """Write (and build) *part* into *build_dir*; the manifest entries it adds (at least ``file``)."""

    def kernel(self, module, part: str, params, *, threads=None):
        """The callable object of *part* over the loaded *module*, with default parameters *params*."""


@dataclass(frozen=True)
class Part:
    """One part to write: its programs and what its module needs to know."""
    name: str                 # "main" | "extra"
    programs: dict
    prepared: object          # krondyn.codegen.prepare.Prepared
    module: str               # the module's name
    version: str


@dataclass(frozen=True)
class PartRequest:
    """Everything :func:`build_part` needs for one part of one model.

    Attributes
    ----------
    backend : Backend
    part : str
    programs : callable () -> dict
        Generates the part's programs (called only when the cache has no entry).
    prepared : Prepared
    toolchain : object or None
    key : str
        The part's cache key (:func:`part_key`).
    cache : bool
    cache_dir : str or None
    version : str
    manifest : dict
        Entries the manifest starts from (robot, n, method, …).
    """
    backend: object
    part: str
    programs: Callable
    prepared: object
    toolchain: object
    key: str                  # its module is named by krondyn.codegen.cache.module_name(key, part)
    cache: bool
    cache_dir: object
    version: str
    manifest: dict


def part_key(main_key: str, part: str) -> str:
    """The cache key of *part* of the model whose main key is *main_key*."""
    return main_key if part == "main" else hashlib.sha256(f"{main_key}\npart={part}".encode()).hexdigest()


def build_part(req: PartRequest, progress=None) -> tuple[object, dict, Path, str]:
    """Look *req* up in the cache, or generate, build and publish it; load it.

    Returns
    -------
    (module, manifest, path, status)
        The loaded module, its manifest, the directory it was loaded from and the cache status
        (``"hit"``, ``"built"`` or ``"off"``).
    """
    from . import cache as cache_mod

    def stage(text):
        if progress is not None:
            progress.stage(text)

    backend = req.backend
    if req.cache:
        root = cache_mod.open_root(req.cache_dir)
        stage("looking up the cache")
        entry, _ = cache_mod.lookup(root, req.key, backend=backend.name, version=req.version)
        if entry is not None:
            stage("loading")
            return load_module(entry.path, entry.manifest), entry.manifest, entry.path, "hit"
    else:
        root = Path(tempfile.mkdtemp(prefix="krondyn-"))
        os.chmod(root, 0o700)
    build_dir = cache_mod.new_build_dir(root)
    try:
        stage("generating code")
        t_gen = time.perf_counter()
        programs = req.programs()
        module = cache_mod.module_name(req.key, req.part)
        manifest = dict(req.manifest, module=module, part=req.part, ops={name: p.ops()["total"] for name, p in programs.items()},
                        generate_seconds=round(time.perf_counter() - t_gen, 3))
        toolchain = req.toolchain
        stage(f"compiling ({Path(toolchain.path).name})" if toolchain is not None else "writing")
        manifest.update(backend.write(Part(req.part, programs, req.prepared, module, req.version), build_dir,
                                      toolchain))
        if req.cache:
            entry = cache_mod.publish(root, req.key, build_dir, manifest)
            stage("loading")
            return load_module(entry.path, entry.manifest), entry.manifest, entry.path, "built"
        stage("loading")
        manifest = dict(manifest, key=req.key)
        return load_module(build_dir, manifest), manifest, build_dir, "off"
    finally:
        if build_dir.exists() and (not req.cache or build_dir.name.startswith("tmp-")):
            shutil.rmtree(build_dir, ignore_errors=True)
        if not req.cache:
            shutil.rmtree(root, ignore_errors=True)


def load_module(path: Path, manifest: dict):
    """Import the built module of *manifest* from directory *path*, once per process.

    A generated Python module (NumPy, JAX, CasADi) is read once, its sha256 compared with the
    manifest's, and executed from those verified bytes (never re-read); an extension module
    (C) is loaded by importlib's extension loader from the file the cache verified.
    """
    file = Path(path) / manifest["file"]
    name = manifest["module"]
    module = sys.modules.get(name)
    if module is not None and manifest["backend"] == "c":
        return module
    if manifest["backend"] == "c":
        loader = importlib.machinery.ExtensionFileLoader(name, str(file))
        spec = importlib.util.spec_from_file_location(name, str(file), loader=loader)
        module = importlib.util.module_from_spec(spec)
        loader.exec_module(module)
        sys.modules[name] = module
        return module
    data = file.read_bytes()
    if manifest.get("sha256") and hashlib.sha256(data).hexdigest() != manifest["sha256"]:
        raise KrondynError(f"{file}: changed while being loaded; run again")
    return load_source(name, str(file), data)


class _VerifiedSourceLoader(importlib.machinery.SourceFileLoader):
    """Import a module from source bytes already read and verified (no
    bytecode cache, so nothing unverified is ever executed)."""

    def __init__(self, fullname, path, data: bytes):
        super().__init__(fullname, path)
        self._data = data

    def get_data(self, path):
        if path == self.path:
            return self._data
        raise OSError(f"{path}: not read by this loader")

    def get_code(self, fullname):
        return self.source_to_code(self._data, self.path)


def load_source(name: str, path: str, data: bytes):
    """Import the generated module at *path* whose verified content is *data*."""
    loader = _VerifiedSourceLoader(name, path, data)
    spec = importlib.util.spec_from_file_location(name, path, loader=loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module
