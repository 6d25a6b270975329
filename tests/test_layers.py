"""The package's layers import one way (ARCHITECTURE.md): a contract over every import
statement in python/forcehet, module-level and inside functions alike."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "forcehet"

#: Imported by everything: argument checks, warnings, the extension, the version.
BASE = {"_validate", "errors", "_core", "__init__", "__version__"}
#: Each layer and the layers (besides itself and BASE) it may import.
ALLOWED = {
    "system": set(),
    "relax": {"system"},
    "vibrations": {"system"},
    "analysis": {"system"},
    "store": {"system"},
    "interop": {"system"},
    "protocols": {"system", "relax", "analysis"},
    "figures": {"system", "analysis", "vibrations", "store", "protocols"},
    "study": {
        "system",
        "relax",
        "vibrations",
        "analysis",
        "store",
        "interop",
        "protocols",
        "figures",
    },
}
ALLOWED["cli"] = ALLOWED["study"] | {"study"}


def _layer(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0].removesuffix(".py")


def _imported_layers(tree: ast.AST) -> set:
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            parts = node.module.split(".")
            if parts[0] == "forcehet":
                if len(parts) > 1:
                    found.add(parts[1])
                else:
                    found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == "forcehet" and len(parts) > 1:
                    found.add(parts[1])
        elif isinstance(node, ast.ImportFrom) and node.level > 0:
            found.add("relative import")
    return found


def _violations() -> list:
    bad = []
    for path in sorted(PACKAGE.rglob("*.py")):
        layer = _layer(path)
        if layer in BASE:
            continue
        allowed = ALLOWED[layer] | BASE | {layer}
        for imported in _imported_layers(ast.parse(path.read_text())) - allowed:
            bad.append(f"{path.relative_to(PACKAGE)} ({layer}) imports {imported}")
    return bad


def test_every_module_belongs_to_a_layer():
    layers = {_layer(p) for p in PACKAGE.rglob("*.py")}
    assert layers <= set(ALLOWED) | BASE, layers - set(ALLOWED) - BASE


def test_imports_go_one_way():
    assert _violations() == []


def test_the_contract_can_fail(tmp_path, monkeypatch):
    # An upward import (system importing relax) must be reported.
    bad = ast.parse("from forcehet.relax import minimize\n")
    assert "relax" in _imported_layers(bad) - (ALLOWED["system"] | BASE | {"system"})


def test_no_public_function_is_named_like_a_module():
    import forcehet

    for name in forcehet.__all__:
        value = getattr(forcehet, name)
        if callable(value) and not isinstance(value, type):
            assert not (PACKAGE / f"{name}.py").exists(), name
            assert not (PACKAGE / name).is_dir(), name
