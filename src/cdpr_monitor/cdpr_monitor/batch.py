"""Batches of inputs run as tasks on dask.distributed: one table, one row per input.

``cdpr-monitor check``, ``cdpr-monitor analyze --recertify`` and the sweep
(``python -m cdpr_tools.sweep --workers N``) take many inputs (files, globs, a table of cases)
and run each as one task (:class:`Task`) on a Dask cluster: by default an embedded
``LocalCluster`` with one worker process per core (one thread each: the certifier is
CPU-bound Python and numba), or the scheduler at ``tcp://HOST:PORT`` (``--scheduler``, or
Dask's configuration key ``scheduler-address``, e.g. ``DASK_SCHEDULER_ADDRESS``). A worker
needs only this package (and ``cdpr_tools`` for the sweep) and the input files at the same
paths (a shared file system).

Every task runs :func:`run_task`: a plain, picklable, ROS-free function that imports the task's
runner (``"module:function"``) on the worker, runs it on the task's payload and returns one row
(:data:`COLUMNS`): ``verdict``, ``changes`` (``certified_changes`` of them certified),
``segments``, ``certified_share`` (FEASIBLE or NEAR_TAUT segments over all), ``detail`` (why
not certified, or what failed), the task's ``wall_seconds`` and ``cpu_seconds``, the worker and
process that ran it. A task that raises (a malformed input) gives a row with ``status`` "error"
and the exception; a task whose worker died (killed, out of memory) is run again by Dask on
another worker (up to ``distributed.scheduler.allowed-failures`` times, default 3; then a row
with status "lost"); ``attempts`` counts the runs. The table is sorted by input (``index``), so
it is the same whatever the number of workers, the timing and placement columns aside
(:data:`VOLATILE`).

The table is written as CSV, JSON or Parquet (by the output's suffix). While the batch runs,
each finished row is appended to a journal beside it (``OUT.partial.jsonl``): after Ctrl-C or a
crash the rows done are kept, and a rerun with the same output skips every row already done
with the same inputs (``fingerprint``: the task's options and its files' contents); rows that
failed are run again.

This module imports dask only when a batch runs: the certifying library never imports it.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import importlib
import json
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = [
    "COLUMNS",
    "VOLATILE",
    "BatchError",
    "BatchResult",
    "Task",
    "case_files",
    "check_task",
    "file_fingerprint",
    "read_table",
    "recertify_task",
    "run_batch",
    "run_task",
    "write_table",
]

# the table's columns, in order, with their types (None allowed where a row has no value)
COLUMNS: dict[str, type] = {
    "index": int,  # position of the input in the batch (the table's order)
    "input": str,  # the input as given (a path, a case of a table, a sweep run)
    "kind": str,  # check, recertify, sweep
    "status": str,  # ok (the task ran to its end), error (it raised: e.g. a malformed input), lost
    # check: CERTIFIED / NOT_CERTIFIED / QUASI_STATIC_END; recertify: SAME / DIFFERENT; sweep: AGREE / DISAGREE
    "verdict": str,
    "changes": int,  # configuration changes
    "certified_changes": int,  # of them certified
    "segments": int,  # winch segments certified or tried
    "certified_share": float,  # FEASIBLE or NEAR_TAUT segments / segments
    "detail": str,  # the first uncertified segment or change and why; the error of a failed row
    "wall_seconds": float,  # the task's wall time on its worker, s
    "cpu_seconds": float,  # the task's CPU time (time.process_time of the worker process), s
    "attempts": int,  # runs of the task (> 1: its worker died while it ran, and Dask ran it again)
    "worker": str,  # the Dask worker's address
    "pid": int,  # the worker's process id
    "fingerprint": str,  # sha256 of the task's options and the contents of the files they name
    "figures": str,  # further figures of the kind, as a JSON object
}
# columns that depend on where and how fast the task ran, not on the input
VOLATILE = ("wall_seconds", "cpu_seconds", "attempts", "worker", "pid")
FORMATS = {".csv": "csv", ".json": "json", ".parquet": "parquet"}
CERTIFIED_STATUSES = ("FEASIBLE", "NEAR_TAUT")


class BatchError(ValueError):
    """A batch that cannot start: bad output path or format, no inputs, no scheduler."""


@dataclass(frozen=True)
class Task:
    """One input of a batch: ``index`` (its row), ``input`` (its name), ``kind``, ``runner``
    (``"module:function"``, called on the worker with ``payload``, returns the row's figures)
    and ``fingerprint`` (what makes a row of an earlier run reusable)."""

    index: int
    input: str
    kind: str
    runner: str
    payload: Any
    fingerprint: str


@dataclass(frozen=True)
class BatchResult:
    """``rows`` (one per task, by index), ``ran`` (run now), ``reused`` (taken from the
    earlier run), ``interrupted`` (Ctrl-C: ``rows`` holds only the rows done), ``workers``
    (at the start), ``wall`` (s)."""

    rows: tuple[dict[str, Any], ...]
    ran: int
    reused: int
    interrupted: bool
    workers: int
    wall: float


# --------------------------------------------------------------------------- fingerprints


CASE_FILES = ("robot", "controller", "trajectory", "tracker")


def case_files(case: str | Path | None) -> dict[str, str]:
    """The files a case file names (robot, controller, trajectory, tracker), as absolute paths
    keyed ``case.robot`` ...; ``None``: the packaged default case; nothing for a file that does
    not read as a case (the task reports it)."""
    from .params import DEFAULT_CASE_FILE, default_params_dir

    try:
        import yaml

        path = Path(case) if case is not None else default_params_dir() / DEFAULT_CASE_FILE
        sec = (yaml.safe_load(path.read_text()) or {}).get("case") or {}
        out = {"case": str(path.resolve())}
        for key in CASE_FILES:
            if isinstance(sec.get(key), str):
                out[f"case.{key}"] = str((path.parent / sec[key]).resolve())
        return out
    except Exception:  # (a malformed case: its row says why)
        return {}


def file_fingerprint(options: Mapping[str, Any]) -> str:
    """sha256 over ``options`` (JSON) and the contents of every option that names an existing
    file (a bag folder: its files), so that a changed input or model file is run again. Give the
    files of a case with :func:`case_files`."""
    h = hashlib.sha256(json.dumps(options, sort_keys=True, default=str).encode())
    for key in sorted(options):
        value = options[key]
        if not isinstance(value, str) or not value:
            continue
        path = Path(value)
        files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path] if path.is_file() else []
        for p in files:
            h.update(f"\0{key}\0{p.name}\0".encode())
            with p.open("rb") as f:
                while block := f.read(1 << 20):
                    h.update(block)
    return h.hexdigest()


# --------------------------------------------------------------------------- the worker side


def run_task(task: Task) -> dict[str, Any]:
    """Run ``task`` on this process (what every Dask task calls): its runner's figures, or its
    error, as one row of :data:`COLUMNS`. ROS-free; picklable by reference."""
    t0, c0 = time.perf_counter(), time.process_time()
    row: dict[str, Any] = dict.fromkeys(COLUMNS)
    row.update(index=task.index, input=task.input, kind=task.kind, fingerprint=task.fingerprint)
    try:
        module, name = task.runner.split(":")
        figures = dict(getattr(importlib.import_module(module), name)(task.payload))
        row["status"] = "ok"
        extra = {k: figures.pop(k) for k in list(figures) if k not in COLUMNS}
        row.update(figures)
        row["figures"] = json.dumps(extra, sort_keys=True) if extra else None
    except Exception as err:  # a malformed input (any error of the task) is that row's failure
        row["status"] = "error"
        row["detail"] = f"{type(err).__name__}: {err}"
    row["wall_seconds"] = time.perf_counter() - t0
    row["cpu_seconds"] = time.process_time() - c0
    row["pid"] = os.getpid()
    row["worker"] = _worker_address()
    return row


def _worker_address() -> str | None:
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return None


def _share(counts: Iterable[tuple[str, int]]) -> tuple[int, float | None]:
    pairs = list(counts)
    total = sum(n for _, n in pairs)
    good = sum(n for s, n in pairs if s in CERTIFIED_STATUSES)
    return total, (good / total if total else None)


def check_task(options: Mapping[str, Any]) -> dict[str, Any]:
    """The figures of ``cdpr-monitor check`` of one trajectory. ``options``: ``trajectory``
    (file, default the case's), ``params`` (case file), ``robot``, ``controller``, ``tracker``
    (files overriding the case's), ``configuration`` (label or 'none'), ``duration`` (s),
    ``backend``. Raises for a malformed input (the row's error)."""
    from .forecast import AtRest, Outcome, check_trajectory, load_plan, plan_duration
    from .model import Model
    from .params import load_case, load_controller, load_robot, load_tracker, parse_configuration
    from .tracker import TrackerSettings

    case = load_case(options.get("params"))
    robot = load_robot(options["robot"]) if options.get("robot") else case.robot
    controller = load_controller(options["controller"]) if options.get("controller") else case.controller
    tracker = load_tracker(options["tracker"]) if options.get("tracker") else case.tracker
    trajectory, state = load_plan(options.get("trajectory") or case.trajectory.path, robot.n_cables, robot)
    configuration: tuple[int, ...] | None = state.configuration
    label = options.get("configuration")
    if label is not None:
        configuration = None if str(label).lower() == "none" else parse_configuration(str(label), robot.n_cables)
    duration = options.get("duration")
    f = check_trajectory(Model.from_params(robot), controller,
                         TrackerSettings.from_params(tracker, options.get("backend") or "compiled"), trajectory,
                         AtRest(configuration, state.extra_length),
                         plan_duration(trajectory) if duration is None else float(duration))
    segments, share = _share(f.status_counts)
    v = f.verdict
    return {"verdict": v.outcome.name, "changes": len(f.changes),
            "certified_changes": sum(c.event.certified for c in f.changes), "segments": segments,
            "certified_share": share, "detail": "" if v.outcome == Outcome.CERTIFIED else v.reason,
            "status_counts": dict(f.status_counts), "checked": f.checked,
            "uncertified_segments": v.uncertified_segments}


def recertify_task(options: Mapping[str, Any]) -> dict[str, Any]:
    """The figures of ``cdpr-monitor analyze --recertify`` of one bag. ``options``: ``bag``,
    ``params`` (case file), ``initial`` (label), ``namespace``. A bag of several robot
    namespaces (and no ``namespace``): each re-certified, the figures added up. The certified
    share is that of the recorded verdicts, which the recomputed ones equal when the verdict is
    SAME (the status of every segment is compared)."""
    from .analysis import read_bag, recertify, robot_namespaces, summarize

    bag, namespace = options["bag"], options.get("namespace")
    rec = read_bag(bag, namespace)
    spaces: list[str | None] = [namespace]
    if namespace is None:
        spaces = list(robot_namespaces(rec.topics)) or [None]
    totals = {"changes": 0, "certified_changes": 0, "segments": 0, "good": 0, "recorded": 0}
    diffs: list[str] = []
    for ns in spaces:
        one = rec if len(spaces) == 1 else read_bag(bag, ns)
        r = recertify(one, options.get("params"), options.get("initial"))
        counts = summarize(one)["status_counts"]
        totals["changes"] += r["recomputed_events"]
        totals["certified_changes"] += sum(bool(e.get("certified")) for e in r["events"])
        totals["segments"] += r["recomputed_states"]
        totals["recorded"] += sum(counts.values())
        totals["good"] += sum(n for s, n in counts.items() if s in CERTIFIED_STATUSES)
        diffs += [d if len(spaces) == 1 else f"{ns}: {d}" for d in r["differences"]]
    return {"verdict": "DIFFERENT" if diffs else "SAME", "changes": totals["changes"],
            "certified_changes": totals["certified_changes"], "segments": totals["segments"],
            "certified_share": totals["good"] / totals["recorded"] if totals["recorded"] else None,
            "detail": (f"{len(diffs)} differences, first: {diffs[0]}" if diffs else ""),
            "differences": len(diffs), "truncated": bool(rec.truncated)}


def warm_kernel() -> None:
    """Load (or compile) the compiled kernel in this process, if numba is there."""
    try:
        from . import fastcert, fastrun
    except ImportError:
        return
    fastcert.warm_up()
    fastrun.warm_up()


def _warm_plugin() -> Any:
    """A worker plugin that loads the compiled kernel when a worker (or its replacement)
    starts, so that no task's time holds it (a class made here: dask is imported only when a
    batch runs; cloudpickle sends it by value)."""
    from distributed import WorkerPlugin

    class WarmKernel(WorkerPlugin):
        name = "cdpr-monitor-warm-kernel"

        def setup(self, worker: Any) -> None:
            del worker  # (any worker: the kernel is per process)
            warm_kernel()

    return WarmKernel()


# --------------------------------------------------------------------------- tables


def output_format(path: Path) -> str:
    """``csv``, ``json`` or ``parquet`` by the suffix of ``path``; :class:`BatchError` else."""
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise BatchError(f"{path}: unknown table format {path.suffix!r} (expected .csv, .json or .parquet)")
    return fmt


def _typed(row: Mapping[str, Any]) -> dict[str, Any]:
    """``row`` with exactly the columns of :data:`COLUMNS`, each of its type or None (an empty
    text is None)."""
    out: dict[str, Any] = {}
    for name, kind in COLUMNS.items():
        v = row.get(name)
        if v is None or v == "":  # (CSV cannot tell an empty text from none: both are none)
            out[name] = None
        elif kind is float:
            out[name] = float(v)
        elif kind is int:
            out[name] = int(v)
        else:
            out[name] = str(v)
    return out


def write_table(rows: Sequence[Mapping[str, Any]], path: Path) -> None:
    """Write ``rows`` (:data:`COLUMNS`) to ``path`` as CSV, JSON (a list of objects) or Parquet,
    by its suffix; atomically (a temporary file renamed)."""
    fmt = output_format(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    typed = [_typed(r) for r in rows]
    if fmt == "csv":
        with tmp.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(COLUMNS))
            w.writeheader()
            for r in typed:
                w.writerow({k: ("" if v is None else repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    elif fmt == "json":
        tmp.write_text(json.dumps(typed, indent=1, allow_nan=True) + "\n")
    else:
        import pyarrow as pa
        import pyarrow.parquet as pq

        types = {int: pa.int64(), float: pa.float64(), str: pa.string()}
        schema = pa.schema([(k, types[t]) for k, t in COLUMNS.items()])
        pq.write_table(pa.Table.from_pylist(typed, schema=schema), tmp)
    os.replace(tmp, path)


def read_table(path: Path) -> list[dict[str, Any]]:
    """The rows of a table :func:`write_table` wrote (typed as :data:`COLUMNS`)."""
    fmt = output_format(path)
    if fmt == "csv":
        with path.open(newline="") as f:
            return [_typed(r) for r in csv.DictReader(f)]
    if fmt == "json":
        return [_typed(r) for r in json.loads(path.read_text())]
    import pyarrow.parquet as pq

    return [_typed(r) for r in pq.read_table(path).to_pylist()]


def journal_path(out: Path) -> Path:
    """The journal of the rows finished while a batch writing ``out`` runs."""
    return out.with_name(out.name + ".partial.jsonl")


def _earlier_rows(out: Path) -> dict[str, dict[str, Any]]:
    """Rows of an earlier run (its table, then its journal), by fingerprint; unreadable
    leftovers (a cut last journal line) are ignored."""
    rows: dict[str, dict[str, Any]] = {}
    if out.exists():
        try:
            for r in read_table(out):
                rows[r["fingerprint"]] = r
        except Exception as err:  # a table of another tool: refuse rather than overwrite it
            raise BatchError(f"{out}: exists and is not a batch table ({type(err).__name__}: {err}); "
                             "remove it or choose another output") from None
    jp = journal_path(out)
    if jp.exists():
        for line in jp.read_text().splitlines():
            try:
                r = _typed(json.loads(line))
            except (ValueError, TypeError):
                continue
            rows[str(r["fingerprint"])] = r
    return rows


# --------------------------------------------------------------------------- the driver


def default_workers() -> int:
    """One worker process per core this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # (not on Linux)
        return max(1, os.cpu_count() or 1)


@dataclass
class _Progress:
    bar: Any = None
    done: int = 0
    lines: list[str] = field(default_factory=list)

    def update(self, row: Mapping[str, Any]) -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix_str(f"{row['input']}: {row['verdict'] or row['status']}", refresh=False)


def _client(scheduler: str | None, workers: int | None) -> tuple[Any, Any]:
    """(client, cluster or None): the scheduler at ``scheduler``, else Dask's configured
    ``scheduler-address``, else an embedded LocalCluster of ``workers`` processes."""
    import dask
    from distributed import Client, LocalCluster

    address = scheduler or dask.config.get("scheduler-address", None)
    if address:
        try:
            return Client(address, timeout=dask.config.get("distributed.comm.timeouts.connect", "30s")), None
        except (OSError, TimeoutError) as err:
            raise BatchError(f"scheduler {address}: cannot connect: {err}") from None
    n = workers or default_workers()
    # the worker processes start with SIGINT ignored (they inherit it): a Ctrl-C in the terminal
    # (the whole process group) stops the driver, which closes them, without a traceback from each
    ignore = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if ignore else None
    # worker-saturation 1.0: the scheduler hands a worker its next task only when its one thread
    # is free (Dask's default 1.1 gives a one-thread worker two, so a task can wait behind a
    # long one while the other worker is idle)
    try:
        with dask.config.set({"distributed.scheduler.worker-saturation": 1.0}):
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                   silence_logs=40)
    finally:
        if ignore:
            signal.signal(signal.SIGINT, previous)
    return Client(cluster), cluster


def _attempts(client: Any, keys: Sequence[str]) -> dict[str, int]:
    """Runs of each finished task: 1 + the times a worker died while it ran (the scheduler's
    ``TaskState.suspicious``)."""

    def suspicious(dask_scheduler: Any, keys: Sequence[str]) -> dict[str, int]:
        out = {}
        for k in keys:
            ts = dask_scheduler.tasks.get(k)
            out[k] = int(getattr(ts, "suspicious", 0) or 0) if ts is not None else 0
        return out

    try:
        counts = client.run_on_scheduler(suspicious, keys=list(keys))
    except Exception:  # (a scheduler that refuses run_on_scheduler: attempts unknown)
        return {}
    return {k: 1 + int(v) for k, v in counts.items()}


FLUSH_PERIOD = 1.0  # s between two writes of the finished rows to the journal (at most)
POLL_PERIOD = 0.02  # s between two looks for finished tasks when none was ready


def _flush(client: Any, held: list[tuple[Any, dict[str, Any]]], by_key: Mapping[str, Task],
           done: dict[int, dict[str, Any]], journal: Any, prog: _Progress,
           on_row: Callable[[Mapping[str, Any]], None] | None) -> None:
    """The ``held`` rows, with their attempts, into ``done`` and the journal; their futures released."""
    if not held:
        return
    attempts = _attempts(client, [f.key for f, row in held if row["status"] != "lost"])
    for f, row in held:
        if row["status"] != "lost":
            row["attempts"] = attempts.get(f.key)
        row = done[by_key[f.key].index] = _typed(row)
        if journal is not None:
            journal.write(json.dumps(row) + "\n")
        prog.update(row)
        if on_row is not None:
            on_row(row)
    if journal is not None:
        journal.flush()
    client.cancel([f for f, _ in held])  # (release: the results are no longer needed on the workers)
    held.clear()


def _exception_of(result: Any, status: str) -> BaseException:
    """The exception of a failed future's ``result`` as ``as_completed(raise_errors=False)``
    gives it: the exception, or (type, exception, traceback)."""
    if isinstance(result, BaseException):
        return result
    if isinstance(result, tuple) and len(result) == 3 and isinstance(result[1], BaseException):
        return result[1]
    return RuntimeError(f"task {status}")


def _lost_row(task: Task, err: BaseException) -> dict[str, Any]:
    row: dict[str, Any] = dict.fromkeys(COLUMNS)
    row.update(index=task.index, input=task.input, kind=task.kind, fingerprint=task.fingerprint,
               status="lost", detail=f"{type(err).__name__}: {err}")
    return row


def run_batch(tasks: Sequence[Task], out: Path | None = None, *, workers: int | None = None,
              scheduler: str | None = None, restart: bool = False, progress: bool | None = None,
              worker_function: Callable[[Task], dict[str, Any]] = run_task,
              on_row: Callable[[Mapping[str, Any]], None] | None = None, client: Any = None) -> BatchResult:
    """Run ``tasks`` on a Dask cluster (see the module doc) and return their rows by index.

    ``out``: the table to write (CSV/JSON/Parquet by suffix; None: not written, not resumable);
    rows of an earlier run into ``out`` with the same fingerprint and status "ok" are reused
    unless ``restart``. ``workers``: processes of the embedded LocalCluster (default: one per
    core); ``scheduler``: ``tcp://HOST:PORT`` of a running one (default: Dask's configuration,
    else the LocalCluster). ``progress``: a progress bar on stderr (None: when stderr is a
    terminal). ``worker_function``: what each task runs (a picklable function; default
    :func:`run_task`). ``client``: a ``distributed.Client`` to use (and leave open) instead.
    Ctrl-C stops the batch: the rows done are written and kept (``interrupted``), the cluster
    is closed.
    """
    if out is not None:
        output_format(out)
    if len({t.index for t in tasks}) != len(tasks):
        raise BatchError("tasks: indices not unique")
    t0 = time.perf_counter()
    earlier = {} if restart or out is None else _earlier_rows(out)
    done: dict[int, dict[str, Any]] = {}
    for t in tasks:
        r = earlier.get(t.fingerprint)
        if r is not None and r["status"] == "ok":
            done[t.index] = _typed({**r, "index": t.index, "input": t.input})
    reused = len(done)
    todo = [t for t in tasks if t.index not in done]
    journal = None
    if out is not None:
        jp = journal_path(out)
        try:
            jp.parent.mkdir(parents=True, exist_ok=True)
            journal = jp.open("w")
        except OSError as err:
            raise BatchError(f"{out}: cannot write beside it: {err.strerror or err}") from None
        for r in done.values():  # the reused rows first: the journal alone holds the whole batch
            journal.write(json.dumps(_typed(r)) + "\n")
        journal.flush()
    interrupted = False
    n_workers = 0
    prog = _Progress()
    try:
        if todo:
            from tqdm import tqdm

            prog.bar = tqdm(total=len(tasks), initial=reused, unit="input", file=sys.stderr, dynamic_ncols=True,
                            disable=(None if progress is None else not progress), desc="batch")
            try:
                connection = (client, None, False) if client is not None else (*_client(scheduler, workers), True)
            except KeyboardInterrupt:  # (while the local cluster starts)
                interrupted = True
            else:
                interrupted, n_workers = _drive(todo, done, worker_function, connection, journal, prog, on_row)
    finally:
        if prog.bar is not None:
            prog.bar.close()
        rows = tuple(done[i] for i in sorted(done))
        if journal is not None:
            journal.close()
        if out is not None:
            write_table(rows, out)
            if not interrupted:
                journal_path(out).unlink(missing_ok=True)
    return BatchResult(rows, len(rows) - reused, reused, interrupted, n_workers, time.perf_counter() - t0)


def _drive(todo: Sequence[Task], done: dict[int, dict[str, Any]], worker_function: Callable[[Task], dict[str, Any]],
           connection: tuple[Any, Any, bool], journal: Any, prog: _Progress,
           on_row: Callable[[Mapping[str, Any]], None] | None) -> tuple[bool, int]:
    """Submit ``todo`` to ``connection`` (client, cluster or None, whether to close the client at
    the end: not a client of the caller's), gather each row into ``done`` as it finishes; (interrupted,
    workers)."""
    from distributed import as_completed

    client, cluster, owned = connection
    futures: list[Any] = []
    try:
        try:
            client.register_plugin(_warm_plugin())
        except Exception as err:  # (warm-up is an optimisation: a task loads the kernel itself)
            print(f"cdpr-monitor batch: kernel warm-up not installed on the workers: {err}", file=sys.stderr)
        n_workers = len(client.scheduler_info().get("workers", {}))
        by_key: dict[str, Task] = {}
        for t in todo:
            # pure=False: a rerun of the same input in one session is a new task, not a cached one
            f = client.submit(worker_function, t, key=f"cdpr-batch-{t.index}-{t.fingerprint[:16]}-{time.time_ns()}",
                              pure=False, retries=0)
            by_key[f.key] = t
            futures.append(f)
        # the results come with the completions (no fetch per row), as many at once as have
        # finished; the rows are kept (their futures held, so that the scheduler still knows how
        # often each task was involved in a worker's death) and flushed at most every
        # FLUSH_PERIOD s: one scheduler round trip for many rows
        ac = as_completed(futures, with_results=True, raise_errors=False)
        held: list[tuple[Any, dict[str, Any]]] = []
        last = time.monotonic()
        try:
            while not (ac.is_empty() and not held):
                group = ac.next_batch(block=False) if not ac.is_empty() else []
                for f, result in group:
                    task = by_key[f.key]
                    # not finished: KilledWorker (its worker died on every try), or cancelled
                    row = dict(result) if f.status == "finished" else _lost_row(task, _exception_of(result, f.status))
                    held.append((f, row))
                if held and (ac.is_empty() or time.monotonic() - last >= FLUSH_PERIOD):
                    _flush(client, held, by_key, done, journal, prog, on_row)
                    last = time.monotonic()
                if not group:
                    time.sleep(POLL_PERIOD)
        finally:  # (a Ctrl-C too: the rows finished are kept)
            with contextlib.suppress(Exception):
                _flush(client, held, by_key, done, journal, prog, on_row)
        return False, n_workers
    except KeyboardInterrupt:
        print(f"\ncdpr-monitor batch: interrupted: {len(done)} rows done, kept (rerun with the same output "
              "to do the rest)", file=sys.stderr)
        return True, 0
    finally:
        with contextlib.suppress(Exception):  # (the client may already be closing after a Ctrl-C)
            client.cancel([f for f in futures if not f.done()])
        if owned:
            client.close()
        if cluster is not None:
            cluster.close()


def summary_line(result: BatchResult) -> str:
    """One line: rows by status and verdict, reused rows, wall time."""
    counts: dict[str, int] = {}
    for r in result.rows:
        k = r["verdict"] if r["status"] == "ok" else r["status"].upper()
        counts[k] = counts.get(k, 0) + 1
    what = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    return (f"{len(result.rows)} rows ({what}); {result.ran} run, {result.reused} reused from the earlier run; "
            f"{result.wall:.1f} s wall" + ("; INTERRUPTED" if result.interrupted else ""))


def text_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The rows as a fixed-width text table (input, status, verdict, changes, share, time, detail)."""
    lines = [f"{'input':<40} {'status':<6} {'verdict':<16} {'changes':>9} {'certified':>9} {'wall s':>8}  detail"]
    for r in rows:
        share = "" if r["certified_share"] is None else f"{100 * r['certified_share']:.1f} %"
        ch = "" if r["changes"] is None else f"{r['certified_changes']}/{r['changes']}"
        wall = "" if r["wall_seconds"] is None or not math.isfinite(r["wall_seconds"]) else f"{r['wall_seconds']:.2f}"
        lines.append(f"{r['input']:<40} {r['status']:<6} {r['verdict'] or '-':<16} {ch:>9} {share:>9} {wall:>8}  "
                     f"{r['detail'] or ''}")
    return "\n".join(lines)
