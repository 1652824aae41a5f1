"""The vehicle and simulator code stays in short functions with few positional arguments
(docs/conventions.md): no function in ``sim/`` or ``control/`` longer than 80 lines, and the
closed loop's pieces take at most 4 positional arguments besides ``self``."""

from __future__ import annotations

import ast

import pytest

from conftest import REPO_ROOT

PACKAGE = REPO_ROOT / "src" / "curvitrack"
MAX_LINES = 80
MAX_POSITIONAL = 4
#: the closed loop (run_chase) and the pieces it wires
CLOSED_LOOP = ("closed_loop.py", "chase_world.py", "sensor_suite.py", "chase_log.py")


def functions(folder: str):
    for path in sorted((PACKAGE / folder).glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                yield path, node


def positional(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    names = [a.arg for a in (*node.args.posonlyargs, *node.args.args)]
    return len(names) - (1 if names and names[0] in ("self", "cls") else 0)


@pytest.mark.parametrize("folder", ["sim", "control"])
def test_no_function_is_longer_than_80_lines(folder):
    found = list(functions(folder))
    assert len(found) > 20  # the walk sees the package
    long = [
        f"{path.name}:{node.lineno} {node.name} ({node.end_lineno - node.lineno + 1} lines)"
        for path, node in found
        if node.end_lineno - node.lineno + 1 > MAX_LINES
    ]
    assert not long, long


def test_the_closed_loops_pieces_take_at_most_4_positional_arguments():
    wide = [
        f"{path.name}:{node.lineno} {node.name} ({positional(node)})"
        for path, node in functions("sim")
        if path.name in CLOSED_LOOP and positional(node) > MAX_POSITIONAL
    ]
    assert not wide, wide
