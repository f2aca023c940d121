"""The compiled box summary (pose_summary._summary_floats, what BoxSummarizer.summary runs where
numba is installed) gives the same floats as the Python summary (summary_py): mid pose,
rotation, quaternion, certified position half-widths and half-widths, bit for bit, on the
paper case's boxes, the 5-cable case's (boxes longer than 12) and random boxes around random
rotations, with radii from 1e-15 to 1e-1 m; boxes far from a rotation fall back to the SVD."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from cdpr_monitor import params, pose_summary, runner
from cdpr_monitor.interval import Interval
from cdpr_monitor.kinematics import unknowns_from_pose

pytest.importorskip("numba")


def _same(a: pose_summary.BoxSummary, b: pose_summary.BoxSummary) -> bool:
    return (a.mid == b.mid and a.position_half_width == b.position_half_width
            and a.half_width.tobytes() == b.half_width.tobytes())


def _rotation(rng: random.Random) -> np.ndarray:
    q = np.array([rng.gauss(0.0, 1.0) for _ in range(4)])
    x, y, z, w = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


@pytest.mark.parametrize("case", ["params/paper_case.yaml", "params/case_paper_high_gain.yaml"])
def test_compiled_summary_is_the_python_one_on_tracked_boxes(repo_root, case: str) -> None:
    setup = runner.build(params.load_case(repo_root / case))
    summarizer = pose_summary.BoxSummarizer(setup.model)
    compiled, out = pose_summary._compiled.function(), np.empty(pose_summary._OUT)
    n = 0
    for seg in setup.controller.segments(0.3 if "high_gain" not in case else 2.0):
        rep = setup.tracker.process(seg)
        if rep.verdict is None or rep.verdict.box is None:
            continue
        box = rep.verdict.box
        assert _same(summarizer.summary(box), summarizer.summary_py(box)), rep.sequence
        n += compiled(box.lo, box.hi, summarizer._c, out)  # the compiled path, not its fallback
    assert n > 200


def test_compiled_summary_is_the_python_one_on_random_boxes() -> None:
    model = runner.build(params.load_case()).model
    summarizer = pose_summary.BoxSummarizer(model)
    rng = random.Random(11)
    for _ in range(2000):
        p = np.array([rng.uniform(-5.0, 5.0) for _ in range(3)])
        x = unknowns_from_pose(model, p, _rotation(rng))
        rad = np.array([10.0 ** rng.uniform(-15.0, -1.0) for _ in range(12)])
        lo = x - rad * np.array([rng.random() for _ in range(12)])
        hi = x + rad * np.array([rng.random() for _ in range(12)])
        extra = rng.randrange(0, 3)  # a 5-cable verdict's multipliers after the 12 unknowns
        box = Interval(np.concatenate([lo, np.zeros(extra)]), np.concatenate([hi, np.ones(extra)]))
        assert _same(summarizer.summary(box), summarizer.summary_py(box))


def test_far_from_a_rotation_the_compiled_summary_falls_back_to_the_svd() -> None:
    model = runner.build(params.load_case()).model
    summarizer = pose_summary.BoxSummarizer(model)
    x = unknowns_from_pose(model, np.zeros(3), np.eye(3))
    x[3:6] = x[0:3]  # two reference points at one place: not a rotation
    box = Interval(x - 1e-9, x + 1e-9)
    got, want = summarizer.summary(box), summarizer.summary_py(box)
    assert _same(got, want)
    out = np.empty(pose_summary._OUT)
    assert not pose_summary._summary_floats(box.lo, box.hi, summarizer._c, out)
    assert all(math.isfinite(v) for v in got.mid.quaternion)
