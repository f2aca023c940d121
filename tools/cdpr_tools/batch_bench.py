"""Scaling of a batch on dask.distributed (issue 23 item 5): throughput with 1 and 2 workers, and
the engine's own cost per task.

``python -m cdpr_tools.batch_bench [--tasks 12] [--duration 5] [--noop 400]``:

1. the engine's overhead: ``--noop`` tasks that do nothing (the batch's :func:`run_task` around
   a runner returning no figures) through :func:`cdpr_monitor.batch.run_batch` on one worker:
   wall time per task, and the driver's CPU per task; beside it the same tasks run in this
   process without Dask (what :func:`run_task` itself costs);
2. ``--tasks`` copies of ``cdpr-monitor check`` of the paper circle for ``--duration`` s each
   (the same plan, each its own task and row), on a local cluster of 1 then 2 worker processes:
   wall time, throughput (tasks/s), the speedup, the tasks' own wall and CPU seconds (from the
   rows) and the driver's CPU;
3. the machine's own ceiling: the same check tasks run by :func:`run_task` in a pool of 1 then 2
   plain processes (``multiprocessing``, spawned, no Dask): the speedup two independent processes
   get on this machine, which the engine's cannot exceed.

Each part gets a fresh cluster, started (and its workers' kernel loaded) before the clock starts. The figures
are printed, one per line; ``--json`` prints one JSON object instead.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Mapping
from typing import Any

from cdpr_monitor import batch, params


def noop_task(payload: Mapping[str, Any]) -> dict[str, Any]:
    """A runner that does nothing (the engine's cost alone)."""
    del payload
    return {}


def _tasks(n: int, runner: str, kind: str, options: Mapping[str, Any]) -> list[batch.Task]:
    return [batch.Task(i, f"{kind} {i}", kind, runner, dict(options), f"{kind}-{i}") for i in range(n)]


def _timed(tasks: list[batch.Task], workers: int) -> dict[str, Any]:
    """Run ``tasks`` on a local cluster of ``workers`` processes started (and its workers'
    kernel loaded) before the clock starts; wall and CPU of the run alone, the start-up apart."""
    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=40) as cluster, Client(cluster) as client:
        client.run(batch.warm_kernel)
        startup = time.perf_counter() - t0
        t1, c1 = time.perf_counter(), time.process_time()
        res = batch.run_batch(tasks, None, progress=False, client=client)
        wall, cpu = time.perf_counter() - t1, time.process_time() - c1
    rows = res.rows
    assert all(r["status"] == "ok" for r in rows), [r["detail"] for r in rows if r["status"] != "ok"]
    return {"startup_s": startup, "wall": wall, "driver_cpu": cpu, "task_wall": sum(r["wall_seconds"] for r in rows),
            "task_cpu": sum(r["cpu_seconds"] for r in rows), "workers": res.workers,
            "pids": len({r["pid"] for r in rows}), "throughput_tasks_per_s": len(rows) / wall,
            # tasks running at once on average (the tasks' wall times over the batch's)
            "concurrency": sum(r["wall_seconds"] for r in rows) / wall}


def _warm(_i: int) -> int:
    """A pool process's first task: the kernel loaded; its pid."""
    batch.warm_kernel()
    return os.getpid()


def _plain(tasks: list[batch.Task], processes: int) -> dict[str, Any]:
    """Run ``tasks`` by :func:`batch.run_task` in a pool of ``processes`` spawned processes, each
    started and its kernel loaded before the clock starts; wall time and throughput."""
    import multiprocessing

    with multiprocessing.get_context("spawn").Pool(processes) as pool:
        pids: set[int] = set()
        while len(pids) < processes:  # every process up, the kernel loaded in each
            pids |= set(pool.map(_warm, range(4 * processes), chunksize=1))
        t0 = time.perf_counter()
        rows = pool.map(batch.run_task, tasks, chunksize=1)
        wall = time.perf_counter() - t0
    assert all(r["status"] == "ok" for r in rows), [r["detail"] for r in rows if r["status"] != "ok"]
    return {"wall": wall, "throughput_tasks_per_s": len(rows) / wall,
            "task_cpu": sum(r["cpu_seconds"] for r in rows), "task_wall": sum(r["wall_seconds"] for r in rows)}


def measure(n_tasks: int, duration: float, n_noop: int) -> dict[str, Any]:
    """The figures (see the module doc)."""
    import distributed  # (imported before the clock starts: run_task asks it for the worker)

    del distributed
    noop = _tasks(n_noop, f"{__name__}:noop_task", "noop", {})
    c0, t0 = time.process_time(), time.perf_counter()
    for t in noop:
        batch.run_task(t)
    local = (time.perf_counter() - t0) / n_noop
    local_cpu = (time.process_time() - c0) / n_noop
    eng = _timed(noop, 1)
    out: dict[str, Any] = {
        "load_average": os.getloadavg(),
        "cores": batch.default_workers(),
        "noop_tasks": n_noop,
        "run_task_in_process_ms": 1e3 * local,
        "run_task_in_process_cpu_ms": 1e3 * local_cpu,
        "startup_1_worker_s": eng["startup_s"],
        "engine_per_task_ms": 1e3 * eng["wall"] / n_noop,
        "engine_driver_cpu_per_task_ms": 1e3 * eng["driver_cpu"] / n_noop,
    }
    check = _tasks(n_tasks, f"{batch.check_task.__module__}:{batch.check_task.__name__}", "check",
                   {"params": str(params.default_params_dir() / "paper_case.yaml"), "duration": duration})
    for workers in (1, 2):
        out[f"workers_{workers}"] = _timed(check, workers)
    one, two = out["workers_1"], out["workers_2"]
    out["tasks"] = n_tasks
    out["plan_seconds"] = duration
    out["speedup"] = two["throughput_tasks_per_s"] / one["throughput_tasks_per_s"]
    out["task_cpu_s_per_plan_second"] = one["task_cpu"] / (n_tasks * duration)
    for procs in (1, 2):
        out[f"plain_{procs}"] = _plain(check, procs)
    out["plain_speedup"] = out["plain_2"]["throughput_tasks_per_s"] / out["plain_1"]["throughput_tasks_per_s"]
    out["load_average_end"] = os.getloadavg()
    return out


def main(argv: list[str] | None = None) -> int:
    """Command line: measure and print."""
    p = argparse.ArgumentParser(prog="python -m cdpr_tools.batch_bench", description=__doc__.split("\n\n")[0])
    p.add_argument("--tasks", type=int, default=12, help="check tasks per run (default 12)")
    p.add_argument("--duration", type=float, default=5.0, help="plan seconds of each check task (default 5)")
    p.add_argument("--noop", type=int, default=400, help="no-op tasks of the overhead run (default 400)")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    a = p.parse_args(argv)
    f = measure(a.tasks, a.duration, a.noop)
    if a.json:
        json.dump(f, sys.stdout, indent=1)
        print()
        return 0
    la, lb = f["load_average"], f["load_average_end"]
    print(f"machine: {f['cores']} cores, load average {la[0]:.1f} at the start, {lb[0]:.1f} at the end")
    print(f"run_task in this process, no Dask: {f['run_task_in_process_ms']:.3f} ms wall, "
          f"{f['run_task_in_process_cpu_ms']:.3f} ms CPU per task")
    print(f"engine: {f['noop_tasks']} no-op tasks on 1 worker: {f['engine_per_task_ms']:.2f} ms wall per task, "
          f"driver CPU {f['engine_driver_cpu_per_task_ms']:.2f} ms per task (cluster start-up apart: "
          f"{f['startup_1_worker_s']:.1f} s)")
    for w in (1, 2):
        r = f[f"workers_{w}"]
        print(f"{f['tasks']} x check of the paper circle, {f['plan_seconds']:g} s each, {w} worker(s): "
              f"{r['wall']:.2f} s wall (start-up apart: {r['startup_s']:.1f} s), throughput "
              f"{r['throughput_tasks_per_s']:.3f} tasks/s; tasks' CPU {r['task_cpu']:.2f} s, tasks' wall "
              f"{r['task_wall']:.2f} s ({r['concurrency']:.2f} running at once on average), driver CPU "
              f"{r['driver_cpu']:.2f} s, {r['pids']} worker process(es)")
    for n in (1, 2):
        r = f[f"plain_{n}"]
        print(f"the same tasks in {n} plain process(es), no Dask: {r['wall']:.2f} s wall, throughput "
              f"{r['throughput_tasks_per_s']:.3f} tasks/s; tasks' CPU {r['task_cpu']:.2f} s, tasks' wall "
              f"{r['task_wall']:.2f} s")
    print(f"speedup 2 vs 1 plain process (the machine's ceiling): {f['plain_speedup']:.2f}; the engine's "
          f"share of it: {f['speedup'] / f['plain_speedup']:.2f}")
    print(f"speedup 2 vs 1 worker: {f['speedup']:.2f}; task CPU per plan second "
          f"{f['task_cpu_s_per_plan_second']:.4f} s (CPU real-time factor {1 / f['task_cpu_s_per_plan_second']:.1f})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
