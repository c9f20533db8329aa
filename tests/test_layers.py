"""The layers are enforced: perception and the knowledge base below, the application (server/) above.

Every module of ``perception/``, ``kb/`` and ``server/`` is read (AST, not imported) and every import it
makes is an edge: ``import``/``from ... import`` statements anywhere in the file (inside functions too),
and module names given as strings to ``importlib.import_module``/``find_spec``/``__import__`` (a module
that calls one with a computed name, such as server/cli.py with its COMMAND_MODULES, has every string in
it that names a project module counted). The test fails on

- a forbidden edge: perception -> kb, perception -> server, kb -> perception, kb -> server;
- an import cycle among project modules (also one hidden by an import inside a function).

The data's path this keeps honest: a capture is read and perceived in :mod:`perception` (cloud or depth
image -> floor frame -> clusters -> categories), the knowledge base turns a scene into facts and
narratives in :mod:`kb`, and only :mod:`server` (commands, service, :mod:`server.capture`,
:mod:`server.evaluation`) composes the two.
"""

from __future__ import annotations

import ast
from collections.abc import Iterable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LAYERS = ("perception", "kb", "server")
FORBIDDEN = {("perception", "kb"), ("perception", "server"), ("kb", "perception"), ("kb", "server")}
DYNAMIC_IMPORTERS = {"import_module", "find_spec", "__import__"}


def project_modules(root: Path) -> dict[str, Path]:
    """``{"qsn3d.perception.floor": path, "qsn3d.perception": path of __init__.py, ...}``."""
    modules: dict[str, Path] = {}
    for layer in LAYERS:
        for path in sorted((root / layer).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            modules[".".join(["qsn3d", *parts])] = path
    return modules


def _resolve(name: str, modules: dict[str, Path]) -> str | None:
    """The project module that importing ``name`` runs last (the longest known prefix), or None."""
    parts = name.split(".")
    while parts:
        candidate = ".".join(parts)
        if candidate in modules:
            return candidate
        parts.pop()
    return None


def imports_of(module: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The project modules ``module`` imports, wherever in the file the import is."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    names: set[str] = set()
    dynamic = False
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for alias in node.names:  # from package import submodule: the submodule; else the module itself
                names.add(f"{source}.{alias.name}" if f"{source}.{alias.name}" in modules else source)
        elif isinstance(node, ast.Call):
            function = node.func
            called = function.attr if isinstance(function, ast.Attribute) else getattr(function, "id", None)
            if called in DYNAMIC_IMPORTERS:
                dynamic = True
                if node.args and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str):
                    names.add(node.args[0].value)
    if dynamic:  # names computed at run time: every string naming a project module counts
        names.update(node.value for node in ast.walk(tree)
                     if isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value in modules)
    edges = {_resolve(name, modules) for name in names if name == "qsn3d" or name.startswith("qsn3d.")}
    edges.discard(None)
    edges.discard(module)
    return {edge for edge in edges if edge is not None}


def import_graph(root: Path) -> dict[str, set[str]]:
    modules = project_modules(root)
    return {module: imports_of(module, path, modules) for module, path in modules.items()}


def layer_of(module: str) -> str:
    return module.split(".")[1]


def forbidden_edges(graph: dict[str, set[str]]) -> list[str]:
    return sorted(f"{source} -> {target}" for source, targets in graph.items() for target in targets
                  if (layer_of(source), layer_of(target)) in FORBIDDEN)


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle (``[a, b, ..., a]``) for each strongly connected component with more than one module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[set[str]] = []

    def visit(node: str) -> None:  # Tarjan's algorithm
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in sorted(graph.get(node, ())):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = set()
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.add(member)
                if member == node:
                    break
            components.append(component)

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return [_cycle_in(component, graph) for component in components if len(component) > 1]


def _cycle_in(component: set[str], graph: dict[str, set[str]]) -> list[str]:
    """A shortest cycle through the first module of a strongly connected component (breadth first)."""
    start = min(component)
    previous: dict[str, str] = {}
    frontier = [start]
    while frontier:
        following: list[str] = []
        for node in frontier:
            for target in sorted(graph[node] & component):
                if target == start:
                    path = [node]
                    while path[-1] != start:
                        path.append(previous[path[-1]])
                    return [start, *reversed(path[:-1]), start] if node != start else [start, start]
                if target not in previous:
                    previous[target] = node
                    following.append(target)
        frontier = following
    raise AssertionError(f"no cycle in {component}")  # pragma: no cover


def _problems(graph: dict[str, set[str]]) -> list[str]:
    return ([f"forbidden import: {edge}" for edge in forbidden_edges(graph)]
            + [f"import cycle: {' -> '.join(cycle)}" for cycle in cycles(graph)])


def test_project_modules_are_found() -> None:
    modules = project_modules(ROOT)
    assert {"qsn3d.perception.pipeline", "qsn3d.kb.api", "qsn3d.server.cli", "qsn3d.server.capture"} <= set(modules)
    graph = import_graph(ROOT)
    assert "qsn3d.server.perception_cli" in graph["qsn3d.server.cli"]  # through importlib.import_module
    assert "qsn3d.kb.api" in graph["qsn3d.server.capture"]


def test_layers_and_no_cycles() -> None:
    problems = _problems(import_graph(ROOT))
    assert not problems, "\n".join(problems)


def _write(root: Path, files: Iterable[tuple[str, str]]) -> None:
    for name, text in files:
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


def test_the_check_finds_what_it_should(tmp_path: Path) -> None:
    """The shape of the code before the layers (perception/describe.py of commit 76160dd): kb imported
    inside functions, and describe -> training -> evaluate -> describe hidden the same way."""
    _write(tmp_path, [
        ("perception/__init__.py", ""), ("kb/__init__.py", ""), ("server/__init__.py", ""),
        ("kb/api.py", "from qsn3d.kb import prolog\n"), ("kb/prolog.py", ""),
        ("perception/describe.py", "def load_model():\n    from qsn3d.perception.training import default_model\n"
                                   "def describe():\n    from qsn3d.kb import api\n"),
        ("perception/training.py", "def views():\n    from qsn3d.perception.evaluate import match\n"),
        ("perception/evaluate.py", "def evaluate():\n    from qsn3d.perception.describe import load_model\n"
                                   "    from . import training\n"),
        ("server/cli.py", "import importlib\nMODULES = ['qsn3d.server.app']\n"
                          "def main():\n    for name in MODULES:\n        importlib.import_module(name)\n"),
        ("server/app.py", "import importlib\nimportlib.import_module('qsn3d.server.cli')\n"),
    ])
    graph = import_graph(tmp_path)
    assert forbidden_edges(graph) == ["qsn3d.perception.describe -> qsn3d.kb.api"]
    found = {" -> ".join(cycle) for cycle in cycles(graph)}
    assert found == {"qsn3d.perception.describe -> qsn3d.perception.training -> qsn3d.perception.evaluate"
                     " -> qsn3d.perception.describe",
                     "qsn3d.server.app -> qsn3d.server.cli -> qsn3d.server.app"}
    assert len(_problems(graph)) == 3
