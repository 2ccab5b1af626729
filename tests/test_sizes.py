"""No function over 80 lines and no module over 500 lines anywhere in the package.

A function counts from its ``def`` line to its last line (decorators excluded), docstring and
comments included: what a reader has to hold at once. Exceptions are listed here with the
reason, at most three.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "quadtrack"
MAX_FUNCTION_LINES = 80
MAX_MODULE_LINES = 500
# "module" or "module:function" -> why it may be longer. None today.
EXCEPTIONS: dict[str, str] = {}


def _function_sizes(tree: ast.AST, module: str) -> dict[str, int]:
    """Lines per function and method of a parsed module (``module:qualified.name``)."""
    out = {}
    stack: list[tuple[ast.AST, str]] = [(tree, "")]
    while stack:
        node, prefix = stack.pop()
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                qualified = f"{prefix}{child.name}"
                if not isinstance(child, ast.ClassDef):
                    end = child.end_lineno or child.lineno
                    out[f"{module}:{qualified}"] = end - child.lineno + 1
                stack.append((child, qualified + "."))
    return out


def _sizes(package: Path) -> tuple[dict[str, int], dict[str, int]]:
    """Lines per module and per function under ``package``."""
    modules, functions = {}, {}
    for path in sorted(package.rglob("*.py")):
        name = path.relative_to(package.parent).with_suffix("").as_posix().replace("/", ".")
        text = path.read_text(encoding="utf-8")
        modules[name] = len(text.splitlines())
        functions.update(_function_sizes(ast.parse(text), name))
    return modules, functions


def _too_long(sizes: dict[str, int], limit: int) -> list[str]:
    return [
        f"{name} ({n} lines)" for name, n in sizes.items() if n > limit and name not in EXCEPTIONS
    ]


def test_no_function_is_over_80_lines() -> None:
    _, functions = _sizes(PACKAGE)
    assert _too_long(functions, MAX_FUNCTION_LINES) == []


def test_no_module_is_over_500_lines() -> None:
    modules, _ = _sizes(PACKAGE)
    assert _too_long(modules, MAX_MODULE_LINES) == []


def test_exceptions_are_few_and_still_needed() -> None:
    modules, functions = _sizes(PACKAGE)
    sizes = {**modules, **functions}
    assert len(EXCEPTIONS) <= 3
    for name in EXCEPTIONS:
        limit = MAX_FUNCTION_LINES if ":" in name else MAX_MODULE_LINES
        assert sizes.get(name, 0) > limit, f"{name} is within the limit: drop its exception"


def test_the_counter_sees_nested_functions_and_methods(tmp_path: Path) -> None:
    package = tmp_path / "pkg"
    package.mkdir()
    body = "\n".join(f"    x{i} = {i}" for i in range(81))
    (package / "long.py").write_text(
        f"class A:\n    def method(self):\n{body.replace('    ', '        ')}\n\n"
        f"def outer():\n    def inner():\n{body.replace('    ', '        ')}\n    return inner\n",
        encoding="utf-8",
    )
    modules, functions = _sizes(package)
    assert functions["pkg.long:A.method"] == 82
    assert functions["pkg.long:outer.inner"] == 82
    assert functions["pkg.long:outer"] == 84
    assert modules["pkg.long"] == 168
