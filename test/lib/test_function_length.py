"""No function over 80 lines without a reason written beside it (issue 22, item 8).

A function (``def``, nested ones and methods included) of the library (``src/``) or the
development tools (``tools/``) longer than :data:`LONGEST` lines, counted from its ``def`` line to
its last line (docstring and comments included), must say why in a ``# long:`` comment with a
reason after it: at the end of its ``def`` line, or in the block of comment lines directly above
it (above its decorators, if it has any)::

    # long: one compiled loop; numba inlines nothing across calls, a split costs a call per step
    @njit(cache=True)
    def _kernel(...):

The convention is documented in docs/testing.md ("Function length")."""

from __future__ import annotations

import ast
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
ROOTS = (REPO / "src", REPO / "tools")
LONGEST = 80
_REASON = re.compile(r"#\s*long:\s*\S.{8,}")  # a reason of a few words, not a bare tag

# Functions still to split or give a reason (an entry no longer over the limit fails the test
# below, so the list only shrinks): none left.
PENDING: set[tuple[str, str]] = set()


def _has_reason(lines: list[str], node: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    """A ``# long:`` reason on the def line or in the comment lines directly above the def and
    its decorators."""
    if _REASON.search(lines[node.lineno - 1]):
        return True
    top = min([node.lineno] + [d.lineno for d in node.decorator_list])
    i = top - 2
    while i >= 0 and lines[i].strip().startswith("#"):
        if _REASON.search(lines[i]):
            return True
        i -= 1
    return False


def long_functions() -> list[tuple[str, str, int, int, bool]]:
    """(file relative to the repository, name, first line, lines, has a reason) of every
    function over :data:`LONGEST` lines under :data:`ROOTS`."""
    out = []
    for root in ROOTS:
        for path in sorted(root.rglob("*.py")):
            if any(part.startswith(".") or part in ("build", "install") for part in path.relative_to(REPO).parts):
                continue
            text = path.read_text()
            lines = text.splitlines()
            for node in ast.walk(ast.parse(text, str(path))):
                if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                    assert node.end_lineno is not None
                    n = node.end_lineno - node.lineno + 1
                    if n > LONGEST:
                        rel = path.relative_to(REPO).as_posix()
                        out.append((rel, node.name, node.lineno, n, _has_reason(lines, node)))
    return out


def test_no_long_function_without_a_reason() -> None:
    bare = [f"{f}:{line} {name} ({n} lines)" for f, name, line, n, why in long_functions()
            if not why and (f, name) not in PENDING]
    assert not bare, (f"functions over {LONGEST} lines without a '# long: <reason>' comment on the def line "
                      "or above it (docs/testing.md, 'Function length'): split them or say why:\n  "
                      + "\n  ".join(bare))


def test_pending_functions_are_still_long() -> None:
    long = {(f, name) for f, name, _, _, why in long_functions() if not why}
    gone = sorted(PENDING - long)
    assert not gone, f"no longer over {LONGEST} lines (or now with a reason): remove from PENDING: {gone}"


def test_the_reason_convention_is_recognized() -> None:
    src = (
        "# long: one compiled loop, a split costs a call per step\n"
        "@decorator\n"
        "def a():\n    pass\n"
        "def b():  # long: the table's rows in the order printed\n    pass\n"
        "# long:\n"
        "def c():\n    pass\n"
        "x = 1\n"
        "def d():\n    pass\n"
    )
    lines = src.splitlines()
    funcs = {n.name: n for n in ast.walk(ast.parse(src)) if isinstance(n, ast.FunctionDef)}
    assert _has_reason(lines, funcs["a"]) and _has_reason(lines, funcs["b"])
    assert not _has_reason(lines, funcs["c"])  # a bare tag is no reason
    assert not _has_reason(lines, funcs["d"])
