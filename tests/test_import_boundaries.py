"""The import boundaries of DESIGN.md: ``vpr`` never imports ``sim`` or ``agents``; ``sim`` imports
from ``vpr`` only ``vpr.data`` (and its submodules).

Checked twice: statically, on every ``import`` statement of every file (also those inside functions
and ``TYPE_CHECKING`` blocks), and dynamically, by importing every module of a package in a fresh
interpreter and looking at ``sys.modules``.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(REPO).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path) -> list[tuple[int, str]]:
    """``(line, absolute module name)`` of every import in ``path``; ``from a import b`` counts as
    ``a.b`` (``b`` may be a submodule) and relative imports are resolved against the file's package."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = _module_name(path).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join([*package[: len(package) - node.level + 1], *([base] if base else [])])
            out += [(node.lineno, f"{base}.{a.name}" if a.name != "*" else base) for a in node.names]
    return out


def _violation(importer: str, module: str) -> bool:
    top = module.split(".")[0]
    if importer == "vpr":
        return top in ("sim", "agents")
    if importer == "sim":
        return top == "agents" or (
            top == "vpr" and not (module == "vpr.data" or module.startswith("vpr.data."))
        )
    raise ValueError(f"importer: expected 'vpr' or 'sim', got {importer!r}")


def test_the_static_check_sees_what_it_must():
    for importer, module, bad in [
        ("vpr", "sim.world", True), ("vpr", "agents", True), ("vpr", "simple", False),
        ("sim", "vpr.data.formats", False), ("sim", "vpr.data", False), ("sim", "vpr.holistic", True),
        ("sim", "vpr.dataset", True), ("sim", "agents.cli", True),
    ]:  # fmt: skip
        assert _violation(importer, module) is bad, (importer, module)
    sample = REPO / "vpr" / "learning" / "fit.py"
    names = {m for _, m in imported_modules(sample)}
    assert {"vpr.learning.runs", "vpr.evaluation.data.open_images", "torch"} <= names


@pytest.mark.parametrize("package", ["vpr", "sim"])
def test_static_imports_respect_the_boundaries(package):
    bad = [
        f"{path.relative_to(REPO)}:{line} imports {module}"
        for path in sorted((REPO / package).rglob("*.py"))
        for line, module in imported_modules(path)
        if _violation(package, module)
    ]
    assert not bad, "\n".join(bad)


_PROBE = """
import importlib, json, pkgutil, sys
pkg = importlib.import_module(sys.argv[1])
names = [sys.argv[1]] + [m.name for m in pkgutil.walk_packages(pkg.__path__, sys.argv[1] + ".")
                         if not m.name.endswith("__main__")]
for name in names:
    importlib.import_module(name)
print(json.dumps({"imported": names, "loaded": sorted(sys.modules)}))
"""


@pytest.mark.slow
@pytest.mark.parametrize("package", ["vpr", "sim"])
def test_importing_every_module_loads_nothing_across_the_boundary(package):
    proc = subprocess.run(
        [sys.executable, "-c", _PROBE, package], cwd=REPO, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout.strip().splitlines()[-1])
    assert len(doc["imported"]) > 10
    # ``import vpr.data`` runs ``vpr/__init__.py``: the bare package is allowed (it must stay light).
    bad = [m for m in doc["loaded"] if m != "vpr" and _violation(package, m)]
    assert not bad, f"importing every {package} module loaded {bad}"
