"""The reference backend (``certify_configuration(..., backend="reference")``) imports and
certifies in an interpreter where numba cannot be imported (a meta-path finder refuses it):
numba is the compiled backend's dependency only, and asking for that backend there is a
clear :class:`~cdpr_monitor.certify.BackendError`, not an ImportError from deep inside."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

_REFUSE_NUMBA = """
import importlib.abc, sys

class RefuseNumba(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("numba", "llvmlite"):
            raise ModuleNotFoundError(f"No module named {name!r} (refused by the test)", name=name)

sys.meta_path.insert(0, RefuseNumba())
"""

_CERTIFY = """
import numpy as np
from cdpr_monitor import certify, params
from cdpr_monitor.certify import BackendError, Data, Status, certify_configuration
from cdpr_monitor.controller import WinchController
from cdpr_monitor.kinematics import inverse_kinematics, unknowns_from_pose
from cdpr_monitor.model import Model
from cdpr_monitor.trajectory import trajectory_from_params

case = params.load_case(PAPER)
model = Model.from_params(case.robot)
traj = trajectory_from_params(case.trajectory, case.robot)
p, rot = traj.pose(0.0)
rho0 = inverse_kinematics(model, p, rot) + np.asarray(case.initial_state.extra_length)
ctl = WinchController(model, case.controller, traj, rho0, case.initial_state.actuator_velocity)
seg = next(iter(ctl.segments(0.001)))
data = Data(model)
taut = tuple(case.initial_state.configuration)
v = certify_configuration(model, data, taut, seg, 0.0, seg.duration, unknowns_from_pose(model, p, rot),
                          backend="reference")
print("status", v.status.name, len(v.z))
five = taut[:2] + taut[3:]
v5 = certify_configuration(model, data, five, seg, 0.0, seg.duration, v.z, backend="reference")
print("five", len(v5.z))
try:
    certify_configuration(model, data, taut, seg, 0.0, seg.duration, v.z, backend="compiled")
except BackendError as err:
    print("compiled:", err)
print("loaded", sorted(m for m in sys.modules if m.split(".")[0] in ("numba", "llvmlite")
                       or m == "cdpr_monitor.fastcert"))
"""


def _run(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600, cwd=REPO)


def test_the_reference_backend_certifies_without_numba() -> None:
    code = _REFUSE_NUMBA + f"PAPER = {str(REPO / 'params' / 'paper_case.yaml')!r}\n" + textwrap.dedent(_CERTIFY)
    out = _run(code)
    assert out.returncode == 0, out.stdout + out.stderr
    lines = out.stdout.splitlines()
    assert "status FEASIBLE 12" in lines, out.stdout
    assert "five 17" in lines, out.stdout  # the combined system of II-E, reference too
    compiled = [line for line in lines if line.startswith("compiled:")]
    assert compiled and "numba" in compiled[0] and "reference" in compiled[0], out.stdout
    assert "loaded []" in lines, out.stdout


def test_the_finder_does_refuse_numba() -> None:
    """The guard above is real: with it, importing the compiled kernel fails."""
    out = _run(_REFUSE_NUMBA + "import cdpr_monitor.fastcert\n")
    assert out.returncode != 0 and "refused by the test" in out.stderr, out.stdout + out.stderr
