"""The package's layers point down only, with no import cycles, as docs/architecture.md says.

Every import a module makes counts, at the top or inside a function (a lazy import is still a
dependency), except those under ``if TYPE_CHECKING:``. Importing ``a.b.c`` runs the packages
``a`` and ``a.b`` too, so a module depends on its target's parent packages as well (except its
own, which are running already).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "quadtrack"
DOC = Path(__file__).resolve().parents[1] / "docs" / "architecture.md"


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _resolve(name: str, modules: dict[str, Path]) -> str | None:
    """The module of ``modules`` that ``name`` is, or lies in (an attribute of a module)."""
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def _imports(module: str, path: Path, modules: dict[str, Path]) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    hidden = {
        id(sub)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
        for sub in ast.walk(node)
    }
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if id(node) in hidden:
            continue
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            names = [base, *(f"{base}.{alias.name}" for alias in node.names)]
        else:
            continue
        for name in names:
            target = _resolve(name, modules)
            while target is not None and target != module:
                found.add(target)
                target = _resolve(target.rpartition(".")[0], modules)  # its parents run too
    # A module's own packages are running already when it imports a sibling, and the root
    # only names the public API.
    return {m for m in found if m != "quadtrack" and not module.startswith(m + ".")}


GRAPH = {m: _imports(m, p, MODULES) for m, p in MODULES.items()}


def _layers() -> list[list[str]]:
    """The layers of docs/architecture.md, top first: each a list of module patterns."""
    text = DOC.read_text(encoding="utf-8")
    block = text.split("<!-- layers -->")[1]
    rows = re.findall(r"^\d+\. (.*?):", block, flags=re.MULTILINE)
    return [re.findall(r"`([^`]+)`", row) for row in rows]


def _layer_of(module: str, layers: list[list[str]]) -> int:
    """Index of the layer whose longest pattern matches ``module`` (``x.*``: x and below)."""
    best, where = -1, -1
    for k, patterns in enumerate(layers):
        for pattern in patterns:
            stem = pattern.removesuffix(".*")
            hit = module == stem or (pattern.endswith(".*") and module.startswith(stem + "."))
            if hit and len(stem) > best:
                best, where = len(stem), k
    return where


def test_every_module_is_in_one_layer() -> None:
    layers = _layers()
    assert len(layers) >= 5
    missing = [m for m in MODULES if m != "quadtrack" and _layer_of(m, layers) < 0]
    assert not missing, f"modules in no layer of docs/architecture.md: {missing}"


def test_imports_point_down_or_sideways_only() -> None:
    layers = _layers()
    upward = [
        f"{m} (layer {_layer_of(m, layers) + 1}) -> {t} (layer {_layer_of(t, layers) + 1})"
        for m, targets in GRAPH.items()
        if m != "quadtrack"
        for t in sorted(targets)
        if _layer_of(t, layers) < _layer_of(m, layers)
    ]
    assert not upward, "imports from a lower layer to a higher one:\n" + "\n".join(upward)


def test_there_is_no_import_cycle() -> None:
    # Tarjan's strongly connected components: any component of two or more is a cycle.
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in GRAPH[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in GRAPH:
        if v not in index:
            visit(v)
    assert not cycles, f"import cycles: {cycles}"


def test_the_walker_counts_lazy_imports_and_parents_but_not_type_checking(
    tmp_path: Path,
) -> None:
    root = tmp_path / "quadtrack"
    (root / "sub").mkdir(parents=True)
    files = {
        "__init__.py": "",
        "sub/__init__.py": "",
        "sub/low.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
        "    from quadtrack import high\n",
        "high.py": "def f():\n    from quadtrack.sub.low import thing\n",
    }
    for name, text in files.items():
        (root / name).write_text(text, encoding="utf-8")
    modules = {
        "quadtrack": root / "__init__.py",
        "quadtrack.sub": root / "sub/__init__.py",
        "quadtrack.sub.low": root / "sub/low.py",
        "quadtrack.high": root / "high.py",
    }
    assert _imports("quadtrack.high", modules["quadtrack.high"], modules) == {
        "quadtrack.sub.low",
        "quadtrack.sub",
    }
    assert _imports("quadtrack.sub.low", modules["quadtrack.sub.low"], modules) == set()
