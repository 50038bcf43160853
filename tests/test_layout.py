"""The package layout: no public name shadows a module, and data flows one way.

``import krondyn.symbolic.kinematics; krondyn.symbolic.kinematics.skew`` must
work after ``import krondyn``, and ``mock.patch("krondyn.sim.integrate.x")``
must patch the module: a public function named like a module of its package
would hide it.
"""
from __future__ import annotations

import ast
import importlib
import pkgutil
from pathlib import Path

import krondyn

PACKAGE = Path(krondyn.__file__).parent


def _packages():
    yield "krondyn"
    for info in pkgutil.walk_packages([str(PACKAGE)], prefix="krondyn."):
        if info.ispkg:
            yield info.name


def test_no_public_name_shadows_a_module():
    clashes = []
    for name in _packages():
        pkg = importlib.import_module(name)
        modules = {m.name for m in pkgutil.iter_modules(pkg.__path__)}
        for public in getattr(pkg, "__all__", dir(pkg)):
            value = getattr(pkg, public, None)
            if public in modules and not hasattr(value, "__path__") and getattr(value, "__name__", "") != f"{name}.{public}":
                clashes.append(f"{name}.{public}")
    assert clashes == []


def test_module_reached_after_import():
    import krondyn.symbolic.kinematics
    import krondyn.sim.integrate
    assert callable(krondyn.symbolic.kinematics.skew)
    assert callable(krondyn.simulate) and krondyn.sim.integrate.simulate is krondyn.simulate


def _imports(path: Path, module: str) -> set[str]:
    """Absolute names of the krondyn modules that *path* imports."""
    tree = ast.parse(path.read_text())
    pkg = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            out.add(target)
            out.update(f"{target}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return {t for t in out if t.startswith("krondyn")}


def test_core_never_imports_validate():
    """validate/ (Pinocchio, MuJoCo) depends on the core, never the reverse."""
    offenders = []
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        module = ".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)
        if module.startswith(("krondyn.validate", "krondyn.cli", "krondyn.experiments")):
            continue
        if any(t.startswith("krondyn.validate") for t in _imports(path, module)):
            offenders.append(module)
    assert offenders == []
