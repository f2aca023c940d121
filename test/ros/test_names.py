"""Node names, namespaces, parameters as users give them, and the launch file (without launch).

Two robots side by side in two namespaces, a node renamed by a global ``-r __node:=x`` (what
``ros2 launch``'s ``name=`` and ``ros2 run ... -r __node:=x`` do), ``-p duration:=20`` and
``-p initial_configuration:=345678``, bringup's parameter routing, one-line errors with exit
code 2, and the launch file's arguments and Node actions checked against the installed layout.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import types
from pathlib import Path
from typing import Any

import pytest
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

from cdpr_monitor.certify import Status
from cdpr_monitor.nodes import common
from cdpr_monitor.nodes.certifier import PARAMETERS as CERTIFIER_PARAMETERS
from cdpr_monitor.nodes.certifier import Certifier
from cdpr_monitor.nodes.joint_input import PARAMETERS as JOINT_INPUT_PARAMETERS
from cdpr_monitor.nodes.recorder import PARAMETERS as RECORDER_PARAMETERS
from cdpr_monitor.nodes.recorder import Recorder
from cdpr_monitor.nodes.trajectory_checker import PARAMETERS as CHECKER_PARAMETERS
from cdpr_monitor.nodes.winch_sim import PARAMETERS as WINCH_PARAMETERS
from cdpr_monitor.nodes.winch_sim import WinchSim
from cdpr_msgs.msg import CableState
from helpers.ros import Suite
from helpers.waiting import wait_for

pytestmark = pytest.mark.ros


class Watcher(Node):
    """CableStates and diagnostics of two namespaces."""

    def __init__(self, namespaces: list[str], **kwargs: Any) -> None:
        super().__init__("test_watcher", **kwargs)
        self.states: dict[str, list[CableState]] = {ns: [] for ns in namespaces}
        self.diagnostics: list[DiagnosticArray] = []
        for ns in namespaces:
            self.create_subscription(CableState, f"/{ns}/{common.TOPIC_CABLE_STATE}", self.states[ns].append,
                                     common.stream_qos())
        self.create_subscription(DiagnosticArray, common.TOPIC_DIAGNOSTICS, self.diagnostics.append,
                                 common.stream_qos())


def test_two_robots_in_two_namespaces_one_clock(suite: Suite) -> None:
    watcher = suite.add(Watcher, namespaces=["r1", "r2"])
    sims = {}
    for ns, clock in (("r1", True), ("r2", False)):
        suite.add(Certifier, namespace=ns, parameter_overrides=[Parameter("diagnostics_period", value=0.2)])
        sims[ns] = suite.add(WinchSim, namespace=ns, parameter_overrides=[
            Parameter("duration", value=0.05), Parameter("publish_clock", value=clock),
            Parameter("wait_for_recorder", value=False)])
    suite.start()
    wait_for(lambda: all(s.all_acknowledged for s in sims.values()), 120.0, "both winches acknowledged")
    wait_for(lambda: all(len(v) >= 50 for v in watcher.states.values()), 60.0, "every CableState")
    for ns, states in watcher.states.items():
        assert [m.sequence for m in states] == list(range(50)), ns
        assert all(m.status == Status.FEASIBLE for m in states), ns
    assert watcher.count_publishers(common.TOPIC_CLOCK) == 1
    wait_for(lambda: len({s.name for d in watcher.diagnostics for s in d.status}) >= 2, 60.0, "both diagnostics")
    names = {s.name: s.hardware_id for d in watcher.diagnostics for s in d.status}
    assert names == {"/r1/certifier: certification": "cogiro@/r1", "/r2/certifier: certification": "cogiro@/r2"}


@pytest.mark.parametrize("node", [Certifier, Recorder], ids=["certifier", "recorder"])
def test_renamed_node_keeps_graph_names_unique(node: type[Node], tmp_path: Path) -> None:
    # a namespace of its own per case: the previous case's node, destroyed, may still be in
    # another participant's graph for a while (how soon DDS announces a departure is not ours)
    ns = f"/robot9_{node.__name__.lower()}"
    ctx = Context()
    rclpy.init(args=["x", "--ros-args", "-r", "__node:=monitor2", "-r", f"__ns:={ns}"], context=ctx)
    observer_ctx = Context()
    rclpy.init(context=observer_ctx)
    n = observer = None
    try:
        extra = [Parameter("output", value=str(tmp_path / "bag"))] if node is Recorder else []
        n = node(context=ctx, parameter_overrides=extra)
        assert n.get_fully_qualified_name() == f"{ns}/monitor2"
        observer = Node("test_observer", context=observer_ctx)
        # and its hidden inbox node (the subscriptions its worker or its timer takes from) follows
        # the remapped name
        want = {("monitor2", ns), ("_monitor2_inbox", ns)}
        wait_for(lambda: want <= set(observer.get_node_names_and_namespaces()), 60.0, "the nodes in the graph")
        names = [(a, b) for a, b in observer.get_node_names_and_namespaces() if b == ns]
        assert sorted(names) == sorted(want), names
        # the winch_state subscription follows the remapped namespace
        topic = f"{ns}/winch_state"
        wait_for(lambda: observer.count_subscribers(topic) >= 1, 60.0, topic)
    finally:
        for x in (n, observer):
            if x is not None:
                x.destroy_node()
        rclpy.try_shutdown(context=ctx)
        rclpy.try_shutdown(context=observer_ctx)


def test_integer_given_for_a_double_or_a_label(rclpy_context: Any) -> None:
    sim = WinchSim(context=rclpy_context, cli_args=["--ros-args", "-p", "duration:=20", "-p", "rate:=1"])
    cert = Certifier(context=rclpy_context, cli_args=["--ros-args", "-p", "initial_configuration:=345678",
                                                      "-p", "lag_warning:=2"])
    try:
        assert sim.get_parameter("duration").value == 20.0 and sim.total == 20000
        assert sim.params.rate == 1.0
        assert cert.get_parameter("initial_configuration").value == "345678"
        assert cert.tracker.taut == (2, 3, 4, 5, 6, 7)
        assert cert.params.lag_warning == 2.0
        # live: ros2 param set certifier lag_warning 3
        assert cert.set_parameters([Parameter("lag_warning", value=3)])[0].successful
        assert cert.get_parameter("lag_warning").value == 3.0 and cert.params.lag_warning == 3.0
        # the quoted form stays a string
        quoted = Certifier(context=rclpy_context, cli_args=["--ros-args", "-p", "initial_configuration:='235678'"])
        assert quoted.tracker.taut == (1, 2, 4, 5, 6, 7)
        quoted.destroy_node()
    finally:
        sim.destroy_node()
        cert.destroy_node()


def test_integer_in_a_parameter_file(rclpy_context: Any, tmp_path: Path) -> None:
    path = tmp_path / "certifier.yaml"
    path.write_text("/**/certifier:\n  ros__parameters:\n    initial_configuration: 235678\n    lag_warning: 3\n")
    cert = Certifier(context=rclpy_context, cli_args=["--ros-args", "--params-file", str(path)])
    try:
        assert cert.tracker.taut == (1, 2, 4, 5, 6, 7) and cert.params.lag_warning == 3.0
    finally:
        cert.destroy_node()


def _bomb(path: Path) -> Path:
    lines = ['a: &a ["x","x","x","x","x","x","x","x","x"]']
    for i in range(1, 9):
        prev, cur = chr(96 + i), chr(97 + i)
        lines.append(f"{cur}: &{cur} [" + ",".join([f"*{prev}"] * 9) + "]")
    lines.append("robot: *i")
    path.write_text("\n".join(lines) + "\n")
    return path


ERROR_CASES = [
    ("winch_sim", ["--ros-args", "-p", "duration:=-1"], "parameter 'duration'"),
    ("winch_sim", ["--ros-args", "-p", "rate:=fast"], "parameter 'rate': wrong type"),
    ("winch_sim", ["--ros-args", "-p", "max_in_flght:=3"], "unknown parameter(s) max_in_flght"),
    ("winch_sim", ["--ros-args", "--params-file", "/nonexistent/w.yaml"], "/nonexistent/w.yaml"),
    ("winch_sim", ["--ros-args", "-p", "case_file:=/nonexistent/case.yaml"], "/nonexistent/case.yaml"),
    ("certifier", ["--ros-args", "-p", "initial_configuration:=3456789"], "cable 9 does not exist"),
    ("certifier", ["--ros-args", "-p", "robot_file:=BOMB"], "once aliases are expanded"),
    ("recorder", ["-o", "/proc/no_such_dir/bag"], "parameter 'output': cannot create the bag folder"),
    ("recorder", ["--ros-args", "-p", "chunk_size:=1.5"], "parameter 'chunk_size': wrong type"),
    ("bringup", ["--ros-args", "-p", "no_such_parameter:=1"], "unknown parameter(s) no_such_parameter"),
    ("joint_input", ["--ros-args", "-p", "joints:=[a, b]"], "parameter 'joints': 2 joints, the robot cogiro has 8"),
    ("joint_input", ["--ros-args", "-p", "length_scale:=[1, 2, 3]"], "parameter 'length_scale': 3 values for 8"),
    ("joint_input", ["--ros-args", "-p", "time_constant_min:=0.006", "-p", "time_constant_max:=0.007"],
     "parameter 'time_constant_min/max'"),
    ("joint_input", ["--ros-args", "-p", "velocity_source:=guess"], "parameter 'velocity_source'"),
    ("trajectory_checker", ["--ros-args", "-p", "feedback_period:=0.0"], "parameter 'feedback_period'"),
    ("trajectory_checker", ["--ros-args", "-p", "backend:=gpu"], "parameter 'backend'"),
    ("trajectory_checker", ["--ros-args", "-p", "no_such:=1"], "unknown parameter(s) no_such"),
    ("winch_sim", ["--ros-args", "-p", "output:=standard", "-p", "max_in_flight:=1"],
     "max_in_flight >= 2 with output standard"),
]


@pytest.mark.parametrize(("exe", "args", "text"), ERROR_CASES, ids=[f"{e}-{a[-1]}" for e, a, _ in ERROR_CASES])
def test_bad_start_is_one_line_and_exit_code_2(exe: str, args: list[str], text: str, venv_dir: Path,
                                               tmp_path: Path) -> None:
    bomb = _bomb(tmp_path / "bomb.yaml")
    args = [a.replace("BOMB", str(bomb)) for a in args]
    out = subprocess.run([str(venv_dir / "bin" / "cdpr-run"), exe, *args], capture_output=True, text=True,
                         timeout=120, env=dict(os.environ))
    assert out.returncode == 2, out.stdout + out.stderr
    assert "Traceback" not in out.stderr + out.stdout
    ours = [line for line in out.stderr.splitlines() if line.startswith(f"{exe}: error:")]
    assert len(ours) == 1 and text in ours[0], out.stderr
    # nothing else but rcl's own log lines
    assert all(line.startswith(("[", f"{exe}: error:")) for line in out.stderr.splitlines()), out.stderr


def test_bringup_routes_parameters_to_the_nodes_that_declare_them(venv_dir: Path) -> None:
    out = subprocess.run([str(venv_dir / "bin" / "cdpr-run"), "bringup", "--no-record", "--no-table",
                          "--ros-args", "-p", "initial_configuration:=acquire", "-p", "duration:=0.05"],
                         capture_output=True, text=True, timeout=300, env=dict(os.environ))
    assert out.returncode == 0, out.stdout + out.stderr
    assert "50 segments published, 50 certified" in out.stdout, out.stdout
    assert "initial configuration to acquire" in out.stderr + out.stdout


# --------------------------------------------------------------------------- launch file

class _Recorded:
    """Stands in for a launch class: keeps its constructor's arguments."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.args = args
        self.kwargs = kwargs


class _ParameterValue(_Recorded):
    def __init__(self, value: Any, value_type: Any = None) -> None:
        super().__init__(value, value_type=value_type)
        self.value = value
        self.value_type = value_type


def _stub_launch(monkeypatch: pytest.MonkeyPatch, share: Path) -> None:
    """launch, launch_ros and ament_index_python's look-up replaced by recorders (launch_ros is
    not installable here)."""
    mods = {
        "launch": {"LaunchDescription": type("LaunchDescription", (_Recorded,), {})},
        "launch.actions": {"DeclareLaunchArgument": type("DeclareLaunchArgument", (_Recorded,), {}),
                           "Shutdown": type("Shutdown", (_Recorded,), {})},
        "launch.conditions": {"IfCondition": type("IfCondition", (_Recorded,), {}),
                              "UnlessCondition": type("UnlessCondition", (_Recorded,), {})},
        "launch.substitutions": {"LaunchConfiguration": type("LaunchConfiguration", (_Recorded,), {}),
                                 "EqualsSubstitution": type("EqualsSubstitution", (_Recorded,), {})},
        "launch_ros": {},
        "launch_ros.actions": {"Node": type("Node", (_Recorded,), {})},
        "launch_ros.parameter_descriptions": {"ParameterValue": _ParameterValue},
    }
    for name, attrs in mods.items():
        mod = types.ModuleType(name)
        for k, v in attrs.items():
            setattr(mod, k, v)
        monkeypatch.setitem(sys.modules, name, mod)
    import ament_index_python.packages as packages

    monkeypatch.setattr(packages, "get_package_share_directory", lambda pkg: str(share))


def test_launch_file_arguments_and_nodes(install_dir: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    share = install_dir / "cdpr_monitor" / "share" / "cdpr_monitor"
    path = share / "launch" / "cdpr_monitor.launch.py"
    ast.parse(path.read_text())
    _stub_launch(monkeypatch, share)
    scope: dict[str, Any] = {"__name__": "cdpr_monitor_launch", "__file__": str(path)}
    exec(compile(path.read_text(), str(path), "exec"), scope)
    desc = scope["generate_launch_description"]()
    actions = desc.args[0]
    declared = {a.args[0]: a.kwargs["default_value"] for a in actions if type(a).__name__ == "DeclareLaunchArgument"}
    for name in ("namespace", "rate", "max_in_flight", "wait_for_certifiers", "start_delay", "publish_clock",
                 "record", "duration"):
        assert name in declared, name
    nodes = [a for a in actions if type(a).__name__ == "Node"]
    tables = {"certifier": CERTIFIER_PARAMETERS, "recorder": RECORDER_PARAMETERS, "winch_sim": WINCH_PARAMETERS,
              "joint_input": JOINT_INPUT_PARAMETERS, "trajectory_checker": CHECKER_PARAMETERS}
    assert sorted(n.kwargs["executable"] for n in nodes) == sorted(tables)
    for n in nodes:
        exe = n.kwargs["executable"]
        assert n.kwargs["package"] == "cdpr_monitor"
        assert os.access(install_dir / "cdpr_monitor" / "lib" / "cdpr_monitor" / exe, os.X_OK), exe
        assert n.kwargs["namespace"].args == ("namespace",)
        files = [p for p in n.kwargs["parameters"] if isinstance(p, str)]
        assert files and all(Path(f).is_file() for f in files), files
        for entry in n.kwargs["parameters"]:
            if isinstance(entry, dict):
                for key, value in entry.items():
                    assert key in tables[exe] or key == "use_sim_time", (exe, key)
                    launch_arg = value.value if isinstance(value, _ParameterValue) else value
                    assert launch_arg.args[0] in declared, (exe, key)
                    # string parameters keep their text (launch_ros reads other values as YAML)
                    if key in tables[exe] and isinstance(tables[exe][key][0], str):
                        assert isinstance(value, _ParameterValue) and value.value_type is str, (exe, key)
    # winch_sim waits for the recorder exactly when it is launched
    sim = next(n for n in nodes if n.kwargs["executable"] == "winch_sim")
    rec = next(n for n in nodes if n.kwargs["executable"] == "recorder")
    sim_params = next(p for p in sim.kwargs["parameters"] if isinstance(p, dict) and "wait_for_recorder" in p)
    assert sim_params["wait_for_recorder"].args == rec.kwargs["condition"].args[0].args == ("record",)
    # joint_input runs exactly when winch_sim publishes the standard topics
    joint = next(n for n in nodes if n.kwargs["executable"] == "joint_input")
    equals = joint.kwargs["condition"].args[0]
    assert type(equals).__name__ == "EqualsSubstitution" and equals.args[1] == "standard"
    assert equals.args[0].args == sim_params["output"].value.args == ("output",)


def test_launch_ends_with_the_run(install_dir: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The launch returns by itself when the run is over: winch_sim exits at the end of its run
    (exit_when_done, by default and in its shipped parameter file) and its exit is a Shutdown of
    the launch, unless keep_alive (false by default); nothing else ends the launch."""
    share = install_dir / "cdpr_monitor" / "share" / "cdpr_monitor"
    path = share / "launch" / "cdpr_monitor.launch.py"
    _stub_launch(monkeypatch, share)
    scope: dict[str, Any] = {"__name__": "cdpr_monitor_launch", "__file__": str(path)}
    exec(compile(path.read_text(), str(path), "exec"), scope)
    actions = scope["generate_launch_description"]().args[0]
    declared = {a.args[0]: a.kwargs["default_value"] for a in actions if type(a).__name__ == "DeclareLaunchArgument"}
    assert declared["keep_alive"] == "false"
    nodes = {a.kwargs["executable"]: a for a in actions if type(a).__name__ == "Node"}
    (shutdown,) = nodes["winch_sim"].kwargs["on_exit"]
    assert type(shutdown).__name__ == "Shutdown" and shutdown.kwargs["reason"]
    unless = shutdown.kwargs["condition"]
    assert type(unless).__name__ == "UnlessCondition" and unless.args[0].args == ("keep_alive",)
    assert all("on_exit" not in n.kwargs for exe, n in nodes.items() if exe != "winch_sim")
    files = [f for f in nodes["winch_sim"].kwargs["parameters"] if isinstance(f, str)]
    given: dict[str, Any] = {}
    for f in files:
        given.update(yaml.safe_load(Path(f).read_text())["/**/winch_sim"]["ros__parameters"])
    for entry in nodes["winch_sim"].kwargs["parameters"]:
        if isinstance(entry, dict):
            given.update(entry)
    assert given.get("exit_when_done", WINCH_PARAMETERS["exit_when_done"][0]) is True


def test_parameter_tables_in_docs_are_the_declared_ones(repo_root: Path) -> None:
    """docs/nodes.md holds the tables generated from the declarations (paramdoc --check)."""
    from cdpr_monitor.nodes import paramdoc

    assert paramdoc.main(["--check", str(repo_root / "docs" / "nodes.md")]) == 0
    text = (repo_root / "docs" / "nodes.md").read_text()
    for table in paramdoc.TABLES.values():
        for name, (_, d) in table.items():
            assert f"| `{name}` |" in text and d.description, name


def test_parameter_helper_types_and_ranges() -> None:
    from rcl_interfaces.msg import ParameterType

    assert common.parameter(True, "b")[1].type == ParameterType.PARAMETER_BOOL
    _, d = common.parameter(3, "n", lo=1, hi=9, live=True)
    assert d.type == ParameterType.PARAMETER_INTEGER and not d.read_only
    assert (d.integer_range[0].from_value, d.integer_range[0].to_value) == (1, 9)
    _, d = common.parameter(0.5, "x, s", lo=0.0, hi=1.0)
    assert d.type == ParameterType.PARAMETER_DOUBLE and d.read_only and d.floating_point_range[0].to_value == 1.0
    assert common.parameter(["a"], "t")[1].type == ParameterType.PARAMETER_STRING_ARRAY
    assert common.parameter([], "t")[1].type == ParameterType.PARAMETER_STRING_ARRAY
    assert common.parameter([0.5], "x, m")[1].type == ParameterType.PARAMETER_DOUBLE_ARRAY
    ints = common.coerce_parameter(Parameter("x", Parameter.Type.INTEGER_ARRAY, [1, 2]),
                                   ParameterType.PARAMETER_DOUBLE_ARRAY)
    assert ints.type_ == Parameter.Type.DOUBLE_ARRAY and ints.value == [1.0, 2.0]
    with pytest.raises(TypeError, match="both lo and hi"):
        common.parameter(1.0, "x", lo=0.0)
    with pytest.raises(TypeError, match="int or float"):
        common.parameter("s", "x", lo=0, hi=1)
    with pytest.raises(TypeError, match="no parameter type"):
        common.parameter(None, "x")
