"""The package's layers, read from its source: no import cycle (function-local imports
included) and no module importing another's private name (docs/architecture.md)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "suspension"
NATIVE = "suspension._native"


def module_names() -> dict[str, tuple[Path, bool]]:
    """Every module of the package: dotted name -> (file, is a package)."""
    modules = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        package = parts[-1] == "__init__"
        modules[".".join(parts[:-1] if package else parts)] = (path, package)
    return modules


MODULES = module_names()
KNOWN = set(MODULES) | {NATIVE}


def absolute(module: str, package: bool, node: ast.ImportFrom) -> str:
    """The dotted name an ``ImportFrom`` in ``module`` reads from."""
    if not node.level:
        return node.module or ""
    base = module.split(".") if package else module.split(".")[:-1]
    base = base[: len(base) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def imports(module: str) -> tuple[set[str], list[str]]:
    """(the modules ``module`` imports anywhere in its body, the private names it takes from
    other modules: ``from m import _x`` and ``m._x`` on an imported module ``m``)."""
    path, package = MODULES[module]
    tree = ast.parse(path.read_text(), str(path))
    targets, private, aliases = set(), [], {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets.update(a.name for a in node.names if a.name.startswith("suspension"))
        elif isinstance(node, ast.ImportFrom):
            source = absolute(module, package, node)
            if not source.startswith("suspension"):
                continue
            for alias in node.names:
                submodule = f"{source}.{alias.name}"
                if submodule in KNOWN:
                    targets.add(submodule)
                    aliases[alias.asname or alias.name] = submodule
                    continue
                targets.add(source)
                if is_private(alias.name):
                    private.append(f"{module}:{node.lineno} imports {source}.{alias.name}")
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in aliases
            and is_private(node.attr)
        ):
            where = f"{module}:{node.lineno}"
            private.append(f"{where} uses {aliases[node.value.id]}.{node.attr}")
    return targets & KNOWN, private


GRAPH = {m: imports(m) for m in MODULES}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while not component or component[-1] != v:
                component.append(stack.pop())
                on_stack.discard(component[-1])
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_walk_sees_the_package():
    assert {"suspension", "suspension.models", "suspension.synthesis.design"} <= set(MODULES)
    assert "suspension.models" in GRAPH["suspension.roads"][0]
    assert NATIVE in GRAPH["suspension.models"][0]


def test_no_import_cycle():
    assert cycles({m: targets for m, (targets, _) in GRAPH.items()}) == []


def test_no_module_imports_another_modules_private_name():
    assert [p for _, (_, private) in GRAPH.items() for p in private] == []


@pytest.mark.parametrize(
    "graph, expected",
    [
        ({"a": {"b"}, "b": {"c"}, "c": {"a"}}, [["a", "b", "c"]]),
        ({"a": {"b"}, "b": set()}, []),
    ],
)
def test_the_cycle_finder_finds_cycles(graph, expected):
    assert cycles(graph) == expected


REPRODUCTION = ("suspension.experiments", "suspension.report", "suspension.bench")
"""The thesis's reproduction and the benchmarks: the only modules that read its printed data."""


def test_no_library_module_reads_the_thesis_data():
    """The library designs a user's plant from that plant alone: nothing outside the
    reproduction imports ``suspension.thesis`` (a half car's sliding surface once came from
    it)."""
    readers = [
        m
        for m, (targets, _) in GRAPH.items()
        if "suspension.thesis" in targets and not m.startswith(REPRODUCTION)
    ]
    assert readers == []


def test_the_thesis_check_sees_the_reproduction_read_it():
    assert "suspension.thesis" in GRAPH["suspension.experiments.chapter6"][0]


def _arrays(value) -> list:
    """The numeric arrays a value is or holds (an ndarray, a matrix-like list or tuple, a dict's
    values)."""
    import numpy as np

    if isinstance(value, dict):
        return [a for v in value.values() for a in _arrays(v)]
    if isinstance(value, np.ndarray) and value.dtype.kind in "fiu" and value.size > 1:
        return [value.astype(float)]
    if isinstance(value, list | tuple) and len(value) > 1:
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            return []
        return [array] if array.ndim in (1, 2) else []
    return []


def test_no_library_module_holds_the_thesis_data_under_another_name():
    """A copy of a thesis matrix (as the quarter car's measurement [1 1 1 0] once was, the
    default of every output-feedback design) is thesis data too: no module outside the
    reproduction holds one, as a constant or as a default argument."""
    import importlib
    import inspect

    import numpy as np

    from suspension import thesis

    printed = [(n, a) for n, v in vars(thesis).items() if not n.startswith("_") for a in _arrays(v)]
    assert len(printed) > 20
    found = []
    for name in MODULES:
        if (
            name.startswith(REPRODUCTION)
            or name.endswith("__main__")
            or name == "suspension.thesis"
        ):
            continue
        module = importlib.import_module(name)
        values = [(k, v) for k, v in vars(module).items() if not inspect.ismodule(v)]
        for k, f in list(values):
            if inspect.isfunction(f) or inspect.isclass(f):
                for fn in [f, *vars(f).values()] if inspect.isclass(f) else [f]:
                    if inspect.isfunction(fn):
                        defaults = inspect.signature(fn).parameters.values()
                        values += [(f"{k}.{p.name}", p.default) for p in defaults]
        for k, value in values:
            for array in _arrays(value):
                for thesis_name, a in printed:
                    if a.shape == array.shape and np.array_equal(a, array):
                        found.append(f"{name}.{k} = thesis.{thesis_name}")
    assert found == []
