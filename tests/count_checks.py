"""Count the checks written in the test suite: ``assert`` statements, ``pytest.raises`` /
``pytest.warns`` blocks and calls of ``*.assert_*`` helpers (``np.testing.assert_allclose``,
``pd.testing.assert_frame_equal``, ...), per file and in total.

A refactoring of the suite must not lower these counts (a test moved is fine, a check dropped is
not). Run: ``python -m tests.count_checks [FOLDER]`` (default: this folder); ``--files`` lists
every file's counts.
"""

from __future__ import annotations

import argparse
import ast
from collections import Counter
from pathlib import Path

HERE = Path(__file__).resolve().parent
KINDS = ("assert", "pytest.raises", "pytest.warns", "assert_helper")


def _kind(node: ast.AST) -> str | None:
    """The kind of check ``node`` is, or None."""
    if isinstance(node, ast.Assert):
        return "assert"
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
        name, owner = node.func.attr, node.func.value
        if isinstance(owner, ast.Name) and owner.id == "pytest" and name in ("raises", "warns"):
            return f"pytest.{name}"
        if name.startswith("assert_"):
            return "assert_helper"
    return None


def count_file(path: Path) -> Counter:
    """Checks of one Python file, by kind."""
    tree = ast.parse(path.read_text(), str(path))
    return Counter(k for node in ast.walk(tree) if (k := _kind(node)) is not None)


def count_tree(root: Path) -> dict[str, Counter]:
    """``relative path -> Counter`` of every ``*.py`` file under ``root``."""
    return {p.relative_to(root).as_posix(): count_file(p) for p in sorted(root.rglob("*.py"))}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root", nargs="?", type=Path, default=HERE)
    ap.add_argument("--files", action="store_true", help="print every file's counts")
    args = ap.parse_args(argv)
    per_file = count_tree(args.root)
    total: Counter = Counter()
    for name, counts in per_file.items():
        total.update(counts)
        if args.files and counts:
            print(name, " ".join(f"{k}={counts[k]}" for k in KINDS))
    print("total", " ".join(f"{k}={total[k]}" for k in KINDS), f"all={sum(total.values())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
