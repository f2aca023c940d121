"""ROS parameters of the nodes: one table per node of declared parameters (type, default,
range, description) made from :mod:`cdpr_monitor.settings`, their declaration, coercion and the
refusal of unknown ones, and the node's typed parameters read once (:func:`read_parameters`
into a class of :mod:`cdpr_monitor.node_params`) and replaced on a live change (:func:`updated`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any, TypeVar

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterUninitializedException,
)
from rclpy.parameter import Parameter

from ..settings import CASE_FILES, NodeParams, Setting, SettingError, SettingGroup, typed

_NOT_OURS = ("use_sim_time", "start_type_description_service")


class ParameterError(ValueError):
    """A node parameter (or a file it names) that cannot be used; the message names it.

    Where one parameter's value is refused: ``parameter`` (its name), ``value`` and ``reason``
    ('' / None otherwise)."""

    def __init__(self, message: str, *, parameter: str = "", value: object = None, reason: str = "") -> None:
        super().__init__(message)
        self.parameter = parameter
        self.value = value
        self.reason = reason


_TYPE_NAMES = {
    ParameterType.PARAMETER_BOOL: "a boolean",
    ParameterType.PARAMETER_INTEGER: "an integer",
    ParameterType.PARAMETER_DOUBLE: "a number (double)",
    ParameterType.PARAMETER_STRING: "a string",
    ParameterType.PARAMETER_STRING_ARRAY: "a list of strings",
    ParameterType.PARAMETER_DOUBLE_ARRAY: "a list of numbers (doubles)",
}


#: ParameterType -> the setting kind of :mod:`cdpr_monitor.settings`
_KIND_OF_TYPE = {
    ParameterType.PARAMETER_BOOL: "bool",
    ParameterType.PARAMETER_INTEGER: "int",
    ParameterType.PARAMETER_DOUBLE: "double",
    ParameterType.PARAMETER_STRING: "string",
    ParameterType.PARAMETER_STRING_ARRAY: "string[]",
    ParameterType.PARAMETER_DOUBLE_ARRAY: "double[]",
}


#: a node's parameter table: name -> (default, descriptor), declared by :func:`declare_parameters`
ParameterTable = dict[str, tuple[object, ParameterDescriptor]]


def parameter(
    default: object,
    description: str,
    *,
    lo: float | None = None,
    hi: float | None = None,
    live: bool = False,
    constraints: str = "",
) -> tuple[object, ParameterDescriptor]:
    """One entry of a node's parameter table: ``(default, descriptor)``.

    The type follows the default (bool, int, float, str, list of str, non-empty list of float);
    ``lo``/``hi`` give the inclusive range of an int or float parameter (both or neither); ``live`` parameters may be
    changed while the node runs (``ros2 param set``), the others are read-only.  The
    description is what ``ros2 param describe`` shows: state the unit."""
    if isinstance(default, bool):
        kind = ParameterType.PARAMETER_BOOL
    elif isinstance(default, int):
        kind = ParameterType.PARAMETER_INTEGER
    elif isinstance(default, float):
        kind = ParameterType.PARAMETER_DOUBLE
    elif isinstance(default, str):
        kind = ParameterType.PARAMETER_STRING
    elif isinstance(default, list) and all(isinstance(x, str) for x in default):
        kind = ParameterType.PARAMETER_STRING_ARRAY
    elif isinstance(default, list) and all(isinstance(x, float) for x in default):
        kind = ParameterType.PARAMETER_DOUBLE_ARRAY
    else:
        raise TypeError(f"parameter default {default!r}: no parameter type for {type(default).__name__}")
    d = ParameterDescriptor(type=kind, description=description, read_only=not live,
                            additional_constraints=constraints)
    if (lo is None) != (hi is None):
        raise TypeError(f"parameter {description!r}: give both lo and hi, or neither")
    if lo is not None and hi is not None:
        if kind == ParameterType.PARAMETER_INTEGER:
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        elif kind == ParameterType.PARAMETER_DOUBLE:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
        else:
            raise TypeError(f"parameter {description!r}: a range needs an int or float default")
    return default, d


def parameter_of(setting: Setting) -> tuple[object, ParameterDescriptor]:
    """The parameter table entry of a declared setting (:mod:`cdpr_monitor.settings`): its
    type, default, description, inclusive range (``FloatingPointRange`` / ``IntegerRange``),
    read-only or live, and its ``one_of`` values as the descriptor's additional constraints.
    Raises TypeError for a range a ROS descriptor cannot state (open or one-sided)."""
    if setting.lower_open or (setting.lower is None) != (setting.upper is None):
        raise TypeError(f"setting {setting.name}: range {setting.range_text()} is no ROS parameter range")
    default = list(setting.default) if setting.kind.endswith("[]") else setting.default
    constraints = setting.constraints or (f"one of {', '.join(setting.one_of)}" if setting.one_of else "")
    entry = parameter(default, setting.description, lo=setting.lower, hi=setting.upper,
                      live=not setting.read_only, constraints=constraints)
    if _KIND_OF_TYPE[int(entry[1].type)] != setting.kind:
        raise TypeError(f"setting {setting.name}: a {setting.kind} setting with a default of another type")
    return entry


def parameters_of(group: SettingGroup) -> ParameterTable:
    """The parameter table of a group of declared settings (:func:`parameter_of` each), in
    its order."""
    return {name: parameter_of(s) for name, s in group.items()}


def case_file_parameters(*files: str) -> ParameterTable:
    """The case file and the part files (``robot``, ``controller``, ``trajectory``,
    ``tracker``) a node reads, as entries of its parameter table: read-only paths, '' = the
    case's own (:func:`load_case`), declared in :data:`cdpr_monitor.settings.CASE_FILES`."""
    return {name: parameter_of(CASE_FILES[name]) for name in ("case_file", *(f"{f}_file" for f in files))}


P = TypeVar("P", bound=NodeParams)


def read_parameters(node: Any, cls: type[P], shared: Iterable[str] = ()) -> P:
    """Declare the parameters of ``cls`` (a generated class of :mod:`cdpr_monitor.node_params`)
    on ``node`` (:func:`declare_parameters`) and read them, once, into an object of it: one
    typed attribute per parameter, every value checked against its declaration (the ranges by
    rclpy, the choices and types here); a refused value raises :class:`ParameterError` with its
    fields (``parameter``, ``value``, ``reason``).  A later set request is checked against the
    same declarations before rclpy applies it (refused with the reason), so that
    :func:`updated` never meets a refused value."""
    params = _checked(lambda: cls.from_values(declare_parameters(node, parameters_of(cls.SETTINGS), shared)))

    def check(changed: list[Parameter]) -> SetParametersResult:
        for q in changed:
            if q.name in cls.SETTINGS:
                st = cls.SETTINGS[q.name]
                why = st.problem(typed(st, q.value))
                if why:
                    return SetParametersResult(successful=False, reason=f"parameter '{q.name}': {why}")
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(check)
    return params


def updated(params: P, changed: Iterable[Parameter]) -> P:
    """``params`` with the parameters ``changed`` (a set request, after rclpy accepted it) set: a
    node's post-set callback keeps the new object (as generate_parameter_library's
    ``ParamListener`` hands out a new ``Params``)."""
    return _checked(lambda: params.replaced({q.name: q.value for q in changed}))


def _checked(make: Callable[[], P]) -> P:
    try:
        return make()
    except SettingError as err:
        raise ParameterError(f"parameter '{err.name}': {err.reason}", parameter=err.name, value=err.value,
                             reason=err.reason) from None


def _range_text(d: ParameterDescriptor) -> str:
    if d.integer_range:
        r = d.integer_range[0]
        return f"[{r.from_value}, {r.to_value}]"
    if d.floating_point_range:
        r = d.floating_point_range[0]
        return f"[{r.from_value:g}, {r.to_value:g}]"
    return ""


def parameter_table(table: ParameterTable) -> str:
    """The Markdown table of a node's parameters (docs/nodes.md is checked against it by
    ``test/ros/test_names.py``): name, type and range, default, live or read-only, description."""
    out = ["| name | type | default | changes | description |", "| --- | --- | --- | --- | --- |"]
    for name, (default, d) in table.items():
        kind = " ".join(x for x in (_KIND_OF_TYPE.get(int(d.type), "?"), _range_text(d)) if x)
        if isinstance(default, bool):
            shown = "true" if default else "false"
        elif isinstance(default, list) and default and isinstance(default[0], float):
            shown = "`[" + ", ".join(f"{x:g}" for x in default) + "]`"
        elif isinstance(default, list):
            shown = ", ".join(f"`{x}`" for x in default) or "`[]`"
        elif isinstance(default, str):
            shown = f"`'{default}'`"
        else:
            shown = f"`{default:g}`" if isinstance(default, float) else f"`{default}`"
        desc = d.description + (f" ({d.additional_constraints})" if d.additional_constraints else "")
        out.append(f"| `{name}` | {kind} | {shown} | {'read-only' if d.read_only else 'live'} | "
                   f"{desc.replace('|', '/')} |")
    return "\n".join(out)


def coerce_parameter(param: Parameter, kind: int) -> Parameter:
    """``param`` as the declared type ``kind`` where that loses nothing: an integer for a double
    (``-p duration:=20``), an integer for a string (``-p initial_configuration:=345678``,
    which the ROS argument parser reads as an integer) and a list of integers for a list of
    doubles (``-p length_scale:=[1]``).  Anything else is returned as is (the declaration then
    refuses it with a type error)."""
    if (param.type_ == Parameter.Type.INTEGER_ARRAY and kind == ParameterType.PARAMETER_DOUBLE_ARRAY
            and all(abs(v) <= 2**53 for v in param.value)):
        return Parameter(param.name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in param.value])
    if param.type_ == Parameter.Type.INTEGER:
        if kind == ParameterType.PARAMETER_DOUBLE and abs(param.value) <= 2**53:
            return Parameter(param.name, Parameter.Type.DOUBLE, float(param.value))
        if kind == ParameterType.PARAMETER_STRING:
            return Parameter(param.name, Parameter.Type.STRING, str(param.value))
    return param


def declare_parameters(
    node: Any, table: ParameterTable, shared: Iterable[str] = ()
) -> dict[str, Any]:
    """Declare every parameter of ``table`` (name -> (default, descriptor)) on ``node`` and return
    their values.

    Overrides (``-p``, parameter files) of an integer for a double or a string are converted
    (:func:`coerce_parameter`), at start and on later set requests.  A refused value raises
    :class:`ParameterError` naming the parameter and why; so does a parameter given to the node
    that it does not declare (rclpy would drop it silently), unless it is in ``shared`` (names
    that another node of the same process declares, see ``bringup``)."""
    overrides = getattr(node, "_parameter_overrides", {})
    kinds = {name: int(d.type) for name, (_, d) in table.items()}
    for name, (default, descriptor) in table.items():
        given = overrides.get(name)
        if given is not None:
            overrides[name] = coerce_parameter(given, kinds[name])
        try:
            if isinstance(default, list) and not default:
                # rclpy infers a byte array from [] (then refuses a list of strings): declare the
                # type instead; without an override it stays unset and reads as the default
                node.declare_parameter(name, Parameter.Type(kinds[name]), descriptor)
            else:
                node.declare_parameter(name, default, descriptor)
        except InvalidParameterTypeException:
            value = overrides[name].value if name in overrides else default
            reason = (f"wrong type: {value!r} is not {_TYPE_NAMES.get(kinds[name], 'of its type')}"
                      + (f" (quote a text: -p \"{name}:='...'\")" if kinds[name] == ParameterType.PARAMETER_STRING
                         else ""))
            raise ParameterError(f"parameter '{name}': {reason}", parameter=name, value=value, reason=reason) from None
        except InvalidParameterValueException:
            # the descriptor refused it: its range (the only constraint rclpy checks here)
            value = overrides[name].value if name in overrides else default
            reason = f"{value!r} out of range {_range_text(descriptor) or '(descriptor)'}"
            raise ParameterError(f"parameter '{name}': {reason}", parameter=name, value=value, reason=reason) from None
    reject_unknown_parameters(node, shared)

    def coerce_all(changed: list[Parameter]) -> list[Parameter]:
        return [coerce_parameter(q, kinds[q.name]) if q.name in kinds else q for q in changed]

    node.add_pre_set_parameters_callback(coerce_all)

    def current(name: str) -> Any:
        try:
            return node.get_parameter(name).value
        except ParameterUninitializedException:  # an empty-list default not overridden
            return table[name][0]

    return {name: current(name) for name in table}


def reject_unknown_parameters(node: Any, shared: Iterable[str] = ()) -> None:
    """Raise :class:`ParameterError` naming every parameter given to ``node`` (parameter file,
    ``-p``, overrides) that it does not declare and that is not in ``shared``: rclpy silently
    drops them, so a misspelt key would otherwise be ignored."""
    known = set(shared)
    unknown = sorted(
        name
        for name in getattr(node, "_parameter_overrides", {})
        if not node.has_parameter(name) and name not in _NOT_OURS and name not in known
        and not name.startswith("qos_overrides.")
    )
    if unknown:
        raise ParameterError(f"unknown parameter(s) {', '.join(unknown)} (misspelt?)")


