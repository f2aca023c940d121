"""Batches on dask.distributed (cdpr_monitor.batch, issue 23 item 1): ``check`` and ``analyze
--recertify`` of many inputs as tasks on a real local cluster of worker processes, one table
(CSV/JSON/Parquet) with one row per input, the same whatever the number of workers, resumable;
the library never imports dask. (Faults in the batch: test_batch_faults.py.)"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from cdpr_monitor import batch
from cdpr_monitor.cli import main

REPO = Path(__file__).resolve().parents[2]
PARAMS = REPO / "params"
BAG = REPO / "bags" / "sample_paper_0.2s"
DURATION = "0.1"  # s of each plan: a short batch


def _stable(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{k: v for k, v in r.items() if k not in batch.VOLATILE} for r in rows]


def test_tables_round_trip_in_every_format(tmp_path: Path) -> None:
    rows = [dict.fromkeys(batch.COLUMNS) | {"index": 0, "input": "a, \"b\".yaml", "kind": "check", "status": "ok",
                                            "verdict": "CERTIFIED", "changes": 3, "certified_share": 0.1 + 0.2,
                                            "wall_seconds": 1e-300, "figures": json.dumps({"x": [1, 2]})},
            dict.fromkeys(batch.COLUMNS) | {"index": 1, "input": "bad.yaml", "kind": "check", "status": "error",
                                            "detail": "ParamsError: bad.yaml: line 2\nnot YAML"}]
    for suffix in (".csv", ".json", ".parquet"):
        out = tmp_path / f"t{suffix}"
        batch.write_table(rows, out)
        assert batch.read_table(out) == rows, suffix  # floats bit for bit, None kept, text quoted
    with pytest.raises(batch.BatchError, match="unknown table format"):
        batch.write_table(rows, tmp_path / "t.xlsx")


def test_the_library_does_not_import_dask() -> None:
    probe = ("import sys, cdpr_monitor, cdpr_monitor.cli, cdpr_monitor.batch, cdpr_monitor.records, "
             "cdpr_monitor.forecast, cdpr_monitor.analysis, cdpr_monitor.runner, cdpr_monitor.tracker\n"
             "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed', 'pyarrow', 'tqdm')))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=300)
    assert out.stdout.strip() == "[]"


def _check_row(trajectory: Path) -> dict[str, Any]:
    """The figures of one ``cdpr-monitor check --json`` run (not the batch)."""
    from contextlib import redirect_stdout
    from io import StringIO

    buf = StringIO()
    with redirect_stdout(buf):
        main(["check", str(trajectory), "--duration", DURATION, "--json"])
    return dict(json.loads(buf.getvalue()))


def test_check_batch_one_table_the_same_with_one_and_two_workers(tmp_path: Path, capsys: Any) -> None:
    plans = tmp_path / "plans"
    plans.mkdir()
    for name in ("trajectory_circle.yaml", "trajectory_figure_eight.yaml", "trajectory_figure_eight.csv",
                 "trajectory_pick_place.yaml"):
        shutil.copy(PARAMS / name, plans / name)
    one, two = tmp_path / "one.csv", tmp_path / "two.parquet"
    args = ["check", str(plans / "*.yaml"), "--params", str(PARAMS / "paper_case.yaml"), "--duration", DURATION,
            "--no-progress"]
    assert main([*args, "--workers", "1", "--out", str(one)]) in (0, 1)
    assert main([*args, "--workers", "2", "--out", str(two)]) in (0, 1)
    rows1, rows2 = batch.read_table(one), batch.read_table(two)
    names = sorted(str(p) for p in plans.glob("*.yaml"))
    assert [r["input"] for r in rows1] == names  # one row per input, in the glob's order
    assert _stable(rows1) == _stable(rows2)
    assert all(r["status"] == "ok" and r["worker"] and r["pid"] for r in rows1 + rows2)
    for r in rows1:
        single = _check_row(Path(r["input"]))
        assert r["verdict"] == single["outcome"]
        assert r["changes"] == len(single["changes"])
        assert r["certified_changes"] == sum(c["certified"] for c in single["changes"])
        assert r["segments"] == single["segments"] == round(float(DURATION) / 1e-3)
        bad = single["verdict"]["uncertified_segments"]
        assert math.isclose(r["certified_share"], 1 - bad / single["segments"])
        assert r["wall_seconds"] > 0 and r["cpu_seconds"] > 0 and r["attempts"] == 1
    # a rerun into the same table skips every row done (same fingerprints)
    capsys.readouterr()
    assert main([*args, "--workers", "1", "--out", str(one)]) in (0, 1)
    assert f"0 run, {len(names)} reused" in capsys.readouterr().out
    assert batch.read_table(one) == rows1
    # a changed input is run again, the others reused
    changed = plans / "trajectory_circle.yaml"
    changed.write_text(changed.read_text() + "\n# edited\n")
    assert main([*args, "--workers", "1", "--out", str(one)]) in (0, 1)
    assert f"1 run, {len(names) - 1} reused" in capsys.readouterr().out
    assert not batch.journal_path(one).exists()


def test_check_batch_from_a_table_of_cases(tmp_path: Path, capsys: Any) -> None:
    table = tmp_path / "cases.csv"
    rel = os.path.relpath(PARAMS, tmp_path)
    table.write_text("name,trajectory,params,duration,configuration\n"
                     f"circle,{rel}/trajectory_circle.yaml,{rel}/paper_case.yaml,0.05,\n"
                     f"circle acquired,{rel}/trajectory_circle.yaml,,0.05,none\n"
                     f"hex6,,{rel}/case_hex6.yaml,0.05,\n")
    code = main(["check", "--cases", str(table), "--workers", "1", "--json", "--no-progress"])
    rows = json.loads(capsys.readouterr().out)
    assert [r["input"] for r in rows] == ["circle", "circle acquired", "hex6"]
    assert all(r["status"] == "ok" and r["segments"] == 50 for r in rows), rows
    assert code == (0 if all(r["verdict"] == "CERTIFIED" for r in rows) else 1)
    with pytest.raises(SystemExit):
        main(["check", "--cases", str(tmp_path / "missing.csv")])
    capsys.readouterr()
    (tmp_path / "ro").mkdir(mode=0o500)
    if not os.access(tmp_path / "ro", os.W_OK):  # (root may write anywhere)
        assert main(["check", "--cases", str(table), "--out", str(tmp_path / "ro" / "t.csv")]) == 2
        assert "cannot write" in capsys.readouterr().err
    assert main(["check", "--cases", str(table), "--out", str(tmp_path / "t.xlsx")]) == 2
    assert "unknown table format" in capsys.readouterr().err


def test_recertify_batch_of_bags(tmp_path: Path, capsys: Any) -> None:
    bags = tmp_path / "bags"
    bags.mkdir()
    shutil.copytree(BAG, bags / "a")
    shutil.copytree(BAG, bags / "b")
    out = tmp_path / "recertified.json"
    code = main(["analyze", "--recertify", str(bags / "*"), "--workers", "1", "--out", str(out), "--no-progress"])
    rows = batch.read_table(out)
    assert code == 0, rows
    assert [Path(r["input"]).name for r in rows] == ["a", "b"]
    for r in rows:
        assert r["status"] == "ok" and r["verdict"] == "SAME", r
        assert r["segments"] == 200 and 0 < r["certified_share"] <= 1
    assert _stable(rows)[0] | {"input": "", "index": 0, "fingerprint": ""} == \
        _stable(rows)[1] | {"input": "", "index": 0, "fingerprint": ""}
    # one bag without batch options is still the ordinary analysis
    capsys.readouterr()
    assert main(["analyze", str(bags / "a"), "--json"]) == 0
    assert "time_in_configuration" in json.loads(capsys.readouterr().out)
    # several bags without --recertify: refused
    assert main(["analyze", str(bags / "a"), str(bags / "b")]) == 2


def test_sweep_batch_gives_the_figures_of_the_sequential_sweep(tmp_path: Path, capsys: Any) -> None:
    from cdpr_tools import sweep

    opts = ["--trajectories", "2", "--duration", "0.02", "--samples", "2", "--enumerate-every", "0", "--seed", "5"]
    out = tmp_path / "sweep.csv"
    assert sweep.main([*opts, "--workers", "1", "--out", str(out), "--no-progress"]) == 0
    rows = batch.read_table(out)
    files = [PARAMS / "cogiro.yaml", PARAMS / "robot_6cable.yaml"]
    for r, spec in zip(rows, sweep.sweep_specs(files, 2, 0.02, seed=5), strict=True):
        one = sweep.run_one(spec, samples_per_segment=2, seed=5 * 1000 + spec.index)
        figures = json.loads(r["figures"])
        assert figures["run"] == spec.describe()
        assert (r["segments"], r["changes"], r["certified_changes"]) == (one.segments, one.events, one.certified_events)
        assert (figures["samples"], figures["disagreements"]) == (one.samples, len(one.disagreements))
        assert r["verdict"] == ("DISAGREE" if one.disagreements else "AGREE")
    assert f"{len(rows)} rows" in capsys.readouterr().out


def test_a_running_scheduler_by_option_and_by_dask_configuration(tmp_path: Path, capsys: Any) -> None:
    import dask
    from distributed import LocalCluster

    plan = str(PARAMS / "trajectory_circle.yaml")
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        assert main(["check", plan, "--duration", "0.02", "--scheduler", address, "--json"]) == 0
        by_option = json.loads(capsys.readouterr().out)
        with dask.config.set({"scheduler-address": address}):
            assert main(["check", plan, "--duration", "0.02", "--out", str(tmp_path / "t.csv")]) == 0
        by_config = batch.read_table(tmp_path / "t.csv")
        workers = set(cluster.scheduler_info["workers"])
    assert [r["worker"] for r in by_option] == [r["worker"] for r in by_config] and by_config[0]["worker"] in workers
    assert _stable(by_option) == _stable(by_config) and by_config[0]["verdict"] == "CERTIFIED"
    capsys.readouterr()
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        assert main(["check", plan, "--duration", "0.02", "--scheduler", "tcp://127.0.0.1:9"]) == 2
    assert "scheduler tcp://127.0.0.1:9: cannot connect" in capsys.readouterr().err
