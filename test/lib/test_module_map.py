"""docs/architecture.md's module map and import rules, checked on the sources (parsed with ast,
nothing imported): every module in exactly one layer, imports only downwards (function-level
imports included), the library ROS-free, no import circle at module level (the function-level
ones are the listed debts), the numba-free modules, the node executables apart, nodes/common.py
defining nothing.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
PKG = REPO / "src" / "cdpr_monitor" / "cdpr_monitor"
TOOLS = REPO / "tools" / "cdpr_tools"
DOC = REPO / "docs" / "architecture.md"

#: the layers of the library (1-4); 5-6 are the nodes, 7 the tools
LIBRARY_LAYERS = (1, 2, 3, 4)
#: rule 3: the circles that function-level imports close (debts named in the doc), as sets of modules
CIRCLE_DEBTS = {frozenset({"params", "caspr"})}
#: rule 4: importing these imports neither numba nor ROS
NUMBA_FREE = ("records", "verdict", "interval", "settings", "node_params", "settingsgen", "timeline", "report",
              "winch", "joint_input")
#: rule 5: the imports between node executables allowed
EXECUTABLE_EDGES = {("nodes.bringup", x) for x in ("nodes.certifier", "nodes.joint_input", "nodes.recorder",
                                                   "nodes.winch_sim")} \
    | {("nodes.paramdoc", x) for x in ("nodes.certifier", "nodes.joint_input", "nodes.recorder",
                                       "nodes.trajectory_checker", "nodes.winch_sim")} \
    | {("nodes.winch_sim", "nodes.joint_input")}
ROS_ROOTS = ("rclpy", "rcl_interfaces", "launch", "launch_ros", "cdpr_msgs", "cdpr_tools")


def _layers() -> dict[str, int]:
    """module ('tracker', 'nodes.certifier', 'cdpr_tools.sweep') -> its layer, from the doc."""
    out: dict[str, int] = {}
    layer = 0
    for line in DOC.read_text().splitlines():
        m = re.match(r"### Layer (\d+):", line)
        if m:
            layer = int(m.group(1))
            continue
        m = re.match(r"\| `([a-z_/]+)\.py` \|", line)
        if m and layer:
            name = m.group(1).replace("/", ".")
            assert name not in out, f"{name} in two tables of docs/architecture.md"
            out[name] = layer
    return out


def _module_files() -> dict[str, Path]:
    files = {p.stem: p for p in PKG.glob("*.py")}
    files.update({f"nodes.{p.stem}": p for p in (PKG / "nodes").glob("*.py")})
    files.update({f"cdpr_tools.{p.stem}": p for p in TOOLS.glob("*.py")})
    return files


class _Import:
    """One import: the importing module, the imported name (a package module or an external
    root), at module level or not, under TYPE_CHECKING or not."""

    def __init__(self, target: str, top: bool, typing_only: bool, internal: bool) -> None:
        self.target, self.top, self.typing_only, self.internal = target, top, typing_only, internal


def _imports(module: str, path: Path) -> list[_Import]:
    tree = ast.parse(path.read_text())
    package = module.split(".")[:-1] if "." in module else []
    if module.startswith("cdpr_tools."):
        package = []
    out: list[_Import] = []

    def visit(node: ast.AST, top: bool, typing_only: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                for sub in child.body:
                    visit_one(sub, top, True)
                for sub in child.orelse:
                    visit_one(sub, top, typing_only)
            else:
                visit_one(child, top, typing_only)

    def visit_one(child: ast.AST, top: bool, typing_only: bool) -> None:
        if isinstance(child, ast.Import):
            for a in child.names:
                name = a.name
                internal = name.startswith("cdpr_monitor.")
                out.append(_Import(name.removeprefix("cdpr_monitor.") if internal else name.split(".")[0], top,
                                   typing_only, internal))
        elif isinstance(child, ast.ImportFrom):
            if child.level == 0:
                mod = child.module or ""
                if mod == "cdpr_monitor" or mod.startswith("cdpr_monitor."):
                    base = mod.removeprefix("cdpr_monitor").lstrip(".")
                    _add_from(base.split(".") if base else [], child, top, typing_only)
                else:
                    out.append(_Import(mod.split(".")[0], top, typing_only, False))
            else:
                base = package[: len(package) - (child.level - 1)] if child.level > 1 else list(package)
                _add_from(base + (child.module.split(".") if child.module else []), child, top, typing_only)
        elif isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef | ast.Lambda):
            visit(child, False if not isinstance(child, ast.ClassDef) else top, typing_only)
        else:
            visit(child, top, typing_only)

    def _add_from(parts: list[str], child: ast.ImportFrom, top: bool, typing_only: bool) -> None:
        known = _module_files()
        for a in child.names:
            full = ".".join([*parts, a.name])
            target = full if full in known else ".".join(parts)
            if target:
                out.append(_Import(target, top, typing_only, True))

    visit(tree, True, False)
    return out


@pytest.fixture(scope="module")
def graph() -> dict[str, list[_Import]]:
    return {m: _imports(m, p) for m, p in _module_files().items()}


def test_every_module_is_in_exactly_one_layer() -> None:
    layers = _layers()
    files = _module_files()
    assert sorted(set(files) - set(layers)) == [], "modules missing from docs/architecture.md's map"
    assert sorted(set(layers) - set(files)) == [], "modules in docs/architecture.md that do not exist"
    for m, layer in layers.items():
        if m.startswith("nodes."):
            assert layer in (5, 6), m
        elif m.startswith("cdpr_tools."):
            assert layer == 7, m
        else:
            assert layer in LIBRARY_LAYERS, m


def test_imports_go_downwards_only(graph: dict[str, list[_Import]]) -> None:
    """Rule 1, function-level imports included."""
    layers = _layers()
    bad = [f"{m} (layer {layers[m]}) imports {i.target} (layer {layers[i.target]})"
           for m, imps in graph.items() for i in imps
           if i.internal and i.target in layers and layers[i.target] > layers[m]]
    assert bad == []


def test_the_library_is_ros_free(graph: dict[str, list[_Import]]) -> None:
    """Rule 2: no ROS client library, message package, node module or tool, in any function."""
    layers = _layers()
    bad = []
    for m, imps in graph.items():
        if layers[m] not in LIBRARY_LAYERS:
            continue
        for i in imps:
            if i.internal and (i.target == "nodes" or i.target.startswith("nodes.")):
                bad.append(f"{m} imports cdpr_monitor.{i.target}")
            elif not i.internal and (i.target in ROS_ROOTS or i.target.endswith("_msgs")
                                     or i.target.startswith("rosidl")):
                bad.append(f"{m} imports {i.target}")
    assert bad == []


def _internal_edges(graph: dict[str, list[_Import]], top_only: bool) -> dict[str, set[str]]:
    return {m: {i.target for i in imps if i.internal and i.target in graph and i.target != m
                and (i.top or not top_only)} for m, imps in graph.items()}


def _reaches(edges: dict[str, set[str]], start: str, goal: str) -> bool:
    seen, todo = set(), [start]
    while todo:
        m = todo.pop()
        if m == goal:
            return True
        if m not in seen:
            seen.add(m)
            todo.extend(edges.get(m, ()))
    return False


def test_no_import_circle(graph: dict[str, list[_Import]]) -> None:
    """Rule 3: the module-level imports (TYPE_CHECKING ones included) form no circle; a
    function-level import that closes one is a listed debt."""
    top = _internal_edges(graph, top_only=True)
    circles = sorted((a, b) for a, bs in top.items() for b in bs if _reaches(top, b, a))
    assert circles == [], "module-level import circles"
    every = _internal_edges(graph, top_only=False)
    circles_of = {frozenset(m for m in every if _reaches(every, a, m) and _reaches(every, m, a))
                  for a in every}
    found = {c for c in circles_of if len(c) > 1}
    new = sorted(sorted(c) for c in found - CIRCLE_DEBTS)
    assert found <= CIRCLE_DEBTS, f"new function-level import circles: {new}"


@pytest.mark.parametrize("module", NUMBA_FREE)
def test_numba_free_modules(module: str, graph: dict[str, list[_Import]]) -> None:
    """Rule 4: following the module-level imports executed at import (not TYPE_CHECKING ones)
    through the package reaches no numba, llvmlite or ROS import."""
    seen, todo, found = set(), [module], []
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        for i in graph[m]:
            if not i.top or i.typing_only:
                continue
            if i.internal and i.target in graph:
                todo.append(i.target)
            elif not i.internal and (i.target in ("numba", "llvmlite", *ROS_ROOTS) or i.target.endswith("_msgs")):
                found.append(f"{m} imports {i.target}")
    assert found == [], f"importing {module}"


def test_node_executables_stay_apart(graph: dict[str, list[_Import]]) -> None:
    """Rule 5: imports between layer-6 modules only where listed."""
    layers = _layers()
    edges = {(m, i.target) for m, imps in graph.items() if layers[m] == 6 for i in imps
             if i.internal and layers.get(i.target) == 6 and i.target != m}
    assert edges <= EXECUTABLE_EDGES, sorted(edges - EXECUTABLE_EDGES)


def test_nodes_common_defines_nothing() -> None:
    """Rule 6: nodes/common.py only re-exports."""
    tree = ast.parse((PKG / "nodes" / "common.py").read_text())
    defined = [n.name for n in tree.body if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef)]
    assigned = [ast.unparse(n) for n in tree.body if isinstance(n, ast.Assign | ast.AnnAssign)
                and not ast.unparse(n).startswith("__all__")]
    assert defined == [] and assigned == []
