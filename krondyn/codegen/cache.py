"""The on-disk cache of built numeric models.

Layout: ``<root>/<key>/`` per entry, where *key* is the sha256 (hex) of the
folded robot description, the requested options, the krondyn version, the
backend and the compiler / Python ABI. An entry holds the built module (a
shared object or a ``.py`` file), the generated sources, and
``manifest.json``::

    {"format": 1, "krondyn": "0.1.0", "key": "...", "backend": "c",
     "module": "_kd_…", "file": "_kd_….so", "size": 123456, "sha256": "...",
     "build_id": "...", "created": "2026-…", "robot": "panda", "n": 7, ...}

Rules:

* the root and every entry are private directories (mode 0700); a root owned
  by another user is refused;
* an entry is built in a temporary directory under the root and published
  with one ``os.rename`` (atomic), so a reader sees a complete entry or none;
  concurrent builders of one key all succeed: the first rename wins and the
  others load the winner's entry (:func:`publish`);
* each part of a model (``"main"``, ``"extra"``: :data:`PARTS`) has the one module
  name :func:`module_name` gives for its key; any other name is refused;
* before loading, the manifest's format, version, key and backend must match
  and the file's size and sha256 must equal the manifest's — otherwise the
  entry is discarded and rebuilt, never loaded;
* nothing is unpickled: the manifest is JSON, the module is loaded by
  importlib from the verified file.

``KRONDYN_CACHE_DIR`` chooses the root (read by :func:`default_root` only);
the default is the user's cache directory (``$XDG_CACHE_HOME/krondyn``,
``~/.cache/krondyn``; ``~/Library/Caches/krondyn`` on macOS;
``%LOCALAPPDATA%\\krondyn\\Cache`` on Windows).
"""
from __future__ import annotations

import errno
import hashlib
import json
import os
import re
import shutil
import stat
import sys
import tempfile
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from ..errors import CacheError, KrondynError

__all__ = ["CacheError", "default_root", "open_root", "Entry", "lookup", "publish", "new_build_dir",
           "entries", "clear", "FORMAT", "PARTS", "module_name", "valid_module_name"]

FORMAT = 1
_KEY_RE = re.compile(r"^[0-9a-f]{64}$")
#: the module-name prefix of each part of a compiled model: the main module (M, C, g, τ, q̈) and
#: the task-space / derivative module built on first use (``codegen/extras.py``)
PARTS = {"main": "_kd_", "extra": "_kdx_"}
_MODULE_RE = re.compile(r"^_kdx?_[0-9a-f]{20}$")
#: manifest fields a loader reads, and their types: an entry without one is discarded and rebuilt
_REQUIRED = {"module": str, "file": str, "n": int, "backend": str, "size": int, "sha256": str}
_TMP_PREFIX = "tmp-"
#: how often :func:`publish` retries a rename that finds a broken entry in the way
_PUBLISH_ATTEMPTS = 8


def module_name(key: str, part: str = "main") -> str:
    """The Python module name of the *part* of the entry *key*: the part's prefix
    (:data:`PARTS`) and the key's first 20 hex digits, e.g. ``_kd_0123…`` / ``_kdx_0123…``.

    Every builder names its module with this function, and :func:`verify` accepts
    an entry only if its manifest's module is exactly this name for its key and part.
    """
    if part not in PARTS:
        raise ValueError(f"part: expected one of {sorted(PARTS)}, got {part!r}")
    if not _KEY_RE.fullmatch(key):
        raise ValueError(f"key: expected 64 hex digits, got {key!r}")
    return f"{PARTS[part]}{key[:20]}"


def valid_module_name(name: object, key: str | None = None, part: str | None = None) -> bool:
    """Whether *name* is a module name :func:`module_name` can give (for *key* and
    *part*, when given)."""
    if not isinstance(name, str) or not _MODULE_RE.fullmatch(name):
        return False
    if key is not None and part is not None:
        return _KEY_RE.fullmatch(key) is not None and part in PARTS and name == module_name(key, part)
    return True


def default_root() -> Path:
    """``$KRONDYN_CACHE_DIR``, else the user's cache directory + ``krondyn``."""
    env = os.environ.get("KRONDYN_CACHE_DIR")
    if env:
        return Path(env).expanduser()
    if sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA") or str(Path.home() / "AppData" / "Local")
        return Path(base) / "krondyn" / "Cache"
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches" / "krondyn"
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "krondyn"


def _private_dir(path: Path) -> None:
    """Create *path* (mode 0700) or check that it is our own directory, and tighten its mode."""
    try:
        path.mkdir(mode=0o700, parents=True, exist_ok=True)
    except OSError as exc:
        raise CacheError(f"cache directory {path}: {exc.strerror or exc}") from None
    st = os.lstat(path)
    if not stat.S_ISDIR(st.st_mode):
        raise CacheError(f"cache directory {path}: not a directory")
    if hasattr(os, "getuid") and st.st_uid != os.getuid():
        raise CacheError(f"cache directory {path}: owned by another user; set KRONDYN_CACHE_DIR")
    if os.name == "posix" and stat.S_IMODE(st.st_mode) != 0o700:
        os.chmod(path, 0o700)


def open_root(root: str | os.PathLike | None = None) -> Path:
    """The cache root, created private if needed."""
    path = Path(root).expanduser() if root is not None else default_root()
    _private_dir(path)
    return path


@dataclass(frozen=True)
class Entry:
    """A verified cache entry."""
    path: Path
    manifest: dict

    @property
    def file(self) -> Path:
        return self.path / self.manifest["file"]


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _read_manifest(path: Path) -> dict | None:
    try:
        with open(path / "manifest.json", "rb") as fh:
            data = fh.read(1 << 20)
        manifest = json.loads(data.decode("utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    return manifest if isinstance(manifest, dict) else None


def verify(path: Path, *, key: str | None = None, backend: str | None = None, version: str | None = None):
    """The entry at *path* if it is complete and intact, else None (and why).

    Returns
    -------
    (Entry or None, str)
        The entry, or None and the reason it is not usable.
    """
    manifest = _read_manifest(path)
    if manifest is None:
        return None, "no readable manifest"
    if manifest.get("format") != FORMAT:
        return None, "stale format"
    if version is not None and manifest.get("krondyn") != version:
        return None, f"stale (built by krondyn {manifest.get('krondyn')})"
    if key is not None and manifest.get("key") != key:
        return None, "key mismatch"
    if backend is not None and manifest.get("backend") != backend:
        return None, "backend mismatch"
    for field, kind in _REQUIRED.items():
        if not isinstance(manifest.get(field), kind) or isinstance(manifest.get(field), bool):
            return None, f"manifest lacks {field!r}"
    part = manifest.get("part", "main")
    if part not in PARTS:
        return None, "unknown part"
    # the module name must be the one module_name gives for this entry (its directory is its key)
    own = key if key is not None else (path.name if _KEY_RE.fullmatch(path.name) else manifest.get("key"))
    if not valid_module_name(manifest["module"], own if isinstance(own, str) else None, part):
        return None, "bad module name"
    name = manifest.get("file")
    if not isinstance(name, str) or "/" in name or "\\" in name or name.startswith("."):
        return None, "bad file name"
    file = path / name
    try:
        st = os.lstat(file)
    except OSError:
        return None, "module file missing"
    if not stat.S_ISREG(st.st_mode):
        return None, "module file is not a regular file"
    if st.st_size != manifest.get("size"):
        return None, "size mismatch (truncated?)"
    if _sha256(file) != manifest.get("sha256"):
        return None, "sha256 mismatch (corrupted)"
    return Entry(path, manifest), "ok"


def lookup(root: Path, key: str, *, backend: str, version: str):
    """The verified entry for *key*, or None; a bad entry is removed.

    Returns
    -------
    (Entry or None, str)
        The entry, or None and the reason (``"missing"`` or why it was discarded).
    """
    path = root / key
    if not path.exists():
        return None, "missing"
    entry, why = verify(path, key=key, backend=backend, version=version)
    if entry is None:
        entry = _discard_bad(root, path, key=key, backend=backend, version=version)
        if entry is not None:       # another process replaced it with a good entry meanwhile
            return entry, "ok"
    return entry, why


def new_build_dir(root: Path) -> Path:
    """A fresh private directory under *root* to build an entry in."""
    return Path(tempfile.mkdtemp(prefix=_TMP_PREFIX, dir=root))


def publish(root: Path, key: str, build_dir: Path, manifest: dict) -> Entry:
    """Write the manifest (with the module file's size and sha256) and move
    *build_dir* to ``root/key`` atomically.

    Race-free among any number of processes publishing the same key: the first
    ``os.rename`` wins; a loser finds the winner's entry, verifies it and returns it
    (its own build is deleted). An entry in the way that does not verify (stale,
    damaged) is moved aside atomically and the rename retried; should another
    process publish in between, that entry is taken instead. Errors other than
    "the target exists" (a read-only or full cache) are raised as they are.
    """
    file = build_dir / manifest["file"]
    manifest = dict(manifest, format=FORMAT, key=key, size=file.stat().st_size, sha256=_sha256(file),
                    build_id=uuid.uuid4().hex, created=time.strftime("%Y-%m-%dT%H:%M:%S%z"))
    manifest.setdefault("part", "main")
    if not valid_module_name(manifest.get("module"), key, manifest["part"]):
        raise ValueError(f"manifest module {manifest.get('module')!r} is not "
                         f"{module_name(key, manifest['part'])!r}")
    tmp = build_dir / "manifest.json.tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(manifest, fh, indent=1, sort_keys=True)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, build_dir / "manifest.json")
    os.chmod(build_dir, 0o700)
    target = root / key
    for _ in range(_PUBLISH_ATTEMPTS):
        try:
            os.rename(build_dir, target)
            return Entry(target, manifest)
        except OSError as exc:
            if exc.errno not in (errno.EEXIST, errno.ENOTEMPTY, errno.EISDIR, errno.ENOTDIR):
                raise
        # someone else published first, or a stale / broken entry is in the way
        entry, _ = verify(target, key=key, backend=manifest["backend"], version=manifest["krondyn"])
        if entry is None:
            entry = _discard_bad(root, target, key=key, backend=manifest["backend"], version=manifest["krondyn"])
        if entry is not None:
            shutil.rmtree(build_dir, ignore_errors=True)
            return entry
    raise CacheError(f"{target}: could not publish the entry after {_PUBLISH_ATTEMPTS} attempts "
                     "(another process keeps replacing it)")


def _discard_bad(root: Path, path: Path, *, key: str, backend: str, version: str) -> Entry | None:
    """Move the entry at *path*, found bad, out of the way (atomic) and delete it.

    Between the check and the move another process may have replaced the bad entry
    with its good one; what was moved is checked again, and a good entry is put back
    (or, if a third one took its place meanwhile, that one is kept). Returns the good
    entry now at *path*, if one was seen, else None.
    """
    trash = root / f"{_TMP_PREFIX}trash-{uuid.uuid4().hex}"
    try:
        os.rename(path, trash)
    except OSError:
        entry, _ = verify(path, key=key, backend=backend, version=version)
        return entry
    moved, _ = verify(trash, key=key, backend=backend, version=version)
    if moved is not None:
        try:
            os.rename(trash, path)
            return Entry(path, moved.manifest)
        except OSError:
            pass
    shutil.rmtree(trash, ignore_errors=True)
    entry, _ = verify(path, key=key, backend=backend, version=version)
    return entry


def _discard(root: Path, path: Path) -> bool:
    """Move a bad entry out of the way (atomic), then delete it; True if it is gone."""
    if path.name.startswith(_TMP_PREFIX):
        trash = path
    else:
        trash = root / f"{_TMP_PREFIX}trash-{uuid.uuid4().hex}"
        try:
            os.rename(path, trash)
        except OSError:
            return False
    shutil.rmtree(trash, ignore_errors=True)
    return not os.path.lexists(trash)


def entries(root: Path) -> list[tuple[Path, dict | None]]:
    """Every entry directory under *root* with its manifest (None if unreadable)."""
    out = []
    if not root.is_dir():
        return out
    for p in sorted(root.iterdir()):
        if _KEY_RE.fullmatch(p.name) and p.is_dir() and not p.is_symlink():
            out.append((p, _read_manifest(p)))
    return out


def _size(path: Path) -> int:
    total = 0
    for dirpath, _, files in os.walk(path):
        for f in files:
            try:
                total += os.lstat(os.path.join(dirpath, f)).st_size
            except OSError:
                pass
    return total


def leftovers(root: Path) -> list[Path]:
    """Temporary directories (``tmp-*``) under *root*: builds that were killed, or trash
    that could not be deleted."""
    if not root.is_dir():
        return []
    return [p for p in sorted(root.iterdir())
            if p.name.startswith(_TMP_PREFIX) and p.is_dir() and not p.is_symlink()]


def info(root: Path) -> dict:
    """A summary of the cache: root, entries (key, robot, backend, size, created, ok),
    leftover temporary directories (count, size) and the total size of both."""
    rows = []
    for path, manifest in entries(root):
        entry, why = verify(path)
        m = manifest or {}
        rows.append({"key": path.name, "robot": m.get("robot"), "backend": m.get("backend"),
                     "krondyn": m.get("krondyn"), "free": m.get("free"), "size": _size(path),
                     "created": m.get("created"), "status": why})
    tmp = leftovers(root)
    tmp_size = sum(_size(p) for p in tmp)
    return {"root": str(root), "entries": rows, "leftovers": len(tmp), "leftover_size": tmp_size,
            "size": sum(r["size"] for r in rows) + tmp_size}


def clear(root: Path) -> dict:
    """Remove every entry and leftover temporary directory under *root*; only
    names this module creates are touched.

    Returns
    -------
    dict
        ``removed`` and ``leftovers_removed``: what is really gone (checked
        afterwards); ``failed``: how many could not be removed (a read-only
        cache, files of another user).
    """
    out = {"removed": 0, "leftovers_removed": 0, "failed": 0}
    if not root.is_dir():
        return out
    for p in list(root.iterdir()):
        if p.is_symlink() or not p.is_dir():
            continue
        is_entry = _KEY_RE.fullmatch(p.name) is not None
        if is_entry or p.name.startswith(_TMP_PREFIX):
            if _discard(root, p):
                out["removed" if is_entry else "leftovers_removed"] += 1
            else:
                out["failed"] += 1
    return out
