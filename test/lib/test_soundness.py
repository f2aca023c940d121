"""Soundness of the certificates on the paper's case (CoGiRo, 1 m circle, CC 345678).

A cached run of the first RUN_DURATION s of simulated time (keep=True) is checked against
references that share no code with cdpr_monitor (test/oracles):

(a) at random times inside FEASIBLE verdicts' ``[s_lo, s_hi]`` the 50-digit mpmath
    solution of the verdict's configuration (lengths from the 50-digit winch formula)
    lies inside ``verdict.box`` (reference points B1..B4), its tensions inside
    ``verdict.tensions`` and its slack margins inside ``verdict.margins``;
(b) the float quasi-static solvers (energy minimisation with unilateral constraints,
    enumeration of the 6-cable subsets) find the verdict's taut set;
(c) every certified event's ``[t_lower, t_upper]`` contains the 50-digit event time of
    its 'before' configuration, and the 'after' configuration is physically feasible at
    ``t_upper``;
(d) certifying the 'before' configuration directly on intervals that contain the
    event time never gives FEASIBLE; FEASIBLE verdicts on short intervals next to it
    pass the checks of (a).

The mp solver is warm-started from the previous mp solution along the run (never from the
certifier's pose), starting at the paper's initial pose (1, 0, 2), R = I.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import mpmath
import numpy as np
import pytest
from mpmath import mp

from cdpr_monitor import certify, runner
from cdpr_monitor.certify import Data, Status, Verdict, certify_configuration
from cdpr_monitor.params import configuration_label, load_case
from cdpr_monitor.statics import solve_tensions
from cdpr_monitor.tracker import Cause, TrackerSettings, initial_tracker
from cdpr_monitor.winch import WinchSegment
from helpers import soundness
from helpers.soundness import DPS, Walker, check_verdicts, mp_event, mpf, sample_segments, seg_dict
from oracles.mp_reference import (
    load_robot_yaml,
    mp_event_time,
    mp_translated_lengths,
)

PARAMS = Path(__file__).resolve().parents[2] / "params"
RUN_DURATION = 0.2
N_SEGMENTS = 40
COUNTS: dict[str, int] = {}


def count(key: str, n: int = 1) -> None:
    COUNTS[key] = COUNTS.get(key, 0) + n


@pytest.fixture(scope="module", autouse=True)
def _report():
    yield
    print("\n[test_soundness] checks:", ", ".join(f"{k}={v}" for k, v in sorted(COUNTS.items())))


# -- fixtures ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def run() -> runner.RunResult:
    return runner.run_case(load_case(), RUN_DURATION, keep=True)


@pytest.fixture(scope="module")
def setup() -> runner.Setup:
    return runner.build(load_case())


@pytest.fixture(scope="module")
def robot() -> dict:
    return load_robot_yaml(PARAMS / "cogiro.yaml")


@pytest.fixture(scope="module")
def samples(run: runner.RunResult) -> list[int]:
    """~N_SEGMENTS report indices with FEASIBLE verdicts: every segment with an event and
    its neighbours, the rest evenly spread over the run."""
    return sample_segments(run, N_SEGMENTS, around=(-1, 0, 1))


def check_verdict_contains(v: Verdict, sol, where: str) -> None:
    """The mp solution (of v's configuration at one time of v's interval) is inside v (counted)."""
    soundness.check_verdict_contains(v, sol, where, count)


def sample_times(v: Verdict, rng: np.random.Generator, n: int) -> list[float]:
    inner = [float(v.s_lo + u * (v.s_hi - v.s_lo)) for u in np.sort(rng.random(n))]
    return [v.s_lo] + [min(max(s, v.s_lo), v.s_hi) for s in inner] + [v.s_hi]


# -- the run itself --------------------------------------------------------------------


def test_run_is_fully_certified(run: runner.RunResult) -> None:
    """Every segment certified, every event certified, all 6-cable configurations (the
    paper: no overconstrained interval on this trajectory)."""
    assert len(run.reports) == round(RUN_DURATION / 0.001)
    assert dict(run.status_counts) == {"FEASIBLE": len(run.reports)}, run.status_counts
    assert run.events, "the paper's case has configuration changes in the first 0.2 s"
    for ev in run.events:
        assert ev.certified and ev.after and ev.cause != Cause.UNKNOWN, ev
        assert ev.t_lower < ev.t_upper and ev.t_upper - ev.t_lower < 1e-6
    for a, b in zip(run.events, run.events[1:]):
        assert a.after == b.before and a.t_upper <= b.t_lower
    # the verdict of each report is that of the configuration it ends in
    for r in run.reports:
        assert r.verdict is not None and r.verdict.taut == r.taut
    print("\n[test_soundness] events:", [(round(e.t_lower, 7), configuration_label(e.after)) for e in run.events])


# -- (a) + (b): mp solutions inside the verdicts, quasi-static solvers agree ---------------


@pytest.mark.slow
def test_verdicts_contain_mp_solution_and_quasi_static_agrees(
    run: runner.RunResult, robot: dict, samples: list[int]
) -> None:
    rng = np.random.default_rng(2024)
    # (a) at 5 times of each verdict; (b) the independent float quasi-static solvers at 2 of them
    tally = check_verdicts(run, robot, samples, lambda v: sample_times(v, rng, 3), float_at=(1, 2), count=count)
    print(
        f"\n[test_soundness] (b) float solver checks skipped near tangency: {tally.skipped_float}; "
        f"times with several feasible 6-subsets: {len(tally.several_subsets)} {tally.several_subsets[:3]}"
    )
    assert COUNTS.get("energy minimisation", 0) >= N_SEGMENTS


# -- (c): event enclosures -------------------------------------------------------------


def _mp_event(run: runner.RunResult, robot: dict, ev) -> tuple[int, mpmath.mpf, Walker]:
    """The 50-digit event time (segment-local) of ev's 'before' configuration."""
    return mp_event(run, robot, ev)


@pytest.fixture(scope="module")
def mp_events(run: runner.RunResult, robot: dict) -> list[tuple[object, int, mpmath.mpf]]:
    out = []
    for ev in run.events:
        if ev.certified:
            k, t, _ = _mp_event(run, robot, ev)
            out.append((ev, k, t))
    return out


def test_event_brackets_contain_mp_event_time(
    run: runner.RunResult, robot: dict, mp_events: list
) -> None:
    assert len(mp_events) == len(run.events)
    for ev, k, t_local in mp_events:
        seg = run.segments[k]
        with mp.workdps(DPS):
            t_abs = mpf(seg.start) + t_local
            count("event brackets")
            assert mpf(ev.t_lower) <= t_abs <= mpf(ev.t_upper), (
                f"event {configuration_label(ev.before)} -> {configuration_label(ev.after)} (cable {ev.cable + 1}, "
                f"{ev.cause.name}): mp time {mpmath.nstr(t_abs, 20)} s outside [{ev.t_lower!r}, {ev.t_upper!r}]"
            )
        print(
            f"\n[test_soundness] event {configuration_label(ev.before)}->{configuration_label(ev.after)}: "
            f"mp t = {mpmath.nstr(t_abs, 16)} s in [{ev.t_lower:.12f}, {ev.t_upper:.12f}] "
            f"(width {ev.t_upper - ev.t_lower:.2e} s)"
        )


def test_event_configurations_physically_consistent(
    run: runner.RunResult, robot: dict, mp_events: list
) -> None:
    """At the mp event time the 'before' configuration has all tensions > 0 and only the
    event's cable at the limit; just after t_upper the 'after' configuration is feasible."""
    for ev, k, t_local in mp_events:
        seg = run.segments[k]
        walker = Walker(robot)
        walker.solve(ev.before, seg, 0.0)
        with mp.workdps(DPS):
            at = walker.solve(ev.before, seg, t_local)
            for c in ev.before:
                if not (ev.cause == Cause.TENSION_REACHED_ZERO and c == ev.cable):
                    assert at.tensions[c] > 1.0, (ev, c, at.tensions[c])
            for c in range(robot["m"]):
                if c in ev.before:
                    continue
                if c == ev.cable:
                    assert abs(at.margins[c]) < mpf(1e-25)
                else:
                    assert at.margins[c] > 0, (ev, c, at.margins[c])
            s_up = mpf(ev.t_upper) - mpf(seg.start)
            s_up = min(s_up, mpf(seg.duration))
            after = walker.solve(ev.after, seg, s_up)
        count("successor feasibility")
        for c in ev.after:
            assert after.tensions[c] > 0, f"after {ev}: tension of cable {c + 1} = {after.tensions[c]}"
        for c in range(robot["m"]):
            if c not in ev.after:
                assert after.margins[c] > 0, f"after {ev}: margin of cable {c + 1} = {after.margins[c]}"


# -- (d): direct certifications around the events ------------------------------------------


def test_no_certificate_across_an_event(
    run: runner.RunResult, setup: runner.Setup, robot: dict, mp_events: list
) -> None:
    """Certifying 'before' on intervals that contain its event time must not give
    FEASIBLE; FEASIBLE verdicts on intervals just before the event must contain the mp
    solution (the hardest place: margins and tensions close to 0)."""
    model = setup.model
    data = Data(model)
    not_certified = 0
    checked_near = 0
    for ev, k, t_local in mp_events:
        seg = run.segments[k]
        d = seg.duration
        ts = float(t_local)
        walker = Walker(robot)
        walker.solve(ev.before, seg, 0.0)
        walker.solve(ev.before, seg, max(0.0, ts - 1e-4))
        guess = np.array([float(x) for x in walker.solve(ev.before, seg, ts).B_ref])
        for h in (1e-12, 1e-10, 1e-9, 1e-7, 1e-5, 1e-4):
            for a, b in ((ts - h, ts + h), (ts - h, ts + 1e-13), (ts - 1e-13, ts + h)):
                a, b = max(0.0, a), min(d, b)
                with mp.workdps(DPS):
                    assert mpf(a) <= t_local <= mpf(b)
                v = certify_configuration(model, data, ev.before, seg, a, b, guess)
                count("straddling certifications")
                assert v.status != Status.FEASIBLE, (
                    f"UNSOUND: {configuration_label(ev.before)} certified FEASIBLE on [{a!r}, {b!r}] "
                    f"(segment {k}) which contains its event time {mpmath.nstr(t_local, 20)}"
                )
                not_certified += 1
        # short intervals ending before the event
        for h in (1e-4, 1e-6, 1e-8):
            a, b = max(0.0, ts - 2 * h), ts - h
            if b <= a:
                continue
            v = certify_configuration(model, data, ev.before, seg, a, b, guess)
            if v.status != Status.FEASIBLE:
                continue
            w2 = Walker(robot)
            w2.p, w2.R = walker.p, walker.R
            for s in (a, 0.5 * (a + b), b):
                sol = w2.solve(ev.before, seg, s)
                check_verdict_contains(v, sol, f"before event, [{a!r}, {b!r}] of segment {k}")
                checked_near += 1
    print(f"\n[test_soundness] (d) straddling intervals not certified: {not_certified}; "
          f"near-event FEASIBLE checks: {checked_near}")
    assert checked_near > 0


def test_random_subinterval_certificates(run: runner.RunResult, setup: runner.Setup, robot: dict) -> None:
    """Direct certifications of the run's configurations on random sub-intervals
    (lengths 1e-9 .. 1e-3 s) of random segments: every FEASIBLE verdict contains the mp
    solution at random times of its interval."""
    model = setup.model
    data = Data(model)
    rng = np.random.default_rng(7)
    walker = Walker(robot)
    feasible = 0
    ks = np.sort(rng.choice(len(run.reports), size=25, replace=False))
    for k in ks:
        rep, seg = run.reports[int(k)], run.segments[int(k)]
        v0 = rep.verdict
        assert v0 is not None and v0.z is not None
        length = 10.0 ** rng.uniform(-9, -3)
        a = float(rng.uniform(v0.s_lo, max(v0.s_lo, v0.s_hi - length)))
        b = min(v0.s_hi, a + length)
        v = certify_configuration(model, data, v0.taut, seg, a, b, v0.z)
        count("random sub-interval certifications")
        if v.status != Status.FEASIBLE:
            continue
        feasible += 1
        for s in sample_times(v, rng, 2):
            check_verdict_contains(v, walker.solve(v.taut, seg, s), f"sub-interval [{a!r}, {b!r}] of segment {k}")
    assert feasible >= 15


# -- a zero-tension event and 5-cable certificates (section II-E) -------------------------

D_ZERO = 0.248288649664602  # extra length of cable 5 at which its tension in 345678 is ~0 (mp)


def test_zero_tension_event_and_five_cable_certificates(setup: runner.Setup, robot: dict) -> None:
    """Cable 5 (lowest tension) is paid out at 3 m/s from a length just short of where its
    tension vanishes in 345678 (others fixed): the tracker must report TENSION_REACHED_ZERO
    of cable 5 with a bracket holding the 50-digit instant, then the 5-cable
    configuration 34678 whose certificates (combined system, II-E) contain the mp
    solution; a direct 6-cable certificate just before the event contains the mp
    solution (tension of cable 5 within 1 N of 0)."""
    c6 = (2, 3, 4, 5, 6, 7)
    c5 = (2, 3, 5, 6, 7)
    rho = np.array(mp_translated_lengths(robot, [1, 0, 2], DPS))
    rho[:2] += 0.05
    rho[4] += D_ZERO - 1.5e-3  # at 3 m/s the tension vanishes about 0.5 ms later
    walker = Walker(robot)
    start = walker.solve(c6, WinchSegment(0, 0.0, 1e-3, 0.005, rho, np.zeros(8), np.zeros(8)), 0.0)
    assert 0 < start.tensions[4] < 1
    x0 = np.array([float(v) for v in start.B_ref])
    vel = np.zeros(8)
    vel[4] = 3.0

    def track(settings: TrackerSettings) -> tuple[list[WinchSegment], list]:
        tracker = initial_tracker(setup.model, settings, c6, x0)
        segs, reps = [], []
        lengths = rho.copy()
        for k in range(3):
            seg = WinchSegment(k, k * 1e-3, 1e-3, 0.005, lengths, vel, vel)
            segs.append(seg)
            reps.append(tracker.process(seg))
            lengths = seg.length_at(1e-3)
        return segs, reps

    # the tension's approach to 0 (about 50 certifications with the mean-value form in time
    # of the tensions, 1050 without: ever shorter steps) under the default work bound, and
    # with a bound far above it; the event is the same in both
    bounded = track(setup.tracker.settings)
    segs, reps = track(dataclasses.replace(setup.tracker.settings, max_certifications=4000))
    w = Walker(robot)
    w.p, w.R = start.p, start.R
    t_ev = mp_event_time(robot, c6, seg_dict(segs[0]), 4, "zero_tension", 0.0, 1e-3, w.p, w.R, dps=DPS)
    for rs in (bounded[1], reps):
        events = [e for r in rs for e in r.events]
        assert len(events) == 1, events
        ev = events[0]
        assert ev.cause == Cause.TENSION_REACHED_ZERO and ev.cable == 4 and ev.before == c6 and ev.after == c5, ev
        with mp.workdps(DPS):
            count("event brackets")
            assert mpf(ev.t_lower) <= t_ev <= mpf(ev.t_upper), (mpmath.nstr(t_ev, 20), ev)
    assert ev.certified
    # under the default work bound too: certified, every segment FEASIBLE
    assert next(e for r in bounded[1] for e in r.events).certified
    assert [r.status for r in bounded[1]] == [Status.FEASIBLE] * 3, [r.status.name for r in bounded[1]]
    print(f"\n[test_soundness] zero-tension event: mp t = {mpmath.nstr(t_ev, 16)} s in "
          f"[{ev.t_lower!r}, {ev.t_upper!r}], certified={ev.certified} ({ev.reason}); "
          f"statuses {[r.status.name for r in reps]}")
    rng = np.random.default_rng(3)
    checked = 0
    walker5 = Walker(robot)
    walker5.p, walker5.R = start.p, start.R
    for seg, rep in zip(segs, reps):
        v = rep.verdict
        if v is None or v.status != Status.FEASIBLE:
            continue
        assert v.taut == c5 and v.box is not None and v.box.shape == (17,)
        for s in sample_times(v, rng, 2):
            check_verdict_contains(v, walker5.solve(c5, seg, s), f"5-cable verdict, segment {seg.sequence}")
            checked += 1
    assert checked >= 6
    # 6-cable certificate shortly before the event: tensions of cable 5 near 0
    data = Data(setup.model)
    t_loc = float(t_ev)
    for a, b in ((t_loc - 2e-4, t_loc - 1e-4), (t_loc - 1e-6, t_loc - 5e-7)):
        v = certify_configuration(setup.model, data, c6, segs[0], a, b, x0)
        if v.status != Status.FEASIBLE:
            continue
        for s in (a, b):
            sol = w.solve(c6, segs[0], s)
            check_verdict_contains(v, sol, f"6-cable verdict [{a!r}, {b!r}] before the zero-tension event")
            checked += 1
    assert checked >= 8



def test_tension_mean_value_form_near_zero(setup: runner.Setup, robot: dict) -> None:
    """The tensions over an interval by the mean-value form in time (lambda(s_m) +
    lambda'(T) (T - s_m), intersected with Gauss elimination over the box) while the
    tension of cable 5 in 345678 approaches 0 and crosses it (the setting of
    test_zero_tension_event_and_five_cable_certificates): at sampled times of each
    interval the 50-digit pose and every tension (also the negative ones after the zero)
    lie inside the verdict of the compiled kernel (fresh and warmed Data) and of the
    numpy reference; and the form is in use: the enclosure of cable 5 is at least 5
    times narrower than Gauss elimination over the verdict's pose box gives."""
    c6 = (2, 3, 4, 5, 6, 7)
    rho = np.array(mp_translated_lengths(robot, [1, 0, 2], DPS))
    rho[:2] += 0.05
    rho[4] += D_ZERO - 1.5e-3
    vel = np.zeros(8)
    vel[4] = 3.0
    seg = WinchSegment(0, 0.0, 1e-3, 0.005, rho, vel, vel)
    walker = Walker(robot)
    start = walker.solve(c6, seg, 0.0)
    x0 = np.array([float(v) for v in start.B_ref])
    t_ev = float(mp_event_time(robot, c6, seg_dict(seg), 4, "zero_tension", 0.0, 1e-3, walker.p, walker.R, dps=DPS))
    # before the zero (ever closer), across it, after it
    intervals = [(t_ev - d - h, t_ev - d) for d, h in ((1e-4, 1e-4), (1e-6, 2e-6), (1e-8, 3e-8), (2e-10, 1e-9))]
    intervals += [(t_ev - 1e-7, t_ev + 1e-7), (t_ev - 1e-9, t_ev + 2e-9), (t_ev + 1e-8, t_ev + 5e-8)]
    warm = Data(setup.model)
    certify_configuration(setup.model, warm, c6, seg, 0.0, 1e-5, x0)  # warms the preconditioner
    rng = np.random.default_rng(11)
    t = np.asarray(c6)
    checked = 0
    for a, b in intervals:
        verdicts = {
            "kernel, fresh Data": certify_configuration(setup.model, Data(setup.model), c6, seg, a, b, x0),
            "kernel, warmed Data": certify_configuration(setup.model, warm, c6, seg, a, b, x0),
            "reference": certify.certify_configuration_reference(setup.model, Data(setup.model), c6, seg, a, b, x0),
        }
        for name, v in verdicts.items():
            where = f"{name} on [{a!r}, {b!r}]"
            assert v.box is not None and v.tensions is not None, (where, v.reason)
            # the form is in use (cable 5's enclosure at least 5x narrower than Gauss over the box)
            lam_box = solve_tensions(setup.model, v.box, t)
            assert (v.tensions.hi[4] - v.tensions.lo[4]) * 5.0 < (lam_box.hi[4] - lam_box.lo[4]) * rho[4], where
            w = Walker(robot)
            w.p, w.R = start.p, start.R
            for s in sample_times(v, rng, 3):
                sol = w.solve(c6, seg, s)
                for i in range(12):
                    count("box coordinate")
                    assert mpf(v.box.lo[i]) <= sol.B_ref[i] <= mpf(v.box.hi[i]), (where, s, i)
                for c in c6:
                    count("tension")
                    assert mpf(v.tensions.lo[c]) <= sol.tensions[c] <= mpf(v.tensions.hi[c]), (
                        f"{where}: tension of cable {c + 1} at s = {s!r}: {mpmath.nstr(sol.tensions[c], 20)} N "
                        f"outside [{v.tensions.lo[c]!r}, {v.tensions.hi[c]!r}]"
                    )
                checked += 1
        # the kernel (fresh and warmed) and the reference agree: statuses, and tension
        # enclosures that intersect, neither more than 10 times wider than the other
        assert len({v.status for v in verdicts.values()}) == 1, {k: v.status.name for k, v in verdicts.items()}
        ref_t = verdicts["reference"].tensions
        assert ref_t is not None
        for name in ("kernel, fresh Data", "kernel, warmed Data"):
            ker_t = verdicts[name].tensions
            assert ker_t is not None
            for c in c6:
                assert max(ker_t.lo[c], ref_t.lo[c]) <= min(ker_t.hi[c], ref_t.hi[c]), (name, a, b, c)
                wk, wr = ker_t.hi[c] - ker_t.lo[c], ref_t.hi[c] - ref_t.lo[c]
                assert wk <= 10.0 * wr and wr <= 10.0 * wk, (name, a, b, c, wk, wr)
    assert checked == len(intervals) * 3 * 5


# -- figures ------------------------------------------------------------------------------


def test_figures(run: runner.RunResult, tmp_path: Path) -> None:
    """One figure routine for tracked runs and bags: Fig. 3, one Fig. 4 per cable, margins."""
    from cdpr_monitor import figures

    paths = figures.plot_run(run, tmp_path, 8, "CoGiRo", t_max=RUN_DURATION)
    names = [p.name for p in paths]
    assert names == ["tensions.png"] + [f"cable_{i}.png" for i in range(1, 9)] + ["slack_margins.png"]
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    with pytest.raises(ValueError, match="keep=True"):
        figures.plot_run(runner.RunResult(), tmp_path / "empty", 8)
    with pytest.raises(ValueError, match="before"):
        figures.plot_run(run, tmp_path / "late", 8, t_max=-1.0)


def test_bounds_time_range_is_rounded_inward() -> None:
    """tracker.bounds_time_range: each end is the exact sum start + offset when that is a
    float, else at most one ulp inside it (checked in exact rational arithmetic)."""
    from fractions import Fraction

    from cdpr_monitor.interval import Interval
    from cdpr_monitor.tracker import SegmentReport, bounds_time_range

    rng = np.random.default_rng(5)
    box = Interval(np.zeros(12), np.zeros(12))
    for _ in range(2000):
        start = float(rng.uniform(0.0, 30.0))
        s_lo, s_hi = sorted(float(x) for x in rng.uniform(0.0, 1e-3, 2))
        if rng.uniform() < 0.2:
            s_lo = 0.0
        v = Verdict(Status.FEASIBLE, Status.FEASIBLE, Status.FEASIBLE, (0, 1, 2, 3, 4, 5), s_lo, s_hi,
                    box, None, None, (), (), "", None)
        rep = SegmentReport(0, start, start + 1e-3, Status.FEASIBLE, (0, 1, 2, 3, 4, 5), v, (), 1, "")
        rng_out = bounds_time_range(rep)
        assert rng_out is not None
        lo, hi = rng_out
        exact_lo = Fraction(start) + Fraction(s_lo)
        exact_hi = Fraction(start) + Fraction(s_hi)
        assert exact_lo <= Fraction(lo) and exact_hi >= Fraction(hi), (start, s_lo, s_hi)
        assert lo <= np.nextafter(start + s_lo, np.inf) and hi >= np.nextafter(start + s_hi, -np.inf)
        if s_lo == 0.0:
            assert lo == start


def test_bounds_time_range_starts_after_the_change() -> None:
    """In a segment with a configuration change, the published bounds hold from the upper
    end of the last change's bracket on, never before it."""
    from cdpr_monitor.tracker import bounds_time_range

    s = runner.build(load_case())
    seen = 0
    for seg in s.controller.segments(0.2):
        rep = s.tracker.process(seg)
        rng_out = bounds_time_range(rep)
        if rng_out is None:
            continue
        lo, hi = rng_out
        assert rep.t_start <= lo <= hi <= rep.t_end, (rep.sequence, lo, hi)
        if rep.events:
            seen += 1
            # the bounds start at the bracket's certified end: the event's t_upper is
            # that time rounded up, the bounds' start the same time rounded inward
            t_up = max(e.t_upper for e in rep.events)
            assert max(e.t_lower for e in rep.events) < lo <= t_up, (rep.sequence, lo, rep.events)
            assert t_up - lo <= 2 * np.spacing(t_up), (rep.sequence, lo, t_up)
        else:
            assert lo == rep.t_start
    assert seen >= 3
