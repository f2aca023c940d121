"""cdpr-monitor analyze: bags from the recorder (bringup), from bagio.BagWriter (library run),
from rosbags' own writer, cut by kill -9; errors; --recertify on a suite bag and a tampered one."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cdpr_monitor import analysis, bagio, params, runner

rclpy = pytest.importorskip("rclpy")

from rclpy.serialization import serialize_message  # noqa: E402

from cdpr_monitor.nodes import common  # noqa: E402
from cdpr_msgs.msg import CableState, SlackAlarm  # noqa: E402

DURATION = 0.1  # s simulated: the first two configuration changes (~0.0934045, ~0.0934847 s)


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = analysis.main(args)
    out, err = capsys.readouterr()
    return code, out, err


# --------------------------------------------------------------------------- bags


@pytest.fixture(scope="module")
def suite_bag(tmp_path_factory: pytest.TempPathFactory, venv_dir: Path) -> Path:
    """A bag recorded by the node suite (bringup: winch_sim, certifier, recorder over loopback DDS)."""
    bag = tmp_path_factory.mktemp("suite") / "suite_bag"
    cmd = [str(venv_dir / "bin" / "cdpr-run"), "bringup", "--duration", str(DURATION), "--bag", str(bag),
           "--timeout", "300", "--no-table", "--ros-args", "--log-level", "warn"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=400)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return bag


@pytest.fixture(scope="module")
def library_run() -> runner.RunResult:
    return runner.run_case(params.load_case(), DURATION, keep=True)


@pytest.fixture(scope="module")
def library_bag(tmp_path_factory: pytest.TempPathFactory, library_run: runner.RunResult) -> Path:
    """The same run written with bagio.BagWriter from the library's reports, converted to messages
    by the node suite's own functions (nodes.common)."""
    bag = tmp_path_factory.mktemp("library") / "library_bag"
    setup = runner.build(params.load_case())
    w = bagio.BagWriter(bag, chunk_size=4096)
    for topic, ty in common.SUITE_TOPICS.items():
        if topic in (common.TOPIC_WINCH_STATE, common.TOPIC_CABLE_STATE, common.TOPIC_CHANGE, common.TOPIC_ALARM):
            w.add_topic("/" + topic, ty)
    t = 1_000_000_000
    # (winch_sim's own bytes: rclpy's serialize_message of a WinchState with empty bound arrays
    # returns its size estimate, 8 bytes longer than the message, which rosbags refuses; the
    # payload rclpy publishes has the exact size)
    winch = common.WinchCdr(setup.controller.inner_per_outer, [])
    for seg, rep in zip(library_run.segments, library_run.reports):
        t += 1000
        w.write("/winch_state", winch.messages(seg)[0], t)
        for ev in rep.events:
            w.write("/configuration_change", serialize_message(common.change_msg(ev, setup.model.n_cables)), t)
        w.write("/cable_state", serialize_message(common.cable_state_msg(rep, setup.model)), t)
    w.close()
    return bag


def _rosbags_copy(src: Path, dst: Path, tamper: bool = False, storage: str = "MCAP") -> Path:
    """Copy of a bag written by rosbags' own writer (version 9, MCAP or SQLITE3); with ``tamper``
    the first ConfigurationChange's t_lower is moved up by one ulp."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    store = bagio.typestore()
    done = False
    with Writer(dst, version=9, storage_plugin=getattr(StoragePlugin, storage)) as w:
        conns: dict[str, Any] = {}
        for raw in bagio.iter_raw(src):
            if raw.topic not in conns:
                conns[raw.topic] = w.add_connection(raw.topic, raw.typename, typestore=store)
            data = raw.data
            if tamper and not done and raw.typename == analysis.TYPE_CHANGE:
                msg = store.deserialize_cdr(data, raw.typename)
                msg.t_lower = float(np.nextafter(msg.t_lower, np.inf))
                data = bytes(store.serialize_cdr(msg, raw.typename))
                done = True
            w.write(conns[raw.topic], raw.log_time, data)
    assert done or not tamper
    return dst


def _key(summary: dict[str, Any]) -> dict[str, Any]:
    """What must agree between two bags of the same run."""
    return {k: summary[k] for k in ("segments", "initial_configuration", "final_configuration", "changes",
                                    "events", "time_in_configuration", "min_tension", "min_slack_margin",
                                    "per_cable", "status_counts", "uncertain")}


# --------------------------------------------------------------------------- tests


@pytest.mark.ros
def test_suite_bag(suite_bag: Path, library_bag: Path, library_run: runner.RunResult,
                   capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, out, err = _run([str(suite_bag), "--csv", str(tmp_path / "csv"), "--plots", str(tmp_path / "png")], capsys)
    assert code == 0, err
    assert "complete, read with rosbags" in out
    lines = out.splitlines()
    table = [ln for ln in lines if ln.startswith(("Time(s)  ", "Configuration  "))]
    assert table[0].split()[1:] == ["0", "0.0934045", "0.0934847"]
    assert table[1].split()[1:] == ["345678", "235678", "125678"]
    assert "Number of changes: 2 (2 certified)" in out
    # one alarm per cable that left (4, then 3) and joined (2, then 1) the taut set, with the enclosure
    assert "Alarms (slack_alarm): CABLE_BECAME_SLACK 2, CABLE_BECAME_TAUT 2" in out, out
    assert "CABLE_BECAME_SLACK WARN cables 4 in [0.09340450" in out, out
    assert "Uncertain stretches (status not FEASIBLE): none" in out

    code, out, err = _run([str(suite_bag), "--json"], capsys)
    assert code == 0, err
    s = json.loads(out)
    assert s["complete"] and s["segments"] == round(DURATION / 0.001) and s["status_counts"] == {"FEASIBLE": 100}
    want = [(e.t_lower, e.t_upper, params.configuration_label(e.before), params.configuration_label(e.after),
             e.cable + 1, e.certified) for e in library_run.events]
    got = [(e["t_lower"], e["t_upper"], e["from"], e["to"], e["cable"], e["certified"]) for e in s["events"]]
    assert got == want  # floats compare exactly: same deterministic computation
    times = {d["configuration"]: d["seconds"] for d in s["time_in_configuration"]}
    ev = library_run.events
    assert times["345678"] == pytest.approx(ev[0].t_lower, abs=1e-12)
    assert times["235678"] == pytest.approx(ev[1].t_lower - ev[0].t_lower, abs=1e-12)
    assert sum(times.values()) == pytest.approx(DURATION, abs=1e-12)
    mt = s["min_tension"]
    assert 0 < mt["value"] <= mt["upper"] and mt["cable"] in (3, 4, 5, 6, 7, 8)
    mm = s["min_slack_margin"]
    assert mm["value"] > 0 and mm["cable"] in (1, 2, 3, 4)
    # the brute-force minimum over every report of the library run
    lows = [float(r.verdict.tensions.lo[k]) for r in library_run.reports for k in r.taut]
    assert mt["value"] == min(lows)

    # the same run written by the library: the same analysis
    lib = analysis.summarize(analysis.read_bag(library_bag))
    assert _key(lib) == _key(s)

    # csv and plots
    rows = (tmp_path / "csv" / "cable_state.csv").read_text().splitlines()
    assert len(rows) == 1 + 100 and rows[0].startswith("sequence,t_start,t_end,status,configuration")
    assert "tension_lo_8" in rows[0] and "margin_hi_8" in rows[0]
    assert len((tmp_path / "csv" / "events.csv").read_text().splitlines()) == 3
    assert len((tmp_path / "csv" / "alarms.csv").read_text().splitlines()) == 1 + 4  # the per-cable alarms
    pngs = sorted(p.name for p in (tmp_path / "png").glob("*.png"))
    assert pngs == sorted(["tensions.png", "slack_margins.png", *[f"cable_{k}.png" for k in range(1, 9)]])
    for p in (tmp_path / "png").glob("*.png"):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000

    # a single .mcap file (no metadata.yaml): read with the mcap reader, same result
    (mcap,) = bagio.mcap_files(suite_bag)
    single = tmp_path / "single.mcap"
    shutil.copy(mcap, single)
    one = analysis.summarize(analysis.read_bag(single))
    assert one["reader"] == "mcap" and one["complete"] and _key(one) == _key(s)


@pytest.mark.ros
def test_recertify_suite_bag_and_tampered(suite_bag: Path, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = _run([str(suite_bag), "--recertify", "--json"], capsys)
    assert code == 0, err
    r = json.loads(out)["recertify"]
    assert r["segments"] == 100 and r["recomputed_events"] == 2 and r["differences"] == []

    # rosbags' own writer: the same analysis; one event time moved by one ulp is reported
    copy = _rosbags_copy(suite_bag, tmp_path / "rosbags_copy")
    a = analysis.summarize(analysis.read_bag(copy))
    b = analysis.summarize(analysis.read_bag(suite_bag))
    assert a["reader"] == "rosbags" and _key(a) == _key(b)
    db3 = analysis.summarize(analysis.read_bag(_rosbags_copy(suite_bag, tmp_path / "sqlite_copy", storage="SQLITE3")))
    assert _key(db3) == _key(b)
    bad = _rosbags_copy(suite_bag, tmp_path / "tampered", tamper=True)
    code, out, err = _run([str(bad), "--recertify"], capsys)
    assert code == 1
    diffs = [ln.strip() for ln in out.splitlines() if ln.startswith("    ")]
    assert len(diffs) == 1 and diffs[0].startswith("event 1 (345678 -> 235678): t_lower: recorded "), out
    assert "DIFFERENCES from the recorded verdicts and events: 1" in out


KILLER = textwrap.dedent(
    """
    import os, signal, sys
    from cdpr_monitor import bagio
    src, dst, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
    w = bagio.BagWriter(dst, chunk_size=4096)
    topics = {}
    for k, raw in enumerate(bagio.iter_raw(src)):
        if raw.topic not in topics:
            w.add_topic(raw.topic, raw.typename)
            topics[raw.topic] = 1
        w.write(raw.topic, raw.data, raw.log_time)
        if k == n:
            os.kill(os.getpid(), signal.SIGKILL)
    """
)


def test_kill9_bag(library_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cut = tmp_path / "cut_bag"
    proc = subprocess.run([sys.executable, "-c", KILLER, str(library_bag), str(cut), "120"], capture_output=True)
    assert proc.returncode == -9, proc.stderr
    assert not bagio.is_complete(bagio.mcap_files(cut)[0])
    code, out, err = _run([str(cut), "--json"], capsys)
    assert code == 0
    s = json.loads(out)
    assert not s["complete"] and "cut short" in s["truncated"][0] and s["reader"] == "mcap"
    assert "truncated" in err
    assert 0 < s["segments"] < 60  # what the complete chunks hold
    full = analysis.read_bag(library_bag)
    part = analysis.read_bag(cut)
    assert [x.sequence for x in part.states] == list(range(len(part.states)))
    for x, y in zip(part.states, full.states):
        assert (x.sequence, x.t_end, x.configuration) == (y.sequence, y.t_end, y.configuration)
        assert np.array_equal(x.tension_lo, y.tension_lo)
    code, out, err = _run([str(cut)], capsys)
    assert code == 0 and "TRUNCATED" in out and "cut short" in out


def test_alarms_and_uncertain_stretches(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Hand-made messages: an UNCERTAIN stretch, a GAP and alarms are reported with times and reasons."""
    bag = tmp_path / "hand"
    w = bagio.BagWriter(bag)
    w.add_topic("/robot/cable_state", analysis.TYPE_STATE)
    w.add_topic("/robot/slack_alarm", analysis.TYPE_ALARM)
    for k in range(6):
        m = CableState(sequence=k, t_start=k * 1e-3, t_end=(k + 1) * 1e-3, configuration="345678",
                       taut_cables=[3, 4, 5, 6, 7, 8], tension_lower=[0.0, 0.0] + [100.0 + k] * 6,
                       tension_upper=[0.0, 0.0] + [110.0] * 6, slack_margin_lower=[0.01, 0.02] + [0.0] * 6,
                       slack_margin_upper=[0.03, 0.03] + [0.0] * 6)
        if k in (2, 3):
            m.status, m.reason = CableState.UNCERTAIN, f"pose not certified on segment {k}"
        if k == 4:
            m.status, m.reason = CableState.GAP, "segments 4..4 missing"
        w.write("/robot/cable_state", serialize_message(m), 1000 + k)
    for kind, t in ((SlackAlarm.VERDICT_UNCERTAIN, 2e-3), (SlackAlarm.DATA_FAULT, 4e-3),
                    (SlackAlarm.VERDICT_UNCERTAIN, 5e-3)):
        a = SlackAlarm(t=t, kind=kind, severity=SlackAlarm.WARN, message=f"alarm at {t}")
        w.write("/robot/slack_alarm", serialize_message(a), 2000)
    w.close()
    code, out, err = _run([str(bag), "--json"], capsys)
    assert code == 0, err
    s = json.loads(out)
    assert s["alarm_counts"] == {"DATA_FAULT": 1, "VERDICT_UNCERTAIN": 2}
    (u,) = s["uncertain"]
    assert (u["first_sequence"], u["last_sequence"], u["statuses"]) == (2, 4, {"UNCERTAIN": 2, "GAP": 1})
    assert u["t_start"] == 2e-3 and u["t_end"] == 5e-3 and len(u["reasons"]) == 3
    times = {d["configuration"]: d["seconds"] for d in s["time_in_configuration"]}
    assert times == pytest.approx({"345678": 3e-3, "not certified": 3e-3})
    assert s["min_tension"]["value"] == 100.0 and s["min_tension"]["sequence"] == 0
    assert s["min_slack_margin"] == {**s["min_slack_margin"], "value": 0.01, "cable": 1}
    code, out, err = _run([str(bag)], capsys)
    assert "Uncertain stretches (status not FEASIBLE): 1" in out and "segments 2..4 (UNCERTAIN 2, GAP 1)" in out
    assert "pose not certified on segment 2" in out and "DATA_FAULT WARN" in out


def test_measurement_bounds_reported_and_drawn(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                               library_run: runner.RunResult) -> None:
    """A bag whose WinchStates carry measurement bounds (on 2 of 3 segments): the report, the
    JSON and the figures name them; a bag of exact segments says so."""
    from cdpr_monitor.winch import WinchSegment

    bag = tmp_path / "measured"
    w = bagio.BagWriter(bag)
    w.add_topic("/winch_state", analysis.TYPE_WINCH)
    w.add_topic("/cable_state", analysis.TYPE_STATE)
    for k, (seg, rep) in enumerate(zip(library_run.segments[:3], library_run.reports[:3], strict=True)):
        if k:
            seg = WinchSegment(seg.sequence, seg.start, seg.duration, seg.time_constant, seg.length,
                               seg.velocity, seg.commanded, length_error=np.full(8, 1e-6 * k),
                               velocity_error=np.full(8, 2e-4),
                               time_constant_range=(0.9 * seg.time_constant, 1.1 * seg.time_constant))
        w.write("/winch_state", common.WinchCdr(10, []).messages(seg)[0], 1000 + k)
        w.write("/cable_state", serialize_message(common.cable_state_msg(rep, runner.build(params.load_case()).model)),
                1000 + k)
    w.close()
    code, out, err = _run([str(bag), "--json"], capsys)
    assert code == 0, err
    b = json.loads(out)["measurement_bounds"]
    assert (b["bounded"], b["segments"], b["length_error"], b["velocity_error"]) == (2, 3, 2e-6, 2e-4)
    assert b["time_constant_range"] == [0.9 * 0.005, 1.1 * 0.005]
    code, out, err = _run([str(bag), "--plots", str(tmp_path / "fig")], capsys)
    assert code == 0, err
    assert ("Measurement bounds (winch_state): 2 of 3 segments: length error up to 2e-06 m, velocity error up to "
            "0.0002 m/s, time constant in [0.0045, 0.0055] s") in out
    assert (tmp_path / "fig" / "slack_margins.png").stat().st_size > 0
    exact = analysis.stream_bounds(analysis.read_bag(bag).winch[:1])
    assert exact is not None and exact.bounded == 0 and exact.describe() == "none (the exact model)"


def _foreign_bag(path: Path) -> Path:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    msg = store.types["std_msgs/msg/String"](data="hello")
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c = w.add_connection("/chatter", "std_msgs/msg/String", typestore=store)
        w.write(c, 1, bytes(store.serialize_cdr(msg, "std_msgs/msg/String")))
    return path


def test_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = tmp_path / "notes.txt"
    text.write_text("not a bag\n")
    empty = tmp_path / "empty_dir"
    empty.mkdir()
    foreign = _foreign_bag(tmp_path / "foreign")
    cases = {
        str(tmp_path / "missing"): "no such file or directory",
        str(text): "not a bag",
        str(empty): "not a bag folder",
        str(foreign): "not a cdpr_monitor bag",
    }
    for path, needle in cases.items():
        code, out, err = _run([path], capsys)
        assert code == 2 and out == ""
        assert len(err.strip().splitlines()) == 1 and needle in err and path in err, err
        assert "Traceback" not in err
    assert "/chatter (std_msgs/msg/String)" in _run([str(foreign)], capsys)[2]


def test_cli_executables(tmp_path: Path, venv_dir: Path, library_bag: Path) -> None:
    """`cdpr-monitor analyze` and `cdpr-run analyze` (= ros2 run cdpr_monitor analyze) as processes."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("_ROS_WHEELS")}
    ok = subprocess.run([str(venv_dir / "bin" / "cdpr-run"), "analyze", str(library_bag), "--json"],
                        capture_output=True, text=True, env=env, timeout=120)
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["changes"] == 2
    bad = subprocess.run([str(venv_dir / "bin" / "cdpr-monitor"), "analyze", str(tmp_path / "nope")],
                         capture_output=True, text=True, env=env, timeout=120)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert bad.stderr.strip().splitlines() == [f"cdpr-monitor analyze: error: {tmp_path / 'nope'}: "
                                               "no such file or directory"]


def test_plot_until_before_the_first_state_is_one_line(tmp_path: Path, repo_root: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    """``--plot-until`` before every state: a one-line error, exit 2 (analyze and track)."""
    from cdpr_monitor import cli

    sample = repo_root / "bags" / "sample_paper_0.2s"
    assert analysis.main([str(sample), "--plots", str(tmp_path / "a"), "--plot-until", "-1"]) == 2
    err = capsys.readouterr().err
    assert "no certified state to plot" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert cli.main(["track", "--duration", "0.002", "--plots", str(tmp_path / "t"), "--plot-until", "-1"]) == 2
    err = capsys.readouterr().err
    assert "no certified state to plot" in err and len(err.strip().splitlines()) == 1
