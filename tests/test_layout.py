"""The package and the core import one way: no module imports one that imports it back.

Every import counts wherever it stands (a lazy import inside a function or under
``TYPE_CHECKING`` is still a dependency of the design). A package ``__init__`` that defines
nothing only hands names on, so importing a name from it ties the importer to the module that
defines the name, not to the whole package.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "python" / "kinsieve"
CORE = ROOT / "rust" / "kinsieve-core" / "src"


def _python_modules() -> dict[str, Path]:
    modules = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        modules[name] = path
    return modules


def _absolute(module: str, path: Path, node: ast.ImportFrom) -> str:
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    if not node.level:
        return node.module or ""
    parts = package.split(".")
    base = ".".join(parts[: len(parts) - (node.level - 1)])
    return f"{base}.{node.module}" if node.module else base


def _compiled(source: str, name: str) -> bool:
    """Whether ``source.name`` is the compiled extension (a stub and no source)."""
    stub = PACKAGE.parent.joinpath(*source.split("."), f"{name}.pyi")
    return stub.exists() and not stub.with_suffix(".py").exists()


def _handed_on(modules: dict[str, Path], trees: dict[str, ast.Module]) -> dict[str, dict]:
    """For each package ``__init__`` that defines nothing: name → (module, name) it imports."""
    faces: dict[str, dict] = {}
    for module, path in modules.items():
        body = trees[module].body
        if path.name != "__init__.py" or any(
            isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) for n in body
        ):
            continue
        faces[module] = {
            alias.asname or alias.name: (_absolute(module, path, node), alias.name)
            for node in ast.walk(trees[module])
            if isinstance(node, ast.ImportFrom)
            for alias in node.names
        }
    return faces


def python_graph() -> dict[str, set[str]]:
    modules = _python_modules()
    trees = {m: ast.parse(p.read_text(encoding="utf-8")) for m, p in modules.items()}
    faces = _handed_on(modules, trees)

    def owner(source: str, name: str, depth: int = 0) -> str | None:
        if f"{source}.{name}" in modules:
            return f"{source}.{name}"
        if name in faces.get(source, {}) and depth < 20:
            return owner(*faces[source][name], depth + 1)
        return source if source in modules else None

    graph: dict[str, set[str]] = {m: set() for m in modules}
    for module, path in modules.items():
        if module in faces:
            continue
        for node in ast.walk(trees[module]):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names if a.name in modules]
            elif isinstance(node, ast.ImportFrom):
                source = _absolute(module, path, node)
                if not source.startswith("kinsieve"):
                    continue
                targets = [
                    owner(source, a.name) for a in node.names if not _compiled(source, a.name)
                ]
            else:
                continue
            for target in targets:
                if target in faces:  # a whole face: tied to everything it hands on
                    graph[module] |= {owner(*faces[target][n]) for n in faces[target]} - {None}
                elif target:
                    graph[module].add(target)
        graph[module].discard(module)
    return graph


def rust_graph() -> dict[str, set[str]]:
    files = {}
    for path in CORE.rglob("*.rs"):
        parts = path.relative_to(CORE).with_suffix("").parts
        parts = parts[:-1] if parts[-1] == "mod" else parts
        files["::".join(("crate", *parts)) if parts != ("lib",) else "crate"] = path
    use = re.compile(r"\bcrate::([A-Za-z0-9_:]+)")
    graph: dict[str, set[str]] = {m: set() for m in files}
    for module, path in files.items():
        text = re.sub(r"//[^\n]*", "", path.read_text(encoding="utf-8"))
        for match in use.finditer(text):
            target = "crate::" + match.group(1).rstrip(":")
            while target not in files and target.count("::") > 1:
                target = target.rsplit("::", 1)[0]
            if target in files and target not in (module, "crate"):
                graph[module].add(target)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[set[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[set[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(component)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_python_package_has_no_import_cycle():
    assert cycles(python_graph()) == []


def test_the_core_crate_has_no_module_cycle():
    assert cycles(rust_graph()) == []


def test_a_cycle_is_found():
    # the check itself: a module importing one that imports it back
    assert cycles({"a": {"b"}, "b": {"a", "c"}, "c": set()}) == [{"a", "b"}]
