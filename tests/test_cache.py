"""The on-disk cache of compiled models: private directories, warm loads in a
new process without a rebuild, corrupted / truncated / stale entries rebuilt
(never loaded), ``krondyn cache info|clear``, and no pickle/eval/exec."""
import json
import os
import re
import shutil
import stat
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import krondyn
from krondyn.codegen import cache

ROBOT = "planar2r"


def _robot():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        return krondyn.load(ROBOT)


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    return tmp_path_factory.mktemp("cache") / "krondyn"


@pytest.fixture(scope="module", params=["c", "numpy"])
def built(request, root):
    model = krondyn.compile(_robot(), request.param, cache_dir=root, quiet=True)
    return request.param, model


def _manifest(model):
    return json.loads((Path(model.info["path"]) / "manifest.json").read_text())


def test_directories_are_private(built, root):
    _, model = built
    assert stat.S_IMODE(os.stat(root).st_mode) == 0o700
    assert stat.S_IMODE(os.stat(model.info["path"]).st_mode) == 0o700
    assert Path(model.info["path"]).parent == root


def test_existing_root_is_tightened(tmp_path):
    d = tmp_path / "loose"
    d.mkdir(mode=0o755)
    os.chmod(d, 0o755)
    cache.open_root(d)
    assert stat.S_IMODE(os.stat(d).st_mode) == 0o700


def test_warm_load_in_a_new_process_does_not_rebuild(built, root):
    backend, model = built
    manifest = _manifest(model)
    code = ("import json, warnings, krondyn, numpy as np\n"
            "warnings.simplefilter('ignore')\n"
            f"m = krondyn.compile(krondyn.load({ROBOT!r}), {backend!r}, quiet=True)\n"
            "print(json.dumps({'cache': m.info['cache'], 'build_id': m.info['build_id'], "
            "'M': m.M(np.array([0.3, -0.2])).tolist(), 'seconds': m.info['seconds']}))\n")
    env = dict(os.environ, KRONDYN_CACHE_DIR=str(root))
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["cache"] == "hit"
    assert out["build_id"] == manifest["build_id"]
    np.testing.assert_array_equal(out["M"], model.M(np.array([0.3, -0.2])))


def _entry_file(model):
    m = _manifest(model)
    return Path(model.info["path"]) / m["file"], m


@pytest.mark.parametrize("damage", ["flip", "truncate", "delete", "manifest-garbage", "stale-version"])
def test_damaged_entry_is_rebuilt_not_loaded(built, root, damage):
    backend, model = built
    robot = _robot()
    first = krondyn.compile(robot, backend, cache_dir=root, quiet=True)
    assert first.info["cache"] in ("hit", "built")
    file, manifest = _entry_file(first)
    # Damage the file on disk as a new inode: this process has the old one
    # mapped (rewriting a loaded shared object in place would corrupt its code).
    tmp = file.with_name(file.name + ".damaged")
    if damage == "flip":
        data = bytearray(file.read_bytes())
        data[len(data) // 2] ^= 0xFF
        tmp.write_bytes(bytes(data))
        os.replace(tmp, file)
    elif damage == "truncate":
        tmp.write_bytes(file.read_bytes()[: file.stat().st_size // 2])
        os.replace(tmp, file)
    elif damage == "delete":
        file.unlink()
    elif damage == "manifest-garbage":
        (file.parent / "manifest.json").write_text("{not json")
    else:
        manifest["krondyn"] = "0.0.1"
        (file.parent / "manifest.json").write_text(json.dumps(manifest))
    key = first.info["key"]
    entry, why = cache.verify(root / key, key=key, backend=backend, version=krondyn.__version__)
    assert entry is None and why != "ok"
    again = krondyn.compile(robot, backend, cache_dir=root, quiet=True)
    assert again.info["cache"] == "built"
    assert _manifest(again)["build_id"] != manifest["build_id"]
    np.testing.assert_allclose(again.M(np.array([0.1, 0.2])), first.M(np.array([0.1, 0.2])), rtol=1e-15)
    assert krondyn.compile(robot, backend, cache_dir=root, quiet=True).info["cache"] == "hit"


def test_key_depends_on_options_and_not_on_free_values(root):
    from krondyn.codegen.prepare import prepare
    robot = krondyn.load("paper-3link")
    keys = {prepare(robot).key, prepare(robot, ["m2"]).key, prepare(robot, "inertial").key,
            prepare(robot, options="method=closed-form").key}
    assert len(keys) == 4
    # a sweep over a runtime parameter reuses the same code
    assert prepare(robot, ["m2"]).key == prepare(robot.with_parameters(m2=7.0), ["m2"]).key
    assert prepare(robot).key != prepare(robot.with_parameters(m2=7.0)).key


def test_cache_off_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("KRONDYN_CACHE_DIR", str(tmp_path / "unused"))
    model = krondyn.compile(_robot(), "numpy", cache=False, quiet=True)
    assert model.info["cache"] == "off"
    assert not (tmp_path / "unused").exists()
    assert not Path(model.info["path"]).exists()


def test_cli_cache_info_and_clear(built, root, capsys, tmp_path):
    from krondyn.cli import main
    krondyn.compile(_robot(), "numpy", cache_dir=root, quiet=True)
    (root / "notes.txt").write_text("not ours")
    (root / "keepme").mkdir(exist_ok=True)
    assert main(["cache", "info", "--cache-dir", str(root), "--format", "json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["root"] == str(root)
    assert {e["backend"] for e in info["entries"]} >= {"numpy"}
    assert all(e["status"] == "ok" and e["robot"] == ROBOT for e in info["entries"])
    assert main(["cache", "info", "--cache-dir", str(root)]) == 0
    assert ROBOT in capsys.readouterr().out
    assert main(["cache", "clear", "--cache-dir", str(root)]) == 0
    assert "removed" in capsys.readouterr().out
    assert not [p for p in root.iterdir() if re.fullmatch(r"[0-9a-f]{64}", p.name)]
    assert (root / "notes.txt").exists() and (root / "keepme").is_dir()
    assert krondyn.compile(_robot(), "numpy", cache_dir=root, quiet=True).info["cache"] == "built"


def test_default_root_follows_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("KRONDYN_CACHE_DIR", str(tmp_path / "x"))
    assert cache.default_root() == tmp_path / "x"
    monkeypatch.delenv("KRONDYN_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    if sys.platform.startswith("linux"):
        assert cache.default_root() == tmp_path / "xdg" / "krondyn"


def test_codegen_never_pickles_evals_or_execs():
    src = Path(krondyn.__file__).parent / "codegen"
    for path in src.glob("*.py"):
        text = path.read_text()
        assert not re.search(r"\bpickle\b|\bmarshal\b|\bshelve\b", text), path
        assert not re.search(r"(?<![\w.])(eval|exec)\(", text), path


def test_module_names_are_the_keys_own(tmp_path):
    """Both parts' module names pass the check (the extra module's ``_kdx_`` did not, so it was
    rebuilt in every process); a name that is not the one module_name gives for the key is refused."""
    key = "ab" * 32
    assert cache.module_name(key) == "_kd_" + key[:20]
    assert cache.module_name(key, "extra") == "_kdx_" + key[:20]
    assert cache.valid_module_name(cache.module_name(key, "extra"), key, "extra")
    assert not cache.valid_module_name(cache.module_name(key, "extra"), key, "main")
    assert not cache.valid_module_name("_kd_" + "cd" * 10, key, "main")
    for bad in ("os", "_kd_" + key[:19], "_kd_" + key[:20] + "\n", None, 3):
        assert not cache.valid_module_name(bad)
    with pytest.raises(ValueError):
        cache.module_name(key, "other")
    root = cache.open_root(tmp_path / "c")
    other = "cd" * 32
    for part, module, expect in [("extra", cache.module_name(key, "extra"), "ok"),
                                 ("main", cache.module_name(other), "bad module name"),
                                 ("main", cache.module_name(key, "extra"), "bad module name"),
                                 ("nonsense", cache.module_name(key), "unknown part")]:
        d = root / key
        shutil.rmtree(d, ignore_errors=True)
        d.mkdir()
        (d / f"{module}.py").write_text("X = 1\n")
        data = (d / f"{module}.py").read_bytes()
        (d / "manifest.json").write_text(json.dumps({
            "format": cache.FORMAT, "krondyn": krondyn.__version__, "key": key, "backend": "numpy",
            "module": module, "file": f"{module}.py", "n": 2, "part": part, "size": len(data),
            "sha256": __import__("hashlib").sha256(data).hexdigest()}))
        assert cache.verify(d, key=key, backend="numpy", version=krondyn.__version__)[1] == expect
        assert cache.verify(d)[1] == expect        # as `krondyn cache info` checks it


def _build(root, key, text="X = 1\n"):
    d = cache.new_build_dir(root)
    module = cache.module_name(key)
    (d / f"{module}.py").write_text(text)
    return d, {"krondyn": krondyn.__version__, "backend": "numpy", "module": module,
               "file": f"{module}.py", "n": 2}


def test_publish_keeps_the_first_good_entry_and_replaces_a_broken_one(tmp_path):
    root = cache.open_root(tmp_path / "c")
    key = "ef" * 32
    first = cache.publish(root, key, *_build(root, key))
    second = cache.publish(root, key, *_build(root, key, "X = 2\n"))    # lost the race
    assert second.manifest["build_id"] == first.manifest["build_id"]
    assert second.file.read_text() == "X = 1\n"
    # a broken entry in the way is replaced, not an error
    (root / key / "manifest.json").write_text("{broken")
    third = cache.publish(root, key, *_build(root, key, "X = 3\n"))
    assert third.file.read_text() == "X = 3\n"
    assert cache.verify(root / key, key=key, backend="numpy", version=krondyn.__version__)[1] == "ok"
    assert cache.leftovers(root) == []
    # a manifest whose module is not the key's is refused before anything is published
    d, manifest = _build(root, "01" * 32)
    with pytest.raises(ValueError):
        cache.publish(root, "01" * 32, d, dict(manifest, module=cache.module_name(key)))
