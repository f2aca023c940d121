"""A stop signal while a node is still starting is never lost (issue 20: a documented joint_input
stopped while it created its subscriptions, on a loaded machine, went on waiting for a
certifier until it was killed)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from helpers.procs import Proc


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_at_any_moment_of_the_start_stops_the_node(tmp_path: Path, venv_dir: Path, sig: int) -> None:
    """joint_input (waits for a certifier that never comes) signalled at moments spread over its
    start, from ``cdpr-run`` sourcing the environment (a signal there once went to the
    environment's helper processes only, and the node then started) to its first waiting line: it
    exits every time, with 0 (it was running), 130 (still starting), 128 + signal (``cdpr-run``
    before the node), or -signal (before ``main`` ran: the interpreter's own handling, a
    KeyboardInterrupt while the modules import). Started with the default SIGINT / SIGTERM
    dispositions a terminal gives: a suite started in the background by a non-interactive shell
    inherits SIGINT ignored, and a process that ignores SIGINT until its ``run_main`` arms the
    handlers loses an early one."""
    for k, delay in enumerate((0.05, 0.1, 0.2, 0.3, 0.6, 1.0, 1.5, 2.0, 3.0)):
        proc = Proc(venv_dir, tmp_path / f"joint_input_{k}.log", "joint_input",
                    default_signals=True)
        try:
            time.sleep(delay)  # the scenario, not a wait: the signal at a moment of the start
            os.killpg(os.getpgid(proc.pid), sig)
            try:
                rc = proc.wait(60.0)
            except subprocess.TimeoutExpired:
                raise AssertionError(f"signalled {delay} s after its start, still running 60 s later:\n"
                                     f"{proc.text()}") from None
        finally:
            proc.kill()
        early = "Fatal Python error: init_import_site" in proc.text()  # the interpreter's own start: exit 1
        assert rc in (0, 130, 128 + sig, -sig) or (early and rc == 1), (delay, rc, proc.text())
        if rc not in (-sig, 128 + sig) and not early:  # before the node's main: the interpreter's own
            # KeyboardInterrupt while the modules import, or the environment's helpers' (cdpr-run)
            assert "Traceback" not in proc.text(), proc.text()


@pytest.mark.ros
def test_an_interrupt_turned_into_an_import_error_ends_as_the_interrupt() -> None:
    """Ctrl-C while numpy's C extensions import (seen at 0.3 s into joint_input's start on a loaded
    machine): numpy raises ImportError from the KeyboardInterrupt, a traceback about a broken
    installation and exit 1. The nodes' package hook ends the process by SIGINT instead, with one
    line; any other error keeps its traceback."""

    def run(code: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-c", "import cdpr_monitor.nodes\n" + code],
                              capture_output=True, text=True, timeout=120)

    for code in ("raise ImportError('numpy C-extensions') from KeyboardInterrupt()",
                 "try:\n    raise KeyboardInterrupt\nexcept KeyboardInterrupt:\n    raise ImportError('numpy')"):
        r = run(code)
        assert r.returncode == -signal.SIGINT, (r.returncode, r.stderr)
        assert r.stderr == "interrupted while starting\n", r.stderr
    r = run("raise ImportError('a real one')")
    assert r.returncode == 1 and "Traceback" in r.stderr and "ImportError: a real one" in r.stderr
