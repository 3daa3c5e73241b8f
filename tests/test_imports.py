"""Imports flow one way: data -> models -> heuristics -> solvers -> methods -> caching ->
fleet -> io -> experiments -> CLI, with no cycle.

Every module under ``cachetraj/`` is parsed with :mod:`ast`; every import it makes, at module
level or inside a function, is an edge. Importing ``a.b.c`` also runs the package ``a.b``
(its ``__init__``), so that is an edge too, unless ``a.b`` is the importer's own package
(running already); the root package ``cachetraj`` is the public
facade above every layer, which no module may import. Function-level imports are allowed
(they keep ``cachetraj --help`` fast) as long as they point down or sideways.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "cachetraj"

#: Layers, lowest first; a module belongs to the first entry whose name is a prefix of it.
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    (
        "data",
        (
            "errors",
            "registry",
            "version",
            "distances",
            "instance",
            "result",
            "paths",
            "interrupt",
            "jit",
            "check",
            "generate",
            "readers",
            "geo",
            "energy",
            "outputs",
            "mission",
            "report",
            "plot",
            "progress",
        ),
    ),
    ("models", ("models",)),
    ("heuristics", ("heuristics",)),
    ("solvers", ("solvers",)),
    ("methods", ("methods",)),
    ("caching", ("caching",)),
    ("fleet", ("fleet",)),
    ("io", ("io",)),
    ("experiments", ("experiments",)),
    ("cli", ("cli", "cli_experiments", "cli_fleet", "cli_options", "cli_solving", "__main__")),
]


def _modules() -> dict[str, Path]:
    modules = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        modules[".".join(parts)] = path
    return modules


def _is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The cachetraj modules ``name`` imports, explicitly (anywhere in it) or as parents."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    here = name if _is_package(path) else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = here.split(".")[: len(here.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            # ``from package import module`` imports the module, else a name of ``base``
            targets = [
                f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base
                for alias in node.names
            ]
        else:
            continue
        for target in targets:
            if target == "cachetraj" or target.startswith("cachetraj."):
                found.add(target)
    # a package's own ancestors are running already when it imports: no edge to them
    parts = name.split(".")
    ancestors = {".".join(parts[:k]) for k in range(1, len(parts) + 1)}
    edges = set()
    for target in found:
        while target not in modules:  # ``from cachetraj.x import function``
            target = target.rpartition(".")[0]
        if target == "cachetraj":
            edges.add(target)
        parts = target.split(".")
        prefixes = {".".join(parts[:k]) for k in range(2, len(parts) + 1)}
        edges.update(prefixes - ancestors)
    return edges


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def _layer(name: str) -> int:
    if name == "cachetraj":
        return len(LAYERS)  # the facade, above everything
    rest = name.removeprefix("cachetraj.")
    for rank, (_, prefixes) in enumerate(LAYERS):
        if any(rest == prefix or rest.startswith(prefix + ".") for prefix in prefixes):
            return rank
    raise AssertionError(f"{name} is in no layer: add it to LAYERS in {__file__}")


def test_every_module_has_a_layer():
    for name in _graph():
        _layer(name)


def test_no_upward_import():
    upward = [
        f"{name} ({LAYERS[_layer(name)][0]}) imports {target} "
        f"({'the facade' if target == 'cachetraj' else LAYERS[_layer(target)][0]})"
        for name, targets in _graph().items()
        for target in sorted(targets)
        if _layer(target) > _layer(name)
    ]
    assert not upward, "\n".join(upward)


def test_no_import_cycle():
    graph = _graph()
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(name: str) -> list[str] | None:
        state[name] = 1
        stack.append(name)
        for target in sorted(graph[name]):
            if state.get(target) == 1:
                return [*stack[stack.index(target) :], target]
            if target not in state and (cycle := visit(target)):
                return cycle
        stack.pop()
        state[name] = 2
        return None

    for name in sorted(graph):
        if name not in state and (cycle := visit(name)):
            raise AssertionError("import cycle: " + " -> ".join(cycle))


def test_the_graph_sees_function_level_imports():
    graph = _graph()
    assert "cachetraj.heuristics.greedy" in graph["cachetraj.heuristics"]
    assert "cachetraj.methods" in graph["cachetraj.cli"]  # imported inside a function
    # importing cachetraj.heuristics.greedy runs the package cachetraj.heuristics first
    assert "cachetraj.heuristics" in graph["cachetraj.solvers.highs_loop"]
