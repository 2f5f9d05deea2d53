"""The package's shape: no import cycle among wormjax modules (imports inside functions included),
imports point down the layers, and no module is over 600 lines."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "wormjax"
MAX_LINES = 600

GENERIC = (
    "wormjax.analysis",
    "wormjax.circuit",
    "wormjax.controllers",
    "wormjax.data",
    "wormjax.design",
    "wormjax.dynamics",
    "wormjax.envs",
    "wormjax.interop",
    "wormjax.io",
    "wormjax.optim",
    "wormjax.rollout",
    "wormjax.viz",
)
"""Layers that know no task."""
ABOVE_TASKS = ("wormjax.registry", "wormjax.experiments", "wormjax.cli")
"""What only the shell (runner, CLI) may import."""


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {_module_name(p): p for p in sorted(ROOT.rglob("*.py"))}


def _resolve(name: str) -> str | None:
    """The wormjax module an import of ``name`` loads (the longest known prefix)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def _imports(module: str) -> set[str]:
    """Every wormjax module ``module`` imports, at any depth of its code."""
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    package = module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            names = [f"{base}.{a.name}" for a in node.names] + [base]
        else:
            continue
        for name in names:
            if name.startswith("wormjax"):
                target = _resolve(name)
                if target and target != module:
                    out.add(target)
    return out


GRAPH = {m: _imports(m) for m in MODULES}


def _cycles() -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in GRAPH[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in GRAPH:
        if v not in index:
            visit(v)
    return found


def _within(module: str, prefixes: tuple[str, ...]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in prefixes)


def test_the_checker_sees_imports_inside_functions():
    assert "wormjax.tasks.rover.task" in GRAPH["wormjax.tasks.rover.spec"]  # inside build()
    assert "wormjax.registry" in GRAPH["wormjax.experiments.config"]


def test_no_import_cycle():
    assert _cycles() == []


@pytest.mark.parametrize("layer", ["generic", "tasks"])
def test_imports_point_down(layer):
    if layer == "generic":
        modules = [m for m in GRAPH if _within(m, GENERIC)]
        banned = ABOVE_TASKS + ("wormjax.tasks",)
    else:
        modules = [m for m in GRAPH if _within(m, ("wormjax.tasks",))]
        banned = ABOVE_TASKS
    wrong = sorted(f"{m} -> {t}" for m in modules for t in GRAPH[m] if _within(t, banned))
    assert wrong == []


def test_no_module_over_600_lines():
    long = {
        m: n
        for m, p in MODULES.items()
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES
    }
    assert long == {}
