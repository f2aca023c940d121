"""The development tools (``tools/cdpr_tools``: the benchmarks, the soundness sweep, the measured
table) are no part of the runtime package: ``cdpr_monitor`` holds no such module, and no module
of it imports ``cdpr_tools`` (function-level imports included), in the source tree and in the
package as this interpreter imports it; the tools themselves import from ``tools/``."""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

import pytest

import cdpr_monitor

REPO = Path(__file__).resolve().parents[2]
DEV_MODULES = ("benchmarks", "sweep", "measured_table")


def _package_dirs() -> list[Path]:
    """The package's source directory and the directory it is imported from (the same files
    through colcon's symlinks, or a copy)."""
    dirs = [REPO / "src" / "cdpr_monitor" / "cdpr_monitor", Path(cdpr_monitor.__file__).parent]
    return list(dict.fromkeys(dirs))


def _imports(path: Path) -> list[tuple[int, str, tuple[str, ...]]]:
    """(level, module, names) of every import statement of a module (relative level 0: absolute)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(0, a.name, ()) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            out.append((node.level, node.module or "", tuple(a.name for a in node.names)))
    return out


@pytest.mark.parametrize("name", DEV_MODULES)
def test_the_runtime_package_has_no_development_module(name: str) -> None:
    assert importlib.util.find_spec(f"cdpr_monitor.{name}") is None
    for d in _package_dirs():
        assert not list(d.rglob(f"{name}.py")), d


def test_the_runtime_package_imports_nothing_from_the_tools() -> None:
    for d in _package_dirs():
        modules = sorted(p for p in d.rglob("*.py") if "__pycache__" not in p.parts)
        assert len(modules) > 20, d
        for path in modules:
            for level, module, names in _imports(path):
                assert not module.startswith("cdpr_tools"), (path, module)
                # from . import sweep / from .benchmarks import ... / from cdpr_monitor import sweep
                top = module.split(".")[0] if module else ""
                inside = level > 0 or top == "cdpr_monitor"
                assert not (inside and (set(module.split(".")) | set(names)) & set(DEV_MODULES)), (path, module, names)


def test_the_tools_import_from_the_tools_tree() -> None:
    import cdpr_tools
    from cdpr_tools import measured_table, sweep

    assert Path(cdpr_tools.__file__).resolve().parent == REPO / "tools" / "cdpr_tools"
    assert callable(sweep.main) and callable(measured_table.main)
    assert importlib.util.find_spec("cdpr_tools.benchmarks") is not None
