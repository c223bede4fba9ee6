"""The package's layers as folders: data flows one way, and no module imports one above it.

Ranks, lowest first: support < model < io < simulation < estimation < experiment < the top
(api, campaign, studies, cli). A module may import its own folder or any folder below it; the
test reads every import statement with `ast`, including those inside functions, and also checks
that the module graph has no cycle.
"""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "ggfit"
RANKS = {"support": 0, "model": 1, "io": 2, "simulation": 3, "estimation": 4, "experiment": 5}
TOP = 6


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _rank(module: str) -> int:
    parts = module.split(".")
    return RANKS.get(parts[1], TOP) if len(parts) > 1 else TOP


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0 and node.module.startswith("ggfit"):
            found.add(node.module)
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level:
            raise AssertionError(f"{path}: relative import; the package's imports are absolute")
        elif isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names if alias.name.startswith("ggfit"))
    return found


def _graph() -> dict[str, set[str]]:
    modules = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    return {name: {m for m in _imports(path) if m in modules and m != name} for name, path in modules.items()}


def test_no_folder_imports_a_folder_above_it():
    upward = [
        f"{name} -> {target}"
        for name, targets in _graph().items()
        for target in targets
        if _rank(target) > _rank(name)
    ]
    assert not upward, "imports into a higher layer: " + "; ".join(sorted(upward))


def test_module_graph_has_no_cycle():
    packages = {_module_name(p) for p in PACKAGE.rglob("__init__.py")}
    graph = {name: targets - packages for name, targets in _graph().items()}
    state: dict[str, int] = {}
    cycles = []

    def visit(node, path):
        state[node] = 1
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                cycles.append(" -> ".join([*path[path.index(nxt):], nxt]))
            elif nxt not in state:
                visit(nxt, [*path, nxt])
        state[node] = 2

    for start in sorted(graph):
        if start not in state:
            visit(start, [start])
    assert not cycles, "import cycles: " + "; ".join(cycles)


def test_model_layer_imports_no_solver_and_no_plotting():
    for path in (PACKAGE / "model").glob("*.py"):
        names = {a.name for n in ast.walk(ast.parse(path.read_text())) if isinstance(n, ast.Import) for a in n.names}
        names |= {n.module for n in ast.walk(ast.parse(path.read_text())) if isinstance(n, ast.ImportFrom) and n.module}
        assert not {m for m in names if m.startswith(("matplotlib", "ggfit.estimation", "scipy.optimize"))}, path
