"""Faults in a batch (cdpr_monitor.batch, issue 23 item 2), on a real local cluster of two worker
processes: a worker SIGKILLed while it runs a task, a task whose segments hit the tracker's work
bound, a malformed input, and Ctrl-C. The batch finishes, the killed task is run again on
another process, no row is lost or counted twice, and the table says which rows failed and why;
an interrupted batch keeps the rows done and its rerun does only the rest.

No timing: each test waits for conditions (a marker file written by the task when it starts,
rows in the journal), and the task to be killed or interrupted waits, after its marker, for a
release file that the test writes only once it has killed the worker or interrupted the batch."""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from cdpr_monitor import batch
from cdpr_monitor.batch import Task, case_files, check_task, file_fingerprint

REPO = Path(__file__).resolve().parents[2]
PARAMS = REPO / "params"
GATED = "gated"  # the input whose task waits for the release file
LIMIT = 300.0  # s: bounds a failure only (a gate nobody opens, a marker never written)


def gated_task(task: Task) -> dict[str, Any]:
    """The batch's worker function, except that every run of the task named GATED first writes
    ``<markers>/<pid>.started`` and then waits for ``<markers>/release``."""
    if task.input == GATED:
        markers = Path(task.payload["markers"])
        # written under another name, then renamed: a reader never sees an empty marker
        tmp = markers / f"{os.getpid()}.writing"
        tmp.write_text(str(os.getpid()))
        os.replace(tmp, markers / f"{os.getpid()}.started")
        deadline = time.monotonic() + LIMIT
        while not (markers / "release").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
    return batch.run_task(task)


def _wait(what: str, cond: Callable[[], Any]) -> Any:
    deadline = time.monotonic() + LIMIT
    while time.monotonic() < deadline:
        got = cond()
        if got:
            return got
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def _task(index: int, name: str, **options: Any) -> Task:
    opts = {"params": str(PARAMS / "paper_case.yaml"), "trajectory": str(PARAMS / "trajectory_circle.yaml"),
            "duration": 0.05, **options}
    return Task(index, name, "check", f"{check_task.__module__}:{check_task.__name__}", opts,
                file_fingerprint({**opts, **case_files(opts["params"])}))


def _inputs(tmp_path: Path) -> list[Task]:
    markers = tmp_path / "markers"
    markers.mkdir()
    bad = tmp_path / "malformed.yaml"
    bad.write_text("trajectory:\n  kind: circle\n  radius: [not, a, number\n")
    bound = tmp_path / "tracker_work_bound.yaml"
    bound.write_text((PARAMS / "tracker.yaml").read_text().replace("max_certifications: 1000",
                                                                  "max_certifications: 1"))
    return [_task(0, "plain"), _task(1, GATED, markers=str(markers)), _task(2, "malformed", trajectory=str(bad)),
            _task(3, "work bound", tracker=str(bound)), _task(4, "plain again", duration=0.04)]


def test_killed_worker_work_bound_and_malformed_input(tmp_path: Path) -> None:
    tasks = _inputs(tmp_path)
    markers = tmp_path / "markers"
    killed: list[int] = []

    def kill_the_gated_task() -> None:
        started = _wait("the gated task's start", lambda: sorted(markers.glob("*.started")))
        pid = int(started[0].read_text())
        os.kill(pid, signal.SIGKILL)  # the worker process, while the task runs
        killed.append(pid)
        (markers / "release").write_text("")

    killer = threading.Thread(target=kill_the_gated_task, daemon=True)
    killer.start()
    out = tmp_path / "table.csv"
    res = batch.run_batch(tasks, out, workers=2, progress=False, worker_function=gated_task)
    killer.join(LIMIT)
    assert killed, "the gated task never started"
    rows = batch.read_table(out)
    assert rows == list(res.rows) and not res.interrupted
    assert [r["index"] for r in rows] == [0, 1, 2, 3, 4]  # nothing lost, nothing twice
    by = {r["input"]: r for r in rows}
    # the killed task ran again, in another process, and its row counts both runs
    runs = sorted(int(p.read_text()) for p in markers.glob("*.started"))
    assert len(runs) == 2 and killed[0] in runs, runs
    gated = by[GATED]
    assert gated["status"] == "ok" and gated["pid"] != killed[0] and gated["pid"] in runs
    assert gated["attempts"] == 2
    assert gated["verdict"] == by["plain"]["verdict"] == "CERTIFIED"
    assert gated["segments"] == by["plain"]["segments"] == 50
    # the malformed input: a failed row naming the file; the rest of the batch went on
    bad = by["malformed"]
    assert bad["status"] == "error" and "malformed.yaml" in bad["detail"], bad
    assert bad["verdict"] is None and bad["segments"] is None
    # the work bound: the task ends, its row says which segment is not certified and why
    wb = by["work bound"]
    assert wb["status"] == "ok" and wb["verdict"] == "NOT_CERTIFIED", wb
    assert "work bound" in wb["detail"] and wb["certified_share"] < 1
    assert by["plain again"]["status"] == "ok" and by["plain again"]["segments"] == 40
    # the rerun: the rows done are reused, the failed one is run again (and fails again)
    again = batch.run_batch(tasks, out, workers=1, progress=False)
    assert (again.ran, again.reused) == (1, 4)
    assert [r["status"] for r in again.rows] == [r["status"] for r in rows]


@pytest.fixture
def ctrl_c_raises() -> Iterator[None]:
    """Python's own SIGINT handler for the test: a suite started in the background by a
    non-interactive shell runs with SIGINT ignored (as a terminal's Ctrl-C never is), and a
    Ctrl-C sent then would go unheard."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@pytest.mark.usefixtures("ctrl_c_raises")
def test_ctrl_c_keeps_the_rows_done_and_the_rerun_does_the_rest(tmp_path: Path) -> None:
    tasks = _inputs(tmp_path)
    markers = tmp_path / "markers"
    out = tmp_path / "table.parquet"
    journal = batch.journal_path(out)
    main_thread = threading.get_ident()

    def interrupt_when_only_the_gated_task_is_left() -> None:
        _wait("the gated task's start", lambda: list(markers.glob("*.started")))
        _wait("the other rows", lambda: journal.exists() and len(journal.read_text().splitlines()) == len(tasks) - 1)
        signal.pthread_kill(main_thread, signal.SIGINT)  # Ctrl-C

    t = threading.Thread(target=interrupt_when_only_the_gated_task_is_left, daemon=True)
    t.start()
    res = batch.run_batch(tasks, out, workers=2, progress=False, worker_function=gated_task)
    t.join(LIMIT)
    assert res.interrupted
    kept = batch.read_table(out)
    assert [r["input"] for r in kept] == [x.input for x in tasks if x.input != GATED]
    assert journal.exists()  # (kept until a batch ends)
    (markers / "release").write_text("")
    again = batch.run_batch(tasks, out, workers=2, progress=False, worker_function=gated_task)
    assert not again.interrupted
    # the malformed row failed, so it is run again with the gated one; the other three are reused
    assert (again.ran, again.reused) == (2, 3)
    rows = batch.read_table(out)
    assert [r["index"] for r in rows] == [0, 1, 2, 3, 4]
    assert rows[1]["status"] == "ok" and rows[1]["verdict"] == "CERTIFIED"
    assert [r for r in rows if r["input"] != GATED and r["status"] == "ok"] == \
        [r for r in kept if r["status"] == "ok"]
    assert not journal.exists()


def killing_task(task: Task) -> dict[str, Any]:
    """The batch's worker function, except that the task named "dies" kills its own worker
    process every time it runs."""
    if task.input == "dies":
        os.kill(os.getpid(), signal.SIGKILL)
    return batch.run_task(task)


def test_a_task_that_kills_every_worker_is_a_lost_row(tmp_path: Path) -> None:
    import dask

    tasks = [_task(0, "plain", duration=0.02), _task(1, "dies", duration=0.02), _task(2, "plain again", duration=0.03)]
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):  # (the local scheduler: this process)
        res = batch.run_batch(tasks, tmp_path / "t.json", workers=2, progress=False, worker_function=killing_task)
    rows = batch.read_table(tmp_path / "t.json")
    assert [r["index"] for r in rows] == [0, 1, 2] and rows == list(res.rows)
    lost = rows[1]
    assert lost["status"] == "lost" and "KilledWorker" in lost["detail"], lost
    assert lost["verdict"] is None and lost["pid"] is None
    assert [r["status"] for r in (rows[0], rows[2])] == ["ok", "ok"]
    assert (rows[0]["segments"], rows[2]["segments"]) == (20, 30)


def test_a_worker_is_given_a_task_only_when_its_thread_is_free() -> None:
    """The embedded cluster's scheduler queues the tasks (worker-saturation 1.0): with Dask's
    default a one-thread worker holds two, and a task could wait behind a long one (the gated
    task of the test above) while the other worker idles."""
    client, cluster = batch._client(None, 2)
    try:
        assert client.run_on_scheduler(lambda dask_scheduler: dask_scheduler.WORKER_SATURATION) == 1.0
    finally:
        client.close()
        cluster.close()
