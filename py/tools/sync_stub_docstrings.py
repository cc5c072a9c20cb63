"""Copy the compiled module's docstrings into ``py/frontier_gym/_core.pyi``.

The stub's types are written by hand; its docstrings must equal the compiled ones
(``tests/test_stubs.py`` checks it). After changing a docstring in ``py/src``, rebuild the
extension and run ``python py/tools/sync_stub_docstrings.py``: every class, method, property
and function of the stub gets its compiled docstring (constructors none: pyo3 documents them on
the class). Names the stub lacks are reported, not invented.
"""

from __future__ import annotations

import ast
import inspect
import sys
from pathlib import Path
from typing import Any

from frontier_gym import _core

STUB = Path(__file__).resolve().parents[1] / "frontier_gym" / "_core.pyi"


def compiled_doc(obj: Any) -> str | None:
    doc = getattr(obj, "__doc__", None)
    return inspect.cleandoc(doc) if doc else None


def render(doc: str, indent: str) -> list[str]:
    lines = doc.split("\n")
    if len(lines) == 1:
        return [f'{indent}"""{lines[0]}"""\n']
    body = [f'{indent}"""{lines[0]}\n'] + [f"{indent}{line}\n" if line else "\n" for line in lines[1:]]
    return body + [f'{indent}"""\n']


def edits(tree: ast.Module, lines: list[str]) -> tuple[list[tuple[int, int, list[str]]], list[str]]:
    """(first line, end line, replacement) per docstring to write, 1-based inclusive (an end
    before the first line inserts); and the stub names with no compiled counterpart."""
    out: list[tuple[int, int, list[str]]] = []
    missing: list[str] = []

    def visit(node: ast.ClassDef | ast.FunctionDef, obj: Any, name: str) -> None:
        want = None if node.name == "__new__" else compiled_doc(obj)
        body = node.body
        first = body[0]
        has = isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str)
        indent = " " * (node.col_offset + 4)
        assert first.end_lineno is not None
        if has:
            if want is None:
                # A body of only the docstring keeps a body: `...`.
                out.append((first.lineno, first.end_lineno, [] if len(body) > 1 else [f"{indent}...\n"]))
            elif ast.get_docstring(node) != want:
                out.append((first.lineno, first.end_lineno, render(want, indent)))
        elif want is not None:
            if isinstance(first, ast.Expr):
                # `def f(...) -> T: ...`: the `...` gives way to the docstring.
                line = lines[first.lineno - 1]
                out.append((first.lineno, first.lineno, [line[: first.col_offset].rstrip() + "\n", *render(want, indent)]))
            else:
                out.append((first.lineno, first.lineno - 1, render(want, indent)))

    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)) and not node.name.startswith("_"):
            if not hasattr(_core, node.name):
                missing.append(node.name)
                continue
            obj = getattr(_core, node.name)
            visit(node, obj, node.name)
            if isinstance(node, ast.ClassDef) and not issubclass(obj, BaseException):
                for member in node.body:
                    if isinstance(member, ast.FunctionDef):
                        attr = inspect.getattr_static(obj, member.name, None)
                        if attr is None:
                            missing.append(f"{node.name}.{member.name}")
                            continue
                        target = attr.__func__ if isinstance(attr, staticmethod) else attr
                        visit(member, target, f"{node.name}.{member.name}")
    return out, missing


def main() -> int:
    text = STUB.read_text().splitlines(keepends=True)
    changes, missing = edits(ast.parse("".join(text)), text)
    for first, end, lines in sorted(changes, reverse=True):
        text[first - 1 : end] = lines
    STUB.write_text("".join(text))
    print(f"{len(changes)} docstring(s) written to {STUB.name}")
    for name in missing:
        print(f"not in the compiled module: {name}", file=sys.stderr)
    return 1 if missing else 0


if __name__ == "__main__":
    raise SystemExit(main())
