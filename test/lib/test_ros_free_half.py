"""The ROS-free half of the tests (test/lib) needs no ROS build: none of its files, nor the
shared helpers and oracles it uses, imports rclpy, a message package or ``cdpr_monitor.nodes``
(function-level imports included), asks for a ROS fixture or starts a node; and it collects,
with one file of it run, in an interpreter where every ROS import fails and ``cdpr_monitor``
and ``cdpr_tools`` come from the source tree (``PYTHONPATH=src/cdpr_monitor:tools``), not from
the colcon install. (scripts/test.sh runs the whole half that way first: ``CDPR_TEST_NO_ROS=1``.)"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

from helpers.no_ros import ROS_HELPERS, is_ros_module

TEST = Path(__file__).resolve().parents[1]
REPO = TEST.parent
ROS_FIXTURES = {"install_dir", "rclpy_context", "suite"}


def _ros_free_files() -> list[Path]:
    helpers = [p for p in sorted((TEST / "helpers").glob("*.py")) if f"helpers.{p.stem}" not in ROS_HELPERS]
    return [TEST / "conftest.py", *sorted((TEST / "lib").glob("*.py")), *helpers,
            *sorted((TEST / "oracles").glob("*.py"))]


def _imported(tree: ast.AST) -> set[str]:
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names}
    return out


def test_no_file_of_the_half_imports_ros_or_asks_for_it() -> None:
    files = _ros_free_files()
    assert len(files) > 30
    for path in files:
        text = path.read_text()
        tree = ast.parse(text, str(path))
        ros = sorted(m for m in _imported(tree) if is_ros_module(m))
        assert not ros, f"{path.relative_to(REPO)} imports {ros}: it belongs in test/ros"
        args = {a.arg for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) for a in n.args.args}
        assert not args & ROS_FIXTURES, f"{path.relative_to(REPO)} uses the fixtures {args & ROS_FIXTURES}"
        if path != Path(__file__).resolve():  # (this file names them)
            assert "cdpr-run" not in text and "mark.ros" not in text, f"{path.relative_to(REPO)} starts nodes"


def test_the_half_runs_without_the_ros_build(tmp_path: Path) -> None:
    drop = {"PYTHONPATH", "AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH", "COLCON_PREFIX_PATH", "LD_LIBRARY_PATH"}
    env = {k: v for k, v in os.environ.items() if k not in drop}
    env.update(PYTHONPATH=f"{REPO / 'src' / 'cdpr_monitor'}{os.pathsep}{REPO / 'tools'}", CDPR_TEST_NO_ROS="1")
    probe = ("import importlib, cdpr_monitor, cdpr_tools; print(cdpr_monitor.__file__, cdpr_tools.__file__)\n"
             "try:\n    importlib.import_module('rclpy')\n"
             "except ModuleNotFoundError as e:\n    print('refused', e.name)\n")
    guard = "from helpers.no_ros import refuse_ros; refuse_ros()\n"
    out = subprocess.run([sys.executable, "-c", guard + probe], cwd=TEST, env=env, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    package, tools = out.stdout.split("\n")[0].split()
    assert Path(package).resolve().is_relative_to(REPO / "src"), package
    assert Path(tools).resolve().is_relative_to(REPO / "tools"), tools
    assert "refused rclpy" in out.stdout, out.stdout
    # every file of the half collects, and one runs, with that interpreter
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--rootdir", str(REPO), "-c",
           str(REPO / "pyproject.toml")]
    collected = subprocess.run([*cmd, "--collect-only", "test/lib"], cwd=REPO, env=env, capture_output=True,
                               text=True, timeout=600)
    assert collected.returncode == 0, collected.stdout[-4000:] + collected.stderr[-2000:]
    assert " tests collected" in collected.stdout or " test collected" in collected.stdout, collected.stdout[-2000:]
    ran = subprocess.run([*cmd, "test/lib/test_forecast_warning.py", "-k", "shift or withdrawal"], cwd=REPO,
                         env=env, capture_output=True, text=True, timeout=600)
    assert ran.returncode == 0 and " passed" in ran.stdout, ran.stdout[-4000:] + ran.stderr[-2000:]
