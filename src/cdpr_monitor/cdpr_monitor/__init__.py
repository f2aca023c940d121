"""cdpr_monitor: certify which cables of a cable-driven parallel robot are taut.

The ROS-free library, after J.-P. Merlet's "Checking the cable configuration of cable-driven
parallel robots on a trajectory". The public API, by concern (each module documents its own):

* cases and robots: :func:`load_case` (:mod:`cdpr_monitor.params`), :class:`Model`
  (immutable geometry and constants) and :class:`Data` (its reusable workspace);
* the winch model: :class:`WinchSegment` (one inner-loop segment, exact data);
* certification: :func:`certify_configuration` (one configuration over one time interval,
  :class:`Verdict`), :class:`Tracker` (segment by segment: :class:`SegmentReport`,
  :class:`ConfigurationChange`), :class:`Status` and :class:`Failure` codes;
* running a case: :func:`build` and :func:`run_case` (:mod:`cdpr_monitor.runner`);
* labels: :func:`configuration_label` (one-based cable numbers, e.g. "345678").

Times in s, lengths in m, tensions in N, world frame z up (REP 103); cable indices are
zero-based in the library and one-based in labels and messages.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .certify import certify_configuration
    from .model import Model
    from .params import configuration_label, load_case
    from .runner import build, run_case
    from .tracker import Tracker
    from .verdict import ConfigurationChange, Failure, SegmentReport, Status, Verdict
    from .winch import WinchSegment
    from .workspace import Data

# imported on first use (PEP 562): ``import cdpr_monitor.fastcert`` loads the kernel alone
_EXPORTS = {
    "certify_configuration": "certify", "Model": "model", "configuration_label": "params",
    "load_case": "params", "build": "runner", "run_case": "runner", "Tracker": "tracker",
    "ConfigurationChange": "verdict", "Failure": "verdict", "SegmentReport": "verdict", "Status": "verdict",
    "Verdict": "verdict", "WinchSegment": "winch", "Data": "workspace",
}


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'cdpr_monitor' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_EXPORTS])


__version__ = "0.1.0"

__all__ = [
    "ConfigurationChange",
    "Data",
    "Failure",
    "Model",
    "SegmentReport",
    "Status",
    "Tracker",
    "Verdict",
    "WinchSegment",
    "__version__",
    "build",
    "certify_configuration",
    "configuration_label",
    "load_case",
    "run_case",
]
