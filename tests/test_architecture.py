"""The package's layering, checked from the source: every import points down a layer, no cycles, no private names.

The layers (docs/architecture.md), bottom to top. A module may import modules of its
own layer or of lower layers, never of a higher one; imports inside functions count
too (a lazy import is still a dependency). The package root ``regensus/__init__.py``
is the public facade and may import from anywhere; nothing inside the package may
import it.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "src" / "regensus"

LAYERS: dict[str, int] = {
    # 0: base utilities
    "errors": 0,
    "version": 0,
    "quantities": 0,
    "files": 0,
    "checks": 0,
    "jit": 0,
    "progress": 0,
    "plotting": 0,
    # 1: parameters and roads
    "parameters": 1,
    "roads": 1,
    # 2: mechanics
    "mechanics": 2,
    # 3: the harvesting chain and the analyses (siblings: neither imports the other)
    "harvesting": 3,
    "analysis": 3,
    # 4: the one simulation entry point (runs mechanics and the harvesting chain), and design studies
    "simulation": 4,
    "design": 4,
    "warmup": 4,
    # 5: studies / reproductions
    "studies": 5,
    # 6: reporting, and the FMU export (siblings: neither imports the other)
    "reporting": 6,
    "fmu": 6,
    # 7: the command line (and ``python -m regensus``, its entry point)
    "cli": 7,
    "__main__": 7,
}
SIBLINGS_APART = {
    ("harvesting", "analysis"),
    ("analysis", "harvesting"),
    ("fmu", "reporting"),
    ("reporting", "fmu"),
}


def _modules() -> dict[str, Path]:
    out = {}
    for p in PKG.rglob("*.py"):
        rel = p.relative_to(PKG.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


MODULES = _modules()


def _imports(path: Path) -> list[tuple[str, list[str], int]]:
    """(imported module, names taken, line) for every regensus import in ``path``, lazy ones included."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("regensus"):
            assert node.level == 0, f"{path}:{node.lineno}: relative import (use absolute regensus.… imports)"
            found.append((node.module, [a.name for a in node.names], node.lineno))
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("regensus"):
                    found.append((a.name, [], node.lineno))
    return found


def _area(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _resolve(module: str, names: list[str]) -> list[str]:
    """The modules an import statement depends on (``from pkg import submodule`` names the submodule)."""
    targets = [module]
    for n in names:
        if f"{module}.{n}" in MODULES:
            targets.append(f"{module}.{n}")
    return targets


def test_every_module_has_a_layer():
    missing = sorted({_area(m) for m in MODULES if m != "regensus"} - set(LAYERS))
    assert not missing, f"add these to LAYERS (and docs/architecture.md): {missing}"


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m != "regensus"))
def test_imports_point_down(module):
    here = _area(module)
    for target, names, line in _imports(MODULES[module]):
        assert target != "regensus", f"{module}:{line} imports the package root; import the defining module"
        there = _area(target)
        assert LAYERS[there] <= LAYERS[here], f"{module}:{line} imports {target}: layer {there} is above {here}"
        assert (here, there) not in SIBLINGS_APART, f"{module}:{line}: {here} must not import {there}"
        private = [n for n in names if n.startswith("_") and n != "__version__"]
        assert not private, f"{module}:{line} takes private name(s) {private} from {target}"


def test_no_import_cycles():
    graph = {m: set() for m in MODULES}
    for m, p in MODULES.items():
        for target, names, _ in _imports(p):
            for t in _resolve(target, names):
                if t in MODULES and t != m:
                    graph[m].add(t)
    # a package's __init__ re-exporting its own submodules is not a cycle of design: drop parent→child edges
    for m in graph:
        graph[m] = {t for t in graph[m] if not t.startswith(m + ".")}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> None:
        state[n] = 1
        stack.append(n)
        for t in sorted(graph[n]):
            if state.get(t) == 1:
                cycle = stack[stack.index(t) :] + [t]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if t not in state:
                visit(t)
        stack.pop()
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n)
