"""The winch model's float formula is written once (issue 22, item 5): winch.state_at.

Its compiled version (numba) and its plain Python version (``state_at.py_func``) are one
function and must give the same bits; WinchSegment.length_at / velocity_at, the controller's
next segment and the stream's continuity check use it; the compiled kernel's own copy of rho(s)
(fastcert._length_at, kept beside the kernel for numba's cache) gives the same bits too.
"""

from __future__ import annotations

import math

import numpy as np

from cdpr_monitor import fastcert, runner, winch
from cdpr_monitor.params import load_case
from cdpr_monitor.stream import StreamMonitor
from cdpr_monitor.winch import WinchSegment, state_at


def _random_packed(rng: np.random.Generator, m: int) -> np.ndarray:
    rho0 = rng.uniform(0.05, 30.0, m)
    v0 = rng.uniform(-3.0, 3.0, m) * 10.0 ** rng.integers(-12, 1, m)
    vc = rng.uniform(-3.0, 3.0, m) * 10.0 ** rng.integers(-12, 1, m)
    t_a = float(rng.uniform(1e-4, 0.5)) * 10.0 ** float(rng.integers(-2, 2))
    packed = np.concatenate([rho0, v0, vc, [t_a]])
    packed.setflags(write=False)
    return packed


def _times(rng: np.random.Generator, t_a: float) -> list[float]:
    return [0.0, 5e-324, 1e-300, 1e-3, float(rng.uniform(0.0, 1e-2)), float(rng.uniform(0.0, 10.0 * t_a)),
            float(rng.uniform(0.0, 800.0 * t_a))]


def _bits(a: np.ndarray) -> list[str]:
    return [float(v).hex() for v in a]


def test_compiled_and_python_versions_agree_bit_for_bit() -> None:
    assert state_at.compiled() is not state_at.py_func  # numba is installed: the compiled one is used
    rng = np.random.default_rng(20261224)
    for _ in range(300):
        m = int(rng.integers(1, 13))
        packed = _random_packed(rng, m)
        for s in _times(rng, float(packed[3 * m])):
            a = np.empty(3 * m + 1)
            b = np.empty(3 * m + 1)
            state_at(packed, m, s, a)
            state_at.py_func(packed, m, s, b)
            assert _bits(a) == _bits(b), (m, s)


def test_length_and_velocity_at_are_the_formula_of_the_paper() -> None:
    """WinchSegment.length_at / velocity_at: rho0 + V0 s + (Vc - V0) psi(s) and
    Vc + (V0 - Vc) exp(-s / t_a), written here with numpy as the formulas read."""
    rng = np.random.default_rng(7)
    for _ in range(200):
        m = int(rng.integers(1, 13))
        p = _random_packed(rng, m)
        seg = WinchSegment(0, 0.0, 1e-3, float(p[3 * m]), p[:m], p[m:2 * m], p[2 * m:3 * m])
        t_a = seg.time_constant
        for s in _times(rng, t_a):
            u = s / t_a
            psi = t_a * (u - (-math.expm1(-u)))
            rho = seg.length + seg.velocity * s + (seg.commanded - seg.velocity) * psi
            vel = seg.commanded + (seg.velocity - seg.commanded) * math.exp(-s / t_a)
            assert _bits(seg.length_at(s)) == _bits(rho)
            assert _bits(seg.velocity_at(s)) == _bits(vel)
            st = seg.state_at(s)
            assert _bits(st[2 * m:]) == _bits(np.concatenate([seg.commanded, [t_a]]))


def test_the_kernels_copy_of_rho_agrees() -> None:
    """fastcert._length_at (the kernel's rho at the mid time, kept in fastcert.py because numba's
    cache does not follow a callee in another file) gives state_at's bits."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        m = int(rng.integers(1, 13))
        p = _random_packed(rng, m)
        for s in _times(rng, float(p[3 * m])):
            out = np.empty(3 * m + 1)
            state_at(p, m, s, out)
            k = fastcert._length_at(p[:m], p[m:2 * m], p[2 * m:3 * m], float(p[3 * m]), s)
            assert _bits(k) == _bits(out[:m])


def test_controller_segments_continue_with_the_formula() -> None:
    """Each segment of the controller starts where state_at puts the previous one at its end."""
    ctl = runner.build(load_case()).controller
    m = ctl.model.n_cables
    prev = ctl.next_segment()
    for _ in range(25):
        seg = ctl.next_segment()
        end = prev.state_at(prev.duration)
        assert _bits(seg.packed[:2 * m]) == _bits(end[:2 * m])
        prev = seg


def test_stream_accepts_the_formulas_continuation_and_refuses_a_step() -> None:
    rng = np.random.default_rng(11)
    m = 8
    p = _random_packed(rng, m)
    p = np.concatenate([np.abs(p[:m]) + 1.0, p[m:3 * m] * 1e-3, [0.005]])
    prev = WinchSegment(0, 0.0, 1e-3, 0.005, p[:m], p[m:2 * m], p[2 * m:3 * m])
    end = prev.state_at(prev.duration)
    nxt = WinchSegment(1, prev.end, 1e-3, 0.005, end[:m], end[m:2 * m], p[2 * m:3 * m])
    mon = StreamMonitor(m)
    assert mon.discontinuity(prev, nxt) == ""
    bad_len = end[:m].copy()
    bad_len[3] += 1e-6
    bad = WinchSegment(1, prev.end, 1e-3, 0.005, bad_len, end[m:2 * m], p[2 * m:3 * m])
    assert "length of cable 4" in mon.discontinuity(prev, bad)


def test_state_at_does_not_read_the_bounds() -> None:
    """A bounded segment's packed array continues with its bounds: the model is the exact part's."""
    rng = np.random.default_rng(5)
    m = 6
    p = _random_packed(rng, m)
    exact = WinchSegment(0, 0.0, 1e-3, float(p[3 * m]), p[:m], p[m:2 * m], p[2 * m:3 * m])
    bounded = exact.with_bounds(1e-6, 1e-5, 0.05)
    assert bounded.packed.size > 3 * m + 1
    assert _bits(bounded.state_at(7e-4)) == _bits(exact.state_at(7e-4))
    assert winch.state_at is state_at
