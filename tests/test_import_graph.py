"""The project's import graph points one way: runtime package at the bottom, tools on top.

Parsed, not imported: every ``import``/``from ... import`` statement of every module of the
project's own top-level packages (the repository's directories with an ``__init__.py``), at
module level and inside functions alike. Rules: no cycle between the top-level packages;
``grasp_env`` (the runtime) imports none of the tools; training imports no evaluation; the
hand model and the mechanics know neither each other nor the envs and tasks that compose
them; and inside ``grasp_env`` no cycle of module-level imports.
"""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TOOLS = ("agents", "train", "eval", "benchmarks")


@cache
def packages() -> tuple[str, ...]:
    """The project's top-level packages: directories of the repository root with an
    ``__init__.py`` (tests is not one)."""
    return tuple(sorted(p.parent.name for p in ROOT.glob("*/__init__.py")))


@cache
def modules() -> dict[str, Path]:
    """Dotted module name -> source file, for every module of :func:`packages`."""
    found = {}
    for package in packages():
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join(parts)] = path
    return found


def _resolve(name: str) -> str:
    """The longest prefix of dotted ``name`` that is one of our modules ('' if none)."""
    parts = name.split(".")
    for end in range(len(parts), 0, -1):
        candidate = ".".join(parts[:end])
        if candidate in modules():
            return candidate
    return ""


def imports_of(module: str, module_level_only: bool = False) -> set[str]:
    """The project modules ``module`` imports (each ``from a import b`` counts as ``a.b``
    when that is a module, else ``a``; parents of an imported module are not counted)."""
    path = modules()[module]
    tree = ast.parse(path.read_text(), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    nodes = tree.body if module_level_only else ast.walk(tree)
    found = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            names = [f"{base}.{alias.name}" for alias in node.names]
        else:
            continue
        found |= {target for target in map(_resolve, names) if target and target != module}
    return found


def _top(module: str) -> str:
    return module.split(".")[0]


def _within(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


def _cycle(graph: dict[str, set[str]]) -> list[str]:
    """One cycle of ``graph`` as [a, b, ..., a], or [] when it has none (depth-first)."""
    state: dict[str, int] = {}  # 1 on the current path, 2 finished
    path: list[str] = []

    def visit(node: str) -> list[str]:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        path.pop()
        state[node] = 2
        return []

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return []


def _offending(source: str, targets: tuple[str, ...]) -> list[str]:
    """``module -> imported`` lines for the modules under ``source`` that import anything
    under one of ``targets``."""
    return sorted(f"{m} -> {t}" for m in modules() if _within(m, source)
                  for t in imports_of(m) if any(_within(t, x) for x in targets))


def test_the_project_packages_are_found():
    assert {"grasp_env", *TOOLS} <= set(packages())
    assert "tests" not in packages()
    assert "grasp_env.mechanics.closure" in modules() and "benchmarks.bench_env" in modules()


def test_no_cycle_between_packages():
    graph = {p: set() for p in packages()}
    for module in modules():
        graph[_top(module)] |= {_top(t) for t in imports_of(module)} - {_top(module)}
    assert _cycle(graph) == []


def test_the_runtime_package_imports_no_tool():
    assert _offending("grasp_env", TOOLS) == []


def test_training_imports_no_evaluation():
    assert _offending("train", ("eval",)) == []


@pytest.mark.parametrize(("part", "others"), [
    ("grasp_env.hand", ("grasp_env.mechanics", "grasp_env.envs", "grasp_env.tasks")),
    ("grasp_env.mechanics", ("grasp_env.hand", "grasp_env.envs", "grasp_env.tasks")),
])
def test_hand_and_mechanics_know_neither_each_other_nor_the_envs(part, others):
    assert _offending(part, others) == []


def test_no_module_level_import_cycle_inside_the_runtime_package():
    graph = {m: {t for t in imports_of(m, module_level_only=True) if _within(t, "grasp_env")}
             for m in modules() if _within(m, "grasp_env")}
    assert _cycle(graph) == []


def test_the_checks_see_what_they_look_for():
    """The parser and the cycle search on known cases, so that the rules above can fail."""
    assert "grasp_env.mechanics.hull_epsilon" in imports_of("grasp_env.mechanics.closure")
    assert "grasp_env.mechanics.hull_epsilon_compiled" not in imports_of(
        "grasp_env.mechanics.hull_epsilon", module_level_only=True)  # imported lazily
    assert "grasp_env.mechanics.hull_epsilon_compiled" in imports_of(
        "grasp_env.mechanics.hull_epsilon")
    assert "benchmarks.bench_setup" in imports_of("benchmarks.bench_env")
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) == []
