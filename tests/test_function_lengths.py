"""Functions short enough to read at once: no Python function of the package over 60 lines
and no Rust function of the crates over 80 (docs/architecture.md). A Python function's
docstring does not count (it is read, not traced); a Rust function is measured from its
``fn`` line to its closing brace, strings and comments aside."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYTHON_LIMIT = 60
RUST_LIMIT = 80


def python_lengths(path: Path) -> list[tuple[int, str]]:
    """(lines without the docstring, name) of every function and method in ``path``."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            continue
        lines = node.end_lineno - node.lineno + 1
        first = node.body[0]
        if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
            if isinstance(first.value.value, str):
                lines -= first.end_lineno - first.lineno + 1
        out.append((lines, f"{path.relative_to(ROOT)}:{node.lineno} {node.name}"))
    return out


RUST_FN = re.compile(r"^\s*(pub(\([^)]*\))?\s+)?(const\s+)?(unsafe\s+)?fn\s+(\w+)")
RUST_TOKEN = re.compile(
    r'//[^\n]*|/\*.*?\*/|r#*"(?:.|\n)*?"#*|"(?:\\.|[^"\\])*"|\'(?:\\.|[^\'\\])\'', re.S
)


def blank_literals(text: str) -> str:
    """``text`` with comments, strings and char literals blanked, newlines kept."""
    return RUST_TOKEN.sub(lambda m: re.sub(r"[^\n]", " ", m.group(0)), text)


def rust_lengths(path: Path) -> list[tuple[int, str]]:
    """(lines from ``fn`` to its closing brace, name) of every Rust function with a body."""
    lines = blank_literals(path.read_text()).splitlines()
    out = []
    for start, line in enumerate(lines):
        match = RUST_FN.match(line)
        if match:
            end = body_end(lines, start)
            if end is not None:
                where = f"{path.relative_to(ROOT)}:{start + 1} {match.group(5)}"
                out.append((end - start + 1, where))
    return out


def body_end(lines: list[str], start: int) -> int | None:
    """The line of the brace closing the body opened after ``lines[start]``; None for a
    declaration without a body (a trait method)."""
    depth, opened = 0, False
    for i in range(start, len(lines)):
        for c in lines[i]:
            if c == ";" and not opened:
                return None
            if c == "{":
                depth, opened = depth + 1, True
            elif c == "}":
                depth -= 1
                if opened and depth == 0:
                    return i
    return None


def sources(folder: str, suffix: str) -> list[Path]:
    return sorted(p for p in (ROOT / folder).rglob(f"*{suffix}") if "target" not in p.parts)


def test_the_measures_see_the_code():
    python = [n for p in sources("python", ".py") for n in python_lengths(p)]
    rust = [n for p in sources("crates", ".rs") for n in rust_lengths(p)]
    assert len(python) > 300 and len(rust) > 300
    assert any(name.endswith(" simulate_batch") for _, name in python)
    assert any(name.endswith(" fill") for _, name in rust)


def test_a_rust_body_is_measured_to_its_closing_brace():
    code = 'fn f() {\n    let s = "}";\n    // }\n    if x { y }\n}\nfn g();\n'
    lines = blank_literals(code).splitlines()
    assert body_end(lines, 0) == 4
    assert body_end(lines, 5) is None


def test_no_python_function_is_too_long():
    long = [
        f"{name}: {n} lines"
        for p in sources("python", ".py")
        for n, name in python_lengths(p)
        if n > PYTHON_LIMIT
    ]
    assert long == []


def test_no_rust_function_is_too_long():
    long = [
        f"{name}: {n} lines"
        for p in sources("crates", ".rs")
        for n, name in rust_lengths(p)
        if n > RUST_LIMIT
    ]
    assert long == []
