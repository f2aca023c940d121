"""The colcon install has the layout that ros2 run / ros2 launch / ament_index expect,
and .venv/bin/cdpr-monitor works without sourcing anything."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

EXECUTABLES = ["cdpr-monitor", "winch_sim", "certifier", "recorder", "joint_input", "bringup", "analyze",
               "trajectory_checker"]
MESSAGES = ["WinchState", "CableState", "ConfigurationChange", "SlackAlarm"]


@pytest.mark.parametrize("exe", EXECUTABLES)
def test_executables(install_dir, exe):
    path = install_dir / "cdpr_monitor" / "lib" / "cdpr_monitor" / exe
    assert path.is_file(), path
    assert os.access(path, os.X_OK), path


def test_ament_index_and_package_xml(install_dir):
    share = install_dir / "cdpr_monitor" / "share"
    assert (share / "ament_index" / "resource_index" / "packages" / "cdpr_monitor").is_file()
    root = ET.parse(share / "cdpr_monitor" / "package.xml").getroot()
    assert root.findtext("name") == "cdpr_monitor"
    assert root.find("export/build_type").text == "ament_python"
    deps = {e.text for e in root.findall("exec_depend")}
    assert {"rclpy", "std_msgs", "geometry_msgs", "sensor_msgs", "diagnostic_msgs",
            "visualization_msgs", "rosgraph_msgs", "cdpr_msgs"} <= deps
    # every ROS package the launch file imports (launch, launch_ros, ament_index_python)
    launch_file = share / "cdpr_monitor" / "launch" / "cdpr_monitor.launch.py"
    tree = ast.parse(launch_file.read_text())
    imported = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    imported |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    imported -= set(sys.stdlib_module_names)
    assert {"launch", "launch_ros", "ament_index_python"} <= imported <= deps, (imported, deps)
    msgs_share = install_dir / "cdpr_msgs" / "share"
    assert (msgs_share / "ament_index" / "resource_index" / "packages" / "cdpr_msgs").is_file()
    assert (msgs_share / "ament_index" / "resource_index" / "rosidl_interfaces"
            / "cdpr_msgs").is_file()


@pytest.mark.parametrize("name", MESSAGES)
def test_msg_files(install_dir, name):
    assert (install_dir / "cdpr_msgs" / "share" / "cdpr_msgs" / "msg" / f"{name}.msg").is_file()


def test_typesupport_libraries(install_dir):
    msgs = install_dir / "cdpr_msgs"
    pkg = msgs / "lib" / "python3.11" / "site-packages" / "cdpr_msgs"
    for ts in ("rosidl_typesupport_c", "rosidl_typesupport_fastrtps_c",
               "rosidl_typesupport_introspection_c"):
        found = sorted(pkg.glob(f"cdpr_msgs_s__{ts}*.so"))
        assert found, f"python typesupport {ts} missing in {pkg}"
    for lib in ("rosidl_generator_c", "rosidl_generator_py", "rosidl_typesupport_c",
                "rosidl_typesupport_fastrtps_c", "rosidl_typesupport_introspection_c"):
        assert (msgs / "lib" / f"libcdpr_msgs__{lib}.so").is_file(), lib


def test_setup_bash(install_dir):
    assert (install_dir / "setup.bash").is_file()
    assert (install_dir / "local_setup.bash").is_file()


def _clean_env() -> dict[str, str]:
    """The environment of a fresh shell: none of the ROS / venv variables set."""
    drop = {"PYTHONPATH", "AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH", "COLCON_PREFIX_PATH",
            "LD_LIBRARY_PATH", "VIRTUAL_ENV", "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    env = {k: v for k, v in os.environ.items() if k not in drop}
    env["PATH"] = "/usr/local/bin:/usr/bin:/bin"
    return env


def test_cdpr_monitor_help_from_anywhere(venv_dir, tmp_path):
    exe = venv_dir / "bin" / "cdpr-monitor"
    result = subprocess.run([str(exe), "--help"], cwd=tmp_path, env=_clean_env(),
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "cdpr-monitor" in result.stdout


@pytest.mark.parametrize("script", ["install/setup.bash", ".venv/bin/cdpr-env"])
def test_installed_msgs_import_after_sourcing(repo_root, tmp_path, script):
    """Sourcing install/setup.bash (or .venv/bin/cdpr-env) in a fresh shell is enough:
    `python` is then the venv's, and cdpr_msgs, rclpy and cdpr_monitor import."""
    code = ("from cdpr_msgs.msg import WinchState, CableState, ConfigurationChange, "
            "SlackAlarm; import rclpy; import cdpr_monitor; print(cdpr_monitor.__file__)")
    shell = f'. "{repo_root / script}" && python -c "{code}"'
    result = subprocess.run(["bash", "-c", shell], cwd=tmp_path, env=_clean_env(),
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    # symlink install: the library is the source tree itself, edits need no re-install
    path = os.path.realpath(result.stdout.strip().splitlines()[-1])
    assert path == str(repo_root / "src" / "cdpr_monitor" / "cdpr_monitor" / "__init__.py")


def test_cdpr_python_runs_scripts_without_sourcing(repo_root, venv_dir, tmp_path):
    """.venv/bin/cdpr-python (what the docs run scripts/ and python -m cdpr_tools.* with) sees the
    install from a shell that sourced nothing, from any directory; .venv/bin/python alone does not."""
    code = ("import sys; from cdpr_msgs.msg import WinchState; import rclpy, cdpr_monitor, cdpr_tools; "
            "print(sys.argv[1:], cdpr_monitor.__file__)")
    result = subprocess.run([str(venv_dir / "bin" / "cdpr-python"), "-c", code, "a b", "c"], cwd=tmp_path,
                            env=_clean_env(), capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "['a b', 'c']" in result.stdout  # arguments passed through as given
    bare = subprocess.run([str(venv_dir / "bin" / "python"), "-c", "import cdpr_monitor"], cwd=tmp_path,
                          env=_clean_env(), capture_output=True, text=True, timeout=120)
    assert bare.returncode != 0  # (why the docs say cdpr-python)
    usage = subprocess.run([str(venv_dir / "bin" / "cdpr-python"), str(repo_root / "scripts" / "bench_forecast.py"),
                            "--help"], cwd=tmp_path, env=_clean_env(), capture_output=True, text=True, timeout=120)
    assert usage.returncode == 0, usage.stderr
    assert "--repeat" in usage.stdout
