"""cdpr-monitor analyze on cut single-chunk files and on bags of two robots (issue 19 item 6c, 6d):
a cut file is reported truncated (never "not a cdpr_monitor bag"); a bag holding two robot
namespaces gives one report per namespace, each the same as the bag of that robot alone, and
--recertify finds no difference (today: merged, 21 712 false differences)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cdpr_monitor import analysis, bagio, params, runner

rclpy = pytest.importorskip("rclpy")

from rclpy.serialization import serialize_message  # noqa: E402

from cdpr_monitor.nodes import common  # noqa: E402

TOPICS = (common.TOPIC_WINCH_STATE, common.TOPIC_CABLE_STATE, common.TOPIC_CHANGE)


@pytest.fixture(scope="module")
def runs() -> dict[str, runner.RunResult]:
    """Two robots: the paper circle for 0.1 s (two changes) and for 0.05 s (none)."""
    case = params.load_case()
    return {"/robot1": runner.run_case(case, 0.1, keep=True), "/robot2": runner.run_case(case, 0.05, keep=True)}


def _write(w: bagio.BagWriter, prefix: str, run: runner.RunResult, t0: int) -> None:
    setup = runner.build(params.load_case())
    for topic in TOPICS:
        w.add_topic(f"{prefix}/{topic}", common.SUITE_TOPICS[topic])
    winch = common.WinchCdr(setup.controller.inner_per_outer, [])
    t = t0
    for seg, rep in zip(run.segments, run.reports, strict=True):
        t += 1000
        w.write(f"{prefix}/winch_state", winch.messages(seg)[0], t)
        for ev in rep.events:
            w.write(f"{prefix}/configuration_change",
                    serialize_message(common.change_msg(ev, setup.model.n_cables)), t)
        w.write(f"{prefix}/cable_state", serialize_message(common.cable_state_msg(rep, setup.model)), t)


def _bag(path: Path, runs: dict[str, runner.RunResult], which: tuple[str, ...], prefix: bool = True) -> Path:
    w = bagio.BagWriter(path, chunk_size=8192)
    for k, ns in enumerate(which):  # the robots interleaved in log time as two recorders' would not be
        _write(w, ns if prefix else "", runs[ns], 1_000_000_000 + 500 * k)
    w.close()
    return path


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = analysis.main(args)
    out, err = capsys.readouterr()
    return code, out, err


def _comparable(report: dict) -> dict:
    keep = ("segments", "initial_configuration", "final_configuration", "changes", "events",
            "time_in_configuration", "min_tension", "min_slack_margin", "per_cable", "status_counts", "uncertain",
            "sequences")
    return {k: report[k] for k in keep}


def test_two_robot_namespaces_give_one_report_each(tmp_path: Path, runs: dict[str, runner.RunResult],
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    both = _bag(tmp_path / "both", runs, ("/robot1", "/robot2"))
    code, out, err = _run([str(both), "--json", "--recertify"], capsys)
    assert code == 0, err
    got = json.loads(out)
    assert got["namespaces"] == ["/robot1", "/robot2"]
    assert got["recertify"]["differences"] == []
    for ns in ("/robot1", "/robot2"):
        alone = _bag(tmp_path / ns.strip("/"), runs, (ns,), prefix=False)
        code, out_alone, err = _run([str(alone), "--json"], capsys)
        assert code == 0, err
        assert _comparable(got["reports"][ns]) == _comparable(json.loads(out_alone)), ns
        assert got["reports"][ns]["namespace"] == ns
    assert got["reports"]["/robot1"]["changes"] == 2 and got["reports"]["/robot2"]["changes"] == 0
    code, text, err = _run([str(both)], capsys)
    assert code == 0 and "2 robot namespaces (/robot1, /robot2): one report each" in text
    assert "=== robot namespace /robot1 ===" in text and "=== robot namespace /robot2 ===" in text
    assert "merged" not in text
    code, out, err = _run([str(both), "--namespace", "robot2", "--json"], capsys)
    assert code == 0 and json.loads(out)["namespace"] == "/robot2" and json.loads(out)["segments"] == 50
    code, out, err = _run([str(both), "--namespace", "/robot3"], capsys)
    assert code == 2 and "no cdpr_monitor topic in namespace /robot3" in err and "/robot1, /robot2" in err


def test_cut_single_chunk_file_is_reported_truncated(tmp_path: Path, runs: dict[str, runner.RunResult],
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    """A file of one chunk cut in the middle: today "not a cdpr_monitor bag"."""
    from mcap.writer import CompressionType, Writer

    # 1. the suite's writer: the channels are outside the chunk, the cut file lists the topics
    w = bagio.BagWriter(tmp_path / "one", chunk_size=1 << 30)
    _write(w, "", runs["/robot2"], 1_000_000_000)
    w.close()
    f = bagio.mcap_files(tmp_path / "one")[0]
    data = f.read_bytes()
    f.write_bytes(data[: len(data) // 2])
    code, out, err = _run([str(f), "--json"], capsys)
    assert code == 0, err
    s = json.loads(out)
    assert not s["complete"] and "cut short" in s["truncated"][0] and s["segments"] == 0
    assert "truncated" in err and "not a cdpr_monitor bag" not in err

    # 2. another writer's file (schemas and channels only inside the chunk), cut in half
    g = tmp_path / "plain.mcap"
    with open(g, "wb") as stream:
        mw = Writer(stream, chunk_size=1 << 30, compression=CompressionType.ZSTD)
        mw.start(profile="ros2")
        sid = mw.register_schema("cdpr_msgs/msg/CableState", "ros2msg",
                                 bagio.msgdef("cdpr_msgs/msg/CableState").encode())
        cid = mw.register_channel("/cable_state", "cdpr", sid, {})
        setup = runner.build(params.load_case())
        for k, rep in enumerate(runs["/robot2"].reports):
            mw.add_message(cid, log_time=k, publish_time=k,
                           data=serialize_message(common.cable_state_msg(rep, setup.model)))
        mw.finish()
    data = g.read_bytes()
    g.write_bytes(data[: len(data) // 2])
    code, out, err = _run([str(g)], capsys)
    assert code == 2
    assert "truncated" in err and "before its first complete chunk" in err and "not a cdpr_monitor bag" not in err
