"""Every setting declared once (cdpr_monitor.settings): the library's settings dataclasses take
their defaults and range checks from the declaration, the tracker file's keys are read from it,
and params/tracker.yaml, the node parameters and docs/nodes.md agree with it.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import math
import textwrap
import typing
from pathlib import Path

import pytest
import yaml

from cdpr_monitor import params, settings, stream, tracker
from cdpr_monitor.params import ParamsError, TrackerParams, load_tracker
from cdpr_monitor.settings import CERTIFIER, STREAM, TRACKER, Setting, SettingError
from cdpr_monitor.stream import StreamSettings
from cdpr_monitor.tracker import TrackerSettings

REPO = Path(__file__).resolve().parents[2]
PARAMS = REPO / "params"
SRC = REPO / "src" / "cdpr_monitor" / "cdpr_monitor"

#: library dataclass -> (its group, the module constant its defaults must come from)
LIBRARY = {TrackerParams: (TRACKER, "TRACKER"), TrackerSettings: (TRACKER, "TRACKER"),
           StreamSettings: (STREAM, "STREAM")}


def _attribute(cls: type, name: str) -> str:
    return TRACKER[name].attribute if cls is TrackerSettings else name


def test_every_setting_has_one_declaration() -> None:
    """A library setting that is also a node parameter is the same Setting object (one
    declaration; two nodes may each have a parameter of one name, e.g. ``joints``), and no
    module keeps its own table of defaults."""
    library = {name: st for g in settings.LIBRARY_GROUPS for name, st in settings.GROUPS[g].items()}
    for group in settings.GROUPS.values():
        for name, st in group.items():
            assert st.name == name
            if name in library:
                assert library[name] is st, f"setting {name} declared twice ({group.name})"
    assert set(settings.LIBRARY_GROUPS) <= set(settings.GROUPS)
    for mod in (params, tracker, stream):
        assert not hasattr(mod, "TRACKER_DEFAULTS") and not hasattr(mod, "TRACKER_ACQUISITION_DEFAULTS")


@pytest.mark.parametrize("cls", list(LIBRARY), ids=lambda c: c.__name__)
def test_library_defaults_are_taken_from_the_declaration(cls: type) -> None:
    """Each declared field's default is written ``GROUP.default("name")`` in the class body (the
    source, not a copy of the value), has the declared value and the declared type."""
    group, const = LIBRARY[cls]
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    written: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and node.value is not None:
            written[node.target.id] = ast.unparse(node.value)
    hints = typing.get_type_hints(cls)
    defaults = {f.name: f.default for f in dataclasses.fields(cls)}
    for name, st in group.items():
        attr = _attribute(cls, name)
        assert written.get(attr) == f"{const}.default({name!r})", (cls.__name__, attr)
        assert defaults[attr] == st.default and type(defaults[attr]) is st.python_type, (attr, defaults[attr])
        assert hints[attr] is st.python_type, (attr, hints[attr])


def test_tracker_settings_hold_every_tracker_file_setting() -> None:
    """TrackerSettings.from_params maps every key of the tracker file (no getattr fallback)."""
    values = {"epsilon": 2e-9, "max_subdivision_depth": 7, "krawczyk_inflation": 3.0, "successor_probe": 1e-6,
              "max_certifications": 9, "near_taut_tolerance": 2e-8, "acquisition_limit": 5,
              "acquisition_search": "wide", "acquisition_yaw_step": 45.0, "acquisition_reach": 0.2,
              "acquisition_backoff": 3, "successor_reach": 0.03}
    assert set(values) == set(TRACKER)
    st = TrackerSettings.from_params(TrackerParams(**values), "reference")
    assert {name: getattr(st, TRACKER[name].attribute) for name in TRACKER} == values
    assert st.backend == "reference"


def test_tracker_yaml_and_an_empty_file_give_the_declared_defaults(tmp_path: Path) -> None:
    data = yaml.safe_load((PARAMS / "tracker.yaml").read_text())["tracker"]
    assert data == TRACKER.defaults()
    for text in ("tracker:\n", "tracker: {}\n"):
        f = tmp_path / "t.yaml"
        f.write_text(text)
        got = load_tracker(f)
        assert {n: getattr(got, n) for n in TRACKER} == TRACKER.defaults()
    assert TrackerSettings.from_params(load_tracker(PARAMS / "tracker.yaml")) == TrackerSettings()


@pytest.mark.parametrize(("key", "value", "message"), [
    ("epsilon", 0.0, "expected a positive number, got 0.0"),
    ("epsilon", "1e-9", "YAML reads this as a string"),
    ("max_subdivision_depth", 0, "expected an integer >= 1, got 0"),
    ("max_subdivision_depth", 2.0, "expected an integer, got float 2.0"),
    ("max_certifications", True, "expected an integer, got bool True"),
    ("krawczyk_inflation", 0.5, "expected a number >= 1, got 0.5"),
    ("successor_probe", -1.0, "expected a number >= 0, got -1.0"),
    ("acquisition_search", "far", "unsupported value 'far' (supported: local, wide)"),
    ("acquisition_yaw_step", 200.0, "expected an angle in (0, 180] deg, got 200.0"),
    ("successor_reach", math.inf, "expected a finite number"),
])
def test_a_bad_tracker_key_is_refused_naming_file_and_key(tmp_path: Path, key: str, value: object,
                                                          message: str) -> None:
    f = tmp_path / "t.yaml"
    f.write_text(yaml.safe_dump({"tracker": {key: value}}))
    with pytest.raises(ParamsError) as err:
        load_tracker(f)
    assert err.value.file == str(f) and err.value.key == f"tracker.{key}"
    assert message in err.value.reason
    assert str(err.value) == f"{f}: key 'tracker.{key}': {err.value.reason}"


@pytest.mark.parametrize(("cls", "attr", "value"), [
    (TrackerSettings, "max_depth", 0), (TrackerSettings, "near_taut", -1e-9), (TrackerSettings, "epsilon", math.nan),
    (TrackerSettings, "acquisition_search", "far"), (TrackerParams, "acquisition_yaw_step", 181.0),
    (StreamSettings, "length_tolerance", -1.0), (StreamSettings, "time_tolerance", 2.0),
])
def test_library_dataclasses_check_the_declared_ranges(cls: type, attr: str, value: object) -> None:
    with pytest.raises(SettingError) as err:
        cls(**{attr: value})
    assert err.value.name == attr
    assert err.value.value == value or (math.isnan(err.value.value) and math.isnan(value))  # type: ignore[arg-type]
    assert attr in str(err.value)


def test_declarations_are_complete() -> None:
    """Every setting states a description and, for numbers, a unit or none on purpose; each
    default passes its own check (Setting.__post_init__), and bounds fit the kind."""
    for group in settings.GROUPS.values():
        for st in group.values():
            assert st.description.strip(), st.name
            assert st.problem(st.default) == ""
    with pytest.raises(TypeError):
        Setting("x", "string", "a", "d", lower=0.0)
    with pytest.raises(SettingError):
        Setting("x", "int", 0, "d", lower=1)
    assert STREAM["time_tolerance"] is CERTIFIER["time_tolerance"]


def test_the_tracker_table_in_docs_is_the_declaration() -> None:
    """docs/nodes.md's tracker file table is generated from TRACKER (paramdoc writes it)."""
    text = (REPO / "docs" / "nodes.md").read_text()
    assert settings.markdown_table(TRACKER) in text
