"""The import graph (docs/ARCHITECTURE.md): layers that import only downward, no cycles between
modules (lazy imports inside functions included), and no private name imported across modules.

Read from the source with ``ast``, so nothing is imported and every import counts, wherever it is.
"""

import ast
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: Source folders and the package each one is (pyproject.toml's package-dir).
FOLDERS = {"skyref": "skyref", "atmosphere": "skyref.atmosphere", "plugins": "skyref.plugins",
           "scenes": "skyref.scenes", "validate": "skyref.validate"}
#: The layers, lowest first: a module may import its own layer and those below it.
LAYERS = ("base", "physics", "models", "projection", "plugins", "scenes", "validate", "cli")


def layer(module: str) -> str:
    """The layer of a module of the package."""
    if module in ("skyref", "skyref.errors", "skyref.files"):
        return "base"
    for prefix, name in (("skyref.atmosphere.models", "models"), ("skyref.atmosphere", "physics"),
                         ("skyref.scenes.projection", "projection"), ("skyref.plugins", "plugins"),
                         ("skyref.scenes", "scenes"), ("skyref.validate", "validate")):
        if module == prefix or module.startswith(prefix + "."):
            return name
    return "cli"


def module_name(path: Path) -> str:
    folder, *rest = path.relative_to(ROOT).with_suffix("").parts
    parts = [FOLDERS[folder], *rest]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def sources() -> dict[str, ast.Module]:
    return {module_name(path): ast.parse(path.read_text(encoding="utf-8"))
            for folder in FOLDERS for path in sorted((ROOT / folder).rglob("*.py"))}


SOURCES = sources()


def imports(tree: ast.Module) -> list[tuple[str, str | None]]:
    """(module, name or None) of every import of the package in ``tree``: ``from M import N`` gives
    (M.N, None) when M.N is a module of the package, else (M, N)."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "skyref":
            for alias in node.names:
                child = f"{node.module}.{alias.name}"
                found.append((child, None) if child in SOURCES else (node.module, alias.name))
        elif isinstance(node, ast.Import):
            found += [(alias.name, None) for alias in node.names if alias.name.split(".")[0] == "skyref"]
    return found


def graph() -> dict[str, set[str]]:
    edges = defaultdict(set)
    for module, tree in SOURCES.items():
        edges[module] |= {target for target, _ in imports(tree) if target != module}
    return edges


def test_the_sources_are_found():
    assert {"skyref.cli", "skyref.atmosphere.phase", "skyref.plugins.fast", "skyref.scenes.projection",
            "skyref.validate.metrics", "skyref.atmosphere.models.base"} <= set(SOURCES)


def test_no_import_runs_upward():
    upward = sorted(f"{module} ({layer(module)}) imports {target} ({layer(target)})"
                    for module, targets in graph().items() for target in targets
                    if LAYERS.index(layer(target)) > LAYERS.index(layer(module)))
    assert not upward, "\n".join(upward)


def test_no_module_imports_a_private_name_of_another():
    private = sorted(f"{module} imports {target}.{name}" for module, tree in SOURCES.items()
                     for target, name in imports(tree)
                     if name and name.startswith("_") and not name.startswith("__") and target != module)
    assert not private, "\n".join(private)


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, iterative)."""
    index, low, on_stack, stack, found = {}, {}, set(), [], []
    for start in sorted(edges):
        if start in index:
            continue
        work = [(start, iter(sorted(edges[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(edges.get(child, ())))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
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


def test_cycles_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_two_modules_import_each_other():
    found = cycles(graph())
    assert not found, "\n".join(" <-> ".join(component) for component in found)
