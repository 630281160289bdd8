"""The import graph of ``agents`` and ``envs`` has no circle.

Every ``import`` and ``from ... import`` of a module counts, at module level and inside
functions alike. An import of ``a.b.c`` leads to ``a.b.c`` and also to each package above it
that the importing module is not inside (importing ``agents.training.hyperparams`` from
``agents.ppo`` runs ``agents/training/__init__.py`` first).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("agents", "envs")


def find_modules(root: Path, packages=PACKAGES) -> dict[str, tuple[Path, bool]]:
    """Dotted name -> (file, whether it is a package's ``__init__``) under ``root``."""
    found = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if "_data" in parts:
                continue
            is_package = parts[-1] == "__init__"
            if is_package:
                parts = parts[:-1]
            found[".".join(parts)] = (path, is_package)
    return found


def _ancestors(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def _imported(node: ast.AST, package: str, known: dict) -> list[str]:
    """The dotted names an import statement names (the module, or the module.name imported)."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    if not isinstance(node, ast.ImportFrom):
        return []
    module = node.module or ""
    if node.level:
        base = package.split(".")
        base = base[: len(base) - node.level + 1]
        module = ".".join(base + ([node.module] if node.module else []))
    return [
        f"{module}.{alias.name}" if f"{module}.{alias.name}" in known else module
        for alias in node.names
    ]


def import_graph(root: Path = ROOT, packages=PACKAGES) -> dict[str, set[str]]:
    """Module -> the modules of ``packages`` that importing it may import."""
    known = find_modules(root, packages)
    edges: dict[str, set[str]] = {name: set() for name in known}
    for name, (path, is_package) in known.items():
        package = name if is_package else name.rpartition(".")[0]
        inside = set(_ancestors(name)) | {name}
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            for target in _imported(node, package, known):
                while target and target not in known:  # a name defined in a module
                    target = target.rpartition(".")[0]
                if target:
                    edges[name].add(target)
                    edges[name].update(a for a in _ancestors(target) if a not in inside)
    return edges


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected groups of modules that hold a circle (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1 or v in edges[v]:
                found.append(sorted(group))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def test_agents_and_envs_have_no_import_cycle():
    assert cycles(import_graph()) == []


def test_the_check_finds_a_cycle_through_a_function_level_import_and_a_package(tmp_path):
    (tmp_path / "pkg" / "sub").mkdir(parents=True)
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "a.py").write_text("def f():\n    from pkg.sub.b import g\n")
    (tmp_path / "pkg" / "sub" / "__init__.py").write_text("from pkg.sub.c import h\n")
    (tmp_path / "pkg" / "sub" / "b.py").write_text("g = 1\n")
    (tmp_path / "pkg" / "sub" / "c.py").write_text("from .. import a\nh = 2\n")
    # a -> pkg.sub.b, and to pkg.sub (its __init__ runs first) -> pkg.sub.c -> pkg.a
    assert cycles(import_graph(tmp_path, ("pkg",))) == [["pkg.a", "pkg.sub", "pkg.sub.c"]]


def test_the_loader_the_floors_and_the_benchmark_import_nothing_of_training():
    edges = import_graph()
    for module in ("agents.ppo", "agents.floors", "agents.benchmark", "agents.evaluation"):
        reached, todo = set(), [module]
        while todo:
            for target in edges[todo.pop()] - reached:
                reached.add(target)
                todo.append(target)
        assert not {m for m in reached if m.startswith("agents.training")}, module


def test_importing_training_imports_neither_torch_nor_stable_baselines3():
    code = (
        "import sys, agents.training; "
        "print(sorted(m for m in ('torch', 'stable_baselines3') if m in sys.modules))"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == "[]"
