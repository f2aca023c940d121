"""Numbers in messages (issue 19 item 7): the outward-rounded neighbour of 0 (``-5e-324``) and
``-0.0`` print as 0 in reasons, logs and the track output, a GAP interval is ordered; the
certified floats themselves are unchanged."""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from cdpr_monitor.interval import format_time
from cdpr_monitor.nodes import common
from cdpr_monitor.report import configuration_table

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(("t", "text"), [(-5e-324, "0"), (5e-324, "0"), (-0.0, "0"), (0.0, "0"),
                                         (-2.2e-308, "0"), (0.0934045019774, "0.0934045019774"),
                                         (-1e-300, "-1e-300"), (12.5, "12.5"), (math.inf, "inf")])
def test_format_time(t: float, text: str) -> None:
    assert format_time(t) == text


def test_table_of_a_change_at_zero() -> None:
    table = configuration_table("145678", [(-5e-324, "345678"), (0.0934045019, "235678")])
    assert "-0.0000000" not in table and "0.0000000" in table and "0.0934045" in table


@pytest.mark.parametrize(("t_end", "want"), [(0.004, 0.005), (math.nan, 0.005), (0.006, 0.006)])
def test_gap_interval_is_ordered(t_end: float, want: float) -> None:
    """A GAP for a segment of negative (or NaN) duration: [t_start, t_start], not backwards."""
    msg = common.gap_state_msg(5, 0.005, t_end, "segment_duration -0.001 s")
    assert (msg.t_start, msg.t_end) == (0.005, want)


def test_track_output_of_a_change_at_zero(tmp_path: Path, venv_dir: Path) -> None:
    """The paper's circle declared with 145678 (cable 3 slack at t = 0): whatever the tracker
    makes of it, no ``e-324`` or ``-0.0000000`` in the text or the reasons of the JSON."""
    params = tmp_path / "params"
    shutil.copytree(REPO / "params", params)
    traj = params / "trajectory_circle.yaml"
    text = traj.read_text()
    assert "configuration: [3, 4, 5, 6, 7, 8]" in text
    traj.write_text(text.replace("configuration: [3, 4, 5, 6, 7, 8]", "configuration: [1, 4, 5, 6, 7, 8]"))
    exe = str(venv_dir / "bin" / "cdpr-monitor")
    args = ["track", "--duration", "0.02", "--params", str(params / "paper_case.yaml")]
    out = subprocess.run([exe, *args], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    js = subprocess.run([exe, *args, "--json"], capture_output=True, text=True, timeout=300)
    assert js.returncode == 0, js.stderr
    reasons = json.dumps([v for k, v in _walk(json.loads(js.stdout)) if k in ("reason", "message")])
    # (an outward-rounded enclosure may print -0.000000000001: that is a number, not a leak)
    for bad in (r"e-32\d", r"-0\.0+(?!\d)", r"-0 s", r"\[-0,"):
        assert not re.search(bad, out.stdout + out.stderr), (bad, out.stdout)
        assert not re.search(bad, reasons), (bad, reasons[:2000])


def _walk(x: object, key: str = "") -> list[tuple[str, object]]:
    if isinstance(x, dict):
        return [kv for k, v in x.items() for kv in _walk(v, k)]
    if isinstance(x, list):
        return [kv for v in x for kv in _walk(v, key)]
    return [(key, x)]
