"""The nodes' ROS parameters made from the one declaration of each setting (cdpr_monitor.settings):
type, default, description, range and read-only as declared, and a refused value reported with
its fields (parameter, value, reason) instead of rclpy's text.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import rclpy
from rcl_interfaces.msg import ParameterType
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

from cdpr_monitor.acquisition import SEARCHES
from cdpr_monitor.certify import BACKENDS
from cdpr_monitor.joint_input import VELOCITY_SOURCES
from cdpr_monitor.nodes import paramdoc
from cdpr_monitor.nodes.certifier import PARAMETERS as CERTIFIER_PARAMETERS
from cdpr_monitor.nodes.joint_input import PARAMETERS as JOINT_INPUT_PARAMETERS
from cdpr_monitor.nodes.parameters import ParameterError, declare_parameters, parameter_of, parameters_of
from cdpr_monitor.nodes.trajectory_checker import PARAMETERS as CHECKER_PARAMETERS
from cdpr_monitor.nodes.winch_sim import PARAMETERS as WINCH_SIM_PARAMETERS
from cdpr_monitor.settings import CERTIFIER, JOINT_INPUT, TRACKER, TRAJECTORY_CHECKER, WINCH_SIM, Setting

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[2]
_TYPES = {"bool": ParameterType.PARAMETER_BOOL, "int": ParameterType.PARAMETER_INTEGER,
          "double": ParameterType.PARAMETER_DOUBLE, "string": ParameterType.PARAMETER_STRING,
          "string[]": ParameterType.PARAMETER_STRING_ARRAY, "double[]": ParameterType.PARAMETER_DOUBLE_ARRAY}


def _check_entry(st: Setting, entry: tuple[object, object]) -> None:
    default, d = entry
    want = list(st.default) if st.kind.endswith("[]") else st.default
    assert default == want and (type(default) is list if st.kind.endswith("[]") else type(default) is st.python_type)
    assert d.type == _TYPES[st.kind] and d.description == st.description  # type: ignore[attr-defined]
    assert d.read_only == st.read_only  # type: ignore[attr-defined]
    if st.lower is None:
        assert not d.floating_point_range and not d.integer_range  # type: ignore[attr-defined]
    elif st.kind == "int":
        r = d.integer_range[0]  # type: ignore[attr-defined]
        assert (r.from_value, r.to_value) == (st.lower, st.upper)
    else:
        r = d.floating_point_range[0]  # type: ignore[attr-defined]
        assert (r.from_value, r.to_value) == (st.lower, st.upper)


NODES = {"certifier": (CERTIFIER_PARAMETERS, CERTIFIER), "winch_sim": (WINCH_SIM_PARAMETERS, WINCH_SIM),
         "joint_input": (JOINT_INPUT_PARAMETERS, JOINT_INPUT),
         "trajectory_checker": (CHECKER_PARAMETERS, TRAJECTORY_CHECKER)}


@pytest.mark.parametrize("node", list(NODES))
def test_node_parameters_are_the_declared_settings(node: str) -> None:
    """Every setting of the node's group is a parameter of the node with the declared type,
    default, description, range and read-only flag; the other entries are its case files."""
    table, group = NODES[node]
    for name, st in group.items():
        _check_entry(st, table[name])
    assert set(table) - set(group) <= {"case_file", "robot_file", "controller_file", "trajectory_file",
                                       "tracker_file"}
    assert list(table)[: len(table) - len(group)] == [n for n in table if n.endswith("_file")]


def test_declared_choices_are_the_library_s() -> None:
    """A string parameter's declared values are those the library accepts."""
    assert TRAJECTORY_CHECKER["backend"].one_of == BACKENDS
    assert JOINT_INPUT["velocity_source"].one_of == VELOCITY_SOURCES
    assert TRACKER["acquisition_search"].one_of == SEARCHES


def test_docs_tables_are_generated_from_the_declarations() -> None:
    assert paramdoc.main(["--check", str(REPO / "docs" / "nodes.md")]) == 0
    assert "settings:tracker" in paramdoc._tables()


def test_an_open_range_is_no_parameter_range() -> None:
    with pytest.raises(TypeError, match="epsilon"):
        parameter_of(TRACKER["epsilon"])


def test_declared_ranges_hold_on_a_node_and_a_refusal_carries_its_fields() -> None:
    context = Context()
    rclpy.init(context=context, args=["--ros-args", "-p", "markers_every:=0", "-p", "stall_timeout:=5"])
    try:
        node = Node("settings_probe", context=context)
        with pytest.raises(ParameterError) as err:
            declare_parameters(node, parameters_of(CERTIFIER))
        assert (err.value.parameter, err.value.value) == ("markers_every", 0)
        assert err.value.reason == "0 out of range [1, 1000000]"
        assert str(err.value) == "parameter 'markers_every': 0 out of range [1, 1000000]"
        node.destroy_node()
        ok = Node("settings_probe_ok", context=context, use_global_arguments=False,
                  parameter_overrides=[Parameter("stall_timeout", Parameter.Type.INTEGER, 5)])
        got = declare_parameters(ok, parameters_of(CERTIFIER))
        assert got["stall_timeout"] == 5.0 and got["max_queue"] == CERTIFIER.default("max_queue")
        d = ok.describe_parameter("max_queue")
        assert (d.integer_range[0].from_value, d.integer_range[0].to_value) == (1, 100_000_000)
        ok.destroy_node()
    finally:
        rclpy.shutdown(context=context)
