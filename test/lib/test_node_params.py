"""The nodes' typed parameters (cdpr_monitor.node_params), generated from the one declaration of
each setting (cdpr_monitor.settings.NODES) as generate_parameter_library generates a ``Params``
struct: current, one typed attribute per declared parameter with the declared default, values
checked when built; the nodes read their parameters only through them; the shipped parameter
files give the declared defaults; the tracker's settings outside a tracker file are declared too.
ROS-free (the nodes' sources are parsed, not imported).
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import textwrap
import typing
from pathlib import Path

import pytest
import yaml

from cdpr_monitor import node_params, settingsgen
from cdpr_monitor.settings import (
    CASE_FILES,
    GROUPS,
    NODES,
    RECORDER,
    TRACKER_INTERNAL,
    TRAJECTORY_CHECKER,
    NodeParams,
    SettingError,
)
from cdpr_monitor.tracker import TrackerSettings

REPO = Path(__file__).resolve().parents[2]
NODES_DIR = REPO / "src" / "cdpr_monitor" / "cdpr_monitor" / "nodes"
_TYPES: dict[str, object] = {"bool": bool, "int": int, "double": float, "string": str,
                             "string[]": tuple[str, ...], "double[]": tuple[float, ...]}


def _class(node: str) -> type[NodeParams]:
    cls = getattr(node_params, settingsgen.class_name(node))
    assert issubclass(cls, NodeParams)
    return cls  # type: ignore[no-any-return]


def test_the_generated_module_is_current() -> None:
    """node_params.py is what settingsgen writes from the declarations (else: run
    ``python -m cdpr_monitor.settingsgen --write``)."""
    assert settingsgen.TARGET.read_text() == settingsgen.source()
    assert settingsgen.main(["--check"]) == 0
    assert sorted(node_params.__all__) == sorted(settingsgen.class_name(n) for n in NODES)


@pytest.mark.parametrize("node", list(NODES))
def test_one_typed_attribute_per_declared_parameter(node: str) -> None:
    """The attributes are the node's declared parameters, in order, of the declared type, with
    the declared default (tuples for the arrays); the object is frozen."""
    cls = _class(node)
    group = NODES[node]
    assert cls.SETTINGS is group
    fields = dataclasses.fields(cls)  # type: ignore[arg-type]
    assert [f.name for f in fields] == list(group)
    hints = typing.get_type_hints(cls)
    p = cls()
    for f in fields:
        st = group[f.name]
        assert hints[f.name] == _TYPES[st.kind], (node, f.name)
        assert getattr(p, f.name) == st.default, (node, f.name)
        assert type(getattr(p, f.name)) is st.python_type, (node, f.name)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.case_file = "x"  # type: ignore[attr-defined]


def test_node_groups_hold_the_case_files_then_the_node_settings() -> None:
    """Each node's parameters are case_file, the part files it reads, then its own group's
    settings: the same Setting objects (one declaration)."""
    for node, group in NODES.items():
        own = GROUPS[node]
        files = [n for n in group if n not in own]
        assert files == list(group)[: len(files)] and all(group[n] is CASE_FILES[n] for n in files), node
        assert all(group[n] is own[n] for n in own), node
    assert TRAJECTORY_CHECKER["backend"] is TRACKER_INTERNAL["backend"]


def test_values_are_checked_and_carry_their_fields() -> None:
    """A value its declaration refuses raises SettingError naming group, parameter, value and
    reason; a choice outside one_of too (rclpy checks ranges, not choices)."""
    cls = _class("winch_sim")
    with pytest.raises(SettingError) as err:
        cls(output="stdout")  # type: ignore[call-arg]
    assert (err.value.group, err.value.name, err.value.value) == ("winch_sim", "output", "stdout")
    assert err.value.reason == "unsupported value 'stdout' (supported: winch_state, standard)"
    with pytest.raises(SettingError) as err:
        _class("certifier")(markers_every=0)  # type: ignore[call-arg]
    assert (err.value.name, err.value.value) == ("markers_every", 0)
    with pytest.raises(SettingError):
        _class("recorder")(compression="gzip")  # type: ignore[call-arg]
    with pytest.raises(SettingError):
        _class("trajectory_checker")(backend="gpu")  # type: ignore[call-arg]


def test_from_values_and_a_live_update_give_new_checked_objects() -> None:
    """Parameter values as rclpy gives them (lists, an int for a double) become typed
    attributes; ``replaced`` (a live update) returns a new object, the old one unchanged."""
    sim = _class("winch_sim").from_values({"joints": ["a", "b"], "length_scale": [1, 2], "rate": 2,
                                           "not_declared": 1})
    assert sim.joints == ("a", "b") and sim.length_scale == (1.0, 2.0)  # type: ignore[attr-defined]
    assert type(sim.length_scale[0]) is float and type(sim.rate) is float  # type: ignore[attr-defined]
    cert = _class("certifier")()
    later = cert.replaced({"lag_warning": 3, "markers_every": 5})
    assert (later.lag_warning, later.markers_every) == (3.0, 5)  # type: ignore[attr-defined]
    assert cert.lag_warning == 1.0  # type: ignore[attr-defined]
    with pytest.raises(SettingError):
        cert.replaced({"pose_every": 0})
    assert list(cert.values()) == list(NODES["certifier"])


@pytest.mark.parametrize("node", list(NODES))
def test_shipped_parameter_file_gives_the_declared_defaults(node: str) -> None:
    """params/nodes/<node>.yaml sets every declared parameter to its default (ROS-free twin of
    test/ros/test_run_end.py's check against the node's table)."""
    shipped = yaml.safe_load((REPO / "params" / "nodes" / f"{node}.yaml").read_text())
    values = shipped[f"/**/{node}"]["ros__parameters"]
    assert sorted(values) == sorted(NODES[node]), node
    for name, value in values.items():
        want = NODES[node].default(name)
        got = tuple(value) if isinstance(value, list) else value
        assert got == want and type(got) is type(want), (node, name, value, want)


def _calls(path: Path) -> list[tuple[int, str]]:
    """(line, name) of every call of a function or method named in the source."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
            out.append((node.lineno, name))
    return out


def test_nodes_read_parameters_only_through_their_typed_object() -> None:
    """No node module declares, gets or tables parameters by hand (get_parameter,
    declare_parameter(s), parameter(...) entries): nodes/parameters.py does, from the
    declarations, into the node's typed object (read_parameters)."""
    banned = {"get_parameter", "get_parameters", "declare_parameter", "declare_parameters", "parameter",
              "case_file_parameters"}
    found = []
    for path in sorted(NODES_DIR.glob("*.py")):
        if path.name in ("parameters.py", "common.py"):
            continue
        found += [f"{path.name}:{line} {name}" for line, name in _calls(path) if name in banned]
    assert found == []
    for node in NODES:
        text = (NODES_DIR / f"{node}.py").read_text()
        assert f"read_parameters(self, {settingsgen.class_name(node)}" in text, node


def test_tracker_settings_outside_a_tracker_file_are_declared() -> None:
    """method, successor_window, successor_radius and backend: TrackerSettings takes their
    defaults from TRACKER_INTERNAL (written so in its body) and checks them."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(TrackerSettings)))
    written = {n.target.id: ast.unparse(n.value) for n in ast.walk(tree)
               if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name) and n.value is not None}
    defaults = {f.name: f.default for f in dataclasses.fields(TrackerSettings)}
    for name, st in TRACKER_INTERNAL.items():
        assert written[name] == f"TRACKER_INTERNAL.default({name!r})"
        assert defaults[name] == st.default
    with pytest.raises(SettingError) as err:
        TrackerSettings(method="lu")
    assert err.value.name == "method"
    with pytest.raises(SettingError):
        TrackerSettings(successor_window=-1.0)


def test_the_recorder_topics_default_is_the_suite_s_topics() -> None:
    """The recorder's declared topic list is every suite topic (nodes/topics.py, parsed: the
    node checks the same at import)."""
    tree = ast.parse((NODES_DIR / "topics.py").read_text())
    consts = {t.id: n.value.value for n in tree.body if isinstance(n, ast.Assign)
              for t in n.targets if isinstance(t, ast.Name) and isinstance(n.value, ast.Constant)}
    (suite,) = [n.value for n in tree.body if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)
                and n.target.id == "SUITE_TOPICS"]
    assert isinstance(suite, ast.Dict)
    names = tuple(consts[k.id] if isinstance(k, ast.Name) else k.value for k in suite.keys)  # type: ignore[union-attr]
    assert RECORDER.default("topics") == names


def test_the_launch_file_s_defaults_are_the_declared_ones() -> None:
    """Each launch argument that sets a node parameter of the same name has that parameter's
    declared default (the launch file is parsed, not run: it lists its arguments as text, read
    as YAML by launch_ros); 'bag' is the recorder's output."""
    path = REPO / "src" / "cdpr_monitor" / "launch" / "cdpr_monitor.launch.py"
    tree = ast.parse(path.read_text())
    (table,) = [n.value for n in tree.body if isinstance(n, ast.Assign)
                and any(isinstance(t, ast.Name) and t.id == "ARGUMENTS" for t in n.targets)]
    arguments = ast.literal_eval(table)
    owners = {"initial_configuration": "certifier", "bag": "recorder"}
    checked = []
    for name, (default, _) in arguments.items():
        node = owners.get(name, "winch_sim")
        param = "output" if name == "bag" else name
        if param not in NODES[node]:
            continue
        want = NODES[node].default(param)
        got = default if isinstance(want, str) else yaml.safe_load(default)
        assert got == want and type(got) is type(want), (name, default, want)
        checked.append(name)
    assert {"duration", "rate", "max_in_flight", "start_delay", "output", "trajectory_source"} <= set(checked)
