"""The largest function in the engine fits on a screen or two (issue 16): every function under
colsim/engine — kernel factories, the Warp functions and kernels they build — counted by its own
lines (``def`` to its last line, docstring included), at most :data:`LIMIT` lines.

    python tests/test_function_sizes.py        # the 15 largest, for a look
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

ENGINE = Path(__file__).resolve().parents[1] / "colsim" / "engine"
LIMIT = 120

KNOWN: dict[str, int] = {}
"""Functions allowed over LIMIT (none: the sample recorder's factory was split in issue 17's work)."""


def function_sizes(root: Path = ENGINE) -> list[tuple[int, str]]:
    """``(lines, "path:qualified.name")`` of every function below ``root``, largest first."""
    rows = []
    for path in sorted(root.rglob("*.py")):
        where = path.relative_to(root).as_posix()

        def walk(node, prefix: str) -> None:
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    rows.append((child.end_lineno - child.lineno + 1, f"{where}:{prefix}{child.name}"))
                    walk(child, f"{prefix}{child.name}.")
                elif isinstance(child, ast.ClassDef):
                    walk(child, f"{prefix}{child.name}.")
                else:
                    walk(child, prefix)

        walk(ast.parse(path.read_text(encoding="utf-8")), "")
    return sorted(rows, reverse=True)


def test_every_engine_function_fits_on_a_screen_or_two():
    sizes = function_sizes()
    assert len(sizes) > 100, "the engine's functions were not found"
    too_long = [(n, name) for n, name in sizes if n > KNOWN.get(name, LIMIT)]
    assert not too_long, f"functions over {LIMIT} lines: {too_long}"


def test_the_kernel_layouts_are_small():
    sizes = dict((name, n) for n, name in function_sizes())
    for factory in ("kernels/thread.py:make_chunk_kernel", "kernels/lanes.py:make_lanes_kernel", "kernels/chain.py:make_chain_kernel"):
        assert sizes[factory] <= 80, f"{factory}: {sizes[factory]} lines — its step belongs in Layout hooks"


if __name__ == "__main__":
    for n, name in function_sizes()[: int(sys.argv[1]) if len(sys.argv) > 1 else 15]:
        print(f"{n:5d}  {name}")
