"""The package's shape: what sits at its root, module sizes, and no import cycle anywhere.

The layer contract itself is import-linter's (``lint-imports``, configured in pyproject.toml); these tests pin what
that contract does not: a cycle inside one layer (two modules of ``models`` importing each other), an import inside
a function or under ``TYPE_CHECKING`` that closes a circle, and modules grown past a size a reader can hold.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import sptoolbox

PACKAGE = Path(sptoolbox.__file__).parent
MAX_LINES = 700


def _strongly_connected(edges: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's algorithm, iterative: every strongly connected component with more than one node."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = 0
    for root in sorted(edges):
        if root in index:
            continue
        work = [(root, iter(sorted(edges[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(edges.get(child, ())))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def test_scc_finder_finds_a_planted_cycle() -> None:
    edges = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}
    assert _strongly_connected(edges) == [["a", "b", "c"]]
    assert _strongly_connected({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle_between_modules() -> None:
    """Every import counts: module level, inside functions and under ``TYPE_CHECKING``."""
    grimp = pytest.importorskip("grimp", reason="grimp comes with import-linter (the test extra)")
    graph = grimp.build_graph("sptoolbox", exclude_type_checking_imports=False)
    modules = {m for m in graph.modules if m.startswith("sptoolbox")}
    edges = {
        m: {d for d in graph.find_modules_directly_imported_by(m) if d in modules and d != m} for m in modules
    }
    assert _strongly_connected(edges) == []


def test_package_root_holds_only_the_entry_points_and_packages() -> None:
    files = sorted(p.name for p in PACKAGE.iterdir() if p.is_file() and p.suffix in {".py", ".typed"})
    assert files == ["__init__.py", "__main__.py", "errors.py", "py.typed"]


def test_no_module_is_oversized() -> None:
    sizes = {
        str(p.relative_to(PACKAGE)): sum(1 for _ in p.open(encoding="utf-8")) for p in PACKAGE.rglob("*.py")
    }
    assert {name: n for name, n in sizes.items() if n > MAX_LINES} == {}
