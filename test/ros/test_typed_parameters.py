"""A node's parameters read once into its generated typed object (nodes.parameters.read_parameters):
the attributes typed from the values given, a choice outside the declaration refused at start with
its fields, a live change replacing the object (updated) and a refused one leaving it unchanged.
"""

from __future__ import annotations

from typing import Any

import pytest
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

from cdpr_monitor.node_params import CertifierParams, RecorderParams, WinchSimParams
from cdpr_monitor.nodes.parameters import ParameterError, read_parameters, updated

pytestmark = pytest.mark.ros


@pytest.fixture
def context() -> Any:
    ctx = Context()
    rclpy.init(context=ctx, args=[])
    yield ctx
    rclpy.shutdown(context=ctx)


def _node(context: Context, name: str, *overrides: Parameter) -> Node:
    return Node(name, context=context, use_global_arguments=False, parameter_overrides=list(overrides))


def test_values_given_become_typed_attributes(context: Context) -> None:
    node = _node(context, "typed_probe", Parameter("duration", Parameter.Type.INTEGER, 3),
                 Parameter("length_scale", Parameter.Type.INTEGER_ARRAY, [1, 2]),
                 Parameter("joints", Parameter.Type.STRING_ARRAY, ["a", "b"]))
    p = read_parameters(node, WinchSimParams)
    assert isinstance(p, WinchSimParams)
    assert p.duration == 3.0 and type(p.duration) is float
    assert p.length_scale == (1.0, 2.0) and p.joints == ("a", "b")
    assert p.rate == WinchSimParams.SETTINGS.default("rate")
    node.destroy_node()


def test_a_choice_outside_the_declaration_is_refused_with_its_fields(context: Context) -> None:
    node = _node(context, "typed_probe_bad", Parameter("compression", Parameter.Type.STRING, "gzip"))
    with pytest.raises(ParameterError) as err:
        read_parameters(node, RecorderParams)
    assert (err.value.parameter, err.value.value) == ("compression", "gzip")
    assert err.value.reason == "unsupported value 'gzip' (supported: zstd, lz4, none)"
    assert str(err.value) == f"parameter 'compression': {err.value.reason}"
    node.destroy_node()


def test_a_live_change_replaces_the_object(context: Context) -> None:
    node = _node(context, "typed_probe_live")
    first = read_parameters(node, CertifierParams)
    seen: list[CertifierParams] = []
    node.add_post_set_parameters_callback(lambda changed: seen.append(updated(first, changed)))
    (r,) = node.set_parameters([Parameter("lag_warning", Parameter.Type.INTEGER, 4)])
    assert r.successful
    assert seen[-1].lag_warning == 4.0 and type(seen[-1].lag_warning) is float
    assert first.lag_warning == CertifierParams().lag_warning  # the old object is unchanged (frozen)
    (r,) = node.set_parameters([Parameter("markers_every", Parameter.Type.INTEGER, 0)])
    assert not r.successful and len(seen) == 1
    node.destroy_node()
