"""bagio: rosbag2-layout MCAP writing, tolerant reading, recovery (no ROS graph needed)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import yaml

from cdpr_monitor import bagio
from helpers.bags import write as _write


def test_typestore_and_schema_text() -> None:
    store = bagio.typestore()
    assert "cdpr_msgs/msg/CableState" in store.types
    text = bagio.msgdef("cdpr_msgs/msg/CableState")
    # full definition: own fields, constants and the dependencies in rosbag2's MSG: sections
    assert "uint8 GAP=5" in text and "float64[12] attachment_box_half_width" in text
    assert "MSG: geometry_msgs/Pose" in text and "MSG: std_msgs/Header" in text


def test_write_split_and_read_back(tmp_path: Path) -> None:
    bag = tmp_path / "b"
    w = _write(bag, 300, chunk_size=4096, max_file_size=3000)
    meta_open = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta_open["storage_identifier"] == "mcap"  # provisional metadata exists while writing
    w.close()
    files = sorted(p.name for p in bag.glob("*.mcap"))
    assert len(files) >= 2, files
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["message_count"] == 300
    assert meta["relative_file_paths"] == [f"b_{i}.mcap" for i in range(len(files))]
    assert sum(f["message_count"] for f in meta["files"]) == 300
    assert meta["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"][0]["depth"] == 1000
    ros = bagio.read_rosbags(bag)
    mc = bagio.read_mcap(bag)
    assert [m.sequence for _, _, m in ros] == list(range(300)) == [m.sequence for _, _, m in mc]
    assert all(np.array_equal(a.length, b.length) for (_, _, a), (_, _, b) in zip(ros, mc))


def test_split_by_duration(tmp_path: Path) -> None:
    w = _write(tmp_path / "d", 100, max_file_duration=20_000_000)  # 20 ms of log time per file
    w.close()
    assert len(list((tmp_path / "d").glob("*.mcap"))) == 5


def test_cut_file_is_readable_and_recoverable(tmp_path: Path) -> None:
    bag = tmp_path / "cut"
    w = _write(bag, 400, chunk_size=2048)
    w.close()
    mfile = bag / "cut_0.mcap"
    data = mfile.read_bytes()
    mfile.write_bytes(data[: int(len(data) * 0.6)])  # as if killed mid-write: no summary, no footer
    assert not bagio.is_complete(mfile)
    errors: list[str] = []
    raws = list(bagio.iter_raw(bag, errors))
    assert 50 < len(raws) < 400 and errors
    seqs = [m.sequence for _, _, m in bagio.read_mcap(bag)]
    assert seqs == list(range(len(seqs)))
    notes = bagio.recover(bag)
    assert "rewritten" in notes[0]
    assert bagio.is_complete(mfile)
    ros = bagio.read_rosbags(bag)
    assert [m.sequence for _, _, m in ros] == seqs
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == len(seqs)
    assert os.path.getsize(mfile) > 0
