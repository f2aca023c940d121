"""What the docs say runs (issue 20, item 4): every fenced command block of README.md and
docs/**/*.md is run as written, or carries a marker saying why not (docs/testing.md, "Command
blocks in the docs", states the conventions).

* A block fenced ```bash (or ```sh) runs as one bash script (``set -e``) from the repository top
  with ``.venv/bin/cdpr-env`` sourced and the test session's ROS_DOMAIN_ID; a ```python block runs
  with the venv's python from the repository top.  Each must exit 0 within its timeout.
* Other blocks (unlabelled, ```text, ```yaml, ...) are not run; an unlabelled block whose first
  line looks like a command fails :func:`test_command_blocks_are_labelled` (label it).
* Markers: HTML comments (invisible in the rendered page) on the lines right above the opening
  fence, one per line, ``<!-- doc-test: KIND ARGS -->``; see :data:`KINDS`.

Blocks of one file run in order in one temporary directory (``{tmp}``), so a block may use what an
earlier one wrote there.  A block must leave the tracked files under ``bags/`` and ``docs/analysis/``
(where documented commands write) unchanged; what it writes under ``bags/`` (ignored by git) is removed
afterwards.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import subprocess
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from helpers.waiting import wait_until

REPO = Path(__file__).resolve().parents[2]
DOCS = sorted([REPO / "README.md", *(REPO / "docs").rglob("*.md")])

#: marker kinds: what each does (the argument after the kind)
KINDS = {
    "skip": "not run; the argument says why (required)",
    "template": "a template with placeholders, not run; a runnable block must follow it in the same file",
    "omit": "'TEXT -- REASON': lines containing TEXT are left out of the run, for REASON",
    "replace": "'OLD => NEW': OLD replaced by NEW before the run ({tmp}: the file's temporary directory, "
               "{domain}: the test's ROS_DOMAIN_ID), e.g. shorter durations or outputs into {tmp}",
    "until": "a command that runs until stopped: SIGINT to its process group once TEXT is in its output",
    "until-node": "likewise, once a node named NAME is in the ROS graph with a topic of its own",
    "timeout": "seconds the block may take (default 300)",
}
RUN_LANGUAGES = {"bash": "bash", "sh": "bash", "python": "python"}
DEFAULT_TIMEOUT = 300.0
# an unlabelled block starting like this is a command that should be labelled (and run)
COMMAND_START = re.compile(r"^(scripts/|\.venv/|python3? |ros2 |cdpr-|source |bash |\$ |colcon |pip |sudo |export |"
                           r"ROS_DOMAIN_ID=|taskset )")
MARKER = re.compile(r"^\s*<!--\s*doc-test:\s*([\w-]+)\s*(.*?)\s*-->\s*$")
FENCE_OPEN = re.compile(r"^(\s*)```\s*([\w+-]*)[^`]*$")


@dataclass
class Block:
    """One fenced block of a Markdown file."""

    path: Path
    line: int  # one-based line of the opening fence
    language: str
    text: str
    markers: list[tuple[str, str]] = field(default_factory=list)

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(REPO)}:{self.line}"

    def marker(self, kind: str) -> list[str]:
        return [arg for k, arg in self.markers if k == kind]

    @property
    def runs(self) -> bool:
        return self.language in RUN_LANGUAGES and not self.marker("skip") and not self.marker("template")


def blocks_of(path: Path) -> list[Block]:
    """The fenced blocks of a Markdown file with the markers above each."""
    lines = path.read_text().split("\n")
    out: list[Block] = []
    i = 0
    while i < len(lines):
        m = FENCE_OPEN.match(lines[i])
        if not m:
            i += 1
            continue
        indent = m.group(1)
        j = i + 1
        while j < len(lines) and lines[j].strip() != "```":
            j += 1
        body = [ln[len(indent):] if ln.startswith(indent) else ln for ln in lines[i + 1:j]]
        markers = []
        k = i - 1
        while k >= 0 and (mk := MARKER.match(lines[k])):
            markers.insert(0, (mk.group(1), mk.group(2)))
            k -= 1
        out.append(Block(path, i + 1, m.group(2).lower(), "\n".join(body) + "\n", markers))
        i = j + 1
    return out


ALL_BLOCKS = [b for p in DOCS for b in blocks_of(p)]


def test_markers_are_known_and_complete() -> None:
    """Every marker is of a known kind with what it needs; a template is followed by a block
    that runs; markers sit on blocks that would otherwise run."""
    problems = []
    for b in ALL_BLOCKS:
        for kind, arg in b.markers:
            if kind not in KINDS:
                problems.append(f"{b.where}: unknown marker {kind!r} (known: {', '.join(KINDS)})")
            elif kind in ("skip", "until", "until-node", "timeout") and not arg:
                problems.append(f"{b.where}: marker {kind} needs an argument ({KINDS[kind]})")
            elif kind == "omit" and " -- " not in arg:
                problems.append(f"{b.where}: omit needs 'TEXT -- REASON'")
            elif kind == "replace" and " => " not in arg:
                problems.append(f"{b.where}: replace needs 'OLD => NEW'")
        if b.markers and b.language not in RUN_LANGUAGES:
            problems.append(f"{b.where}: markers on a block that is not run (```{b.language})")
        if b.marker("template"):
            later = [c for c in ALL_BLOCKS if c.path == b.path and c.line > b.line and c.language in RUN_LANGUAGES]
            if not later or not later[0].runs:
                problems.append(f"{b.where}: a template needs a runnable example after it (the next command block)")
        for arg in b.marker("omit") + b.marker("replace"):
            old = arg.split(" -- ")[0] if arg in b.marker("omit") else arg.split(" => ")[0]
            if old.strip('"') not in b.text:
                problems.append(f"{b.where}: {old!r} of a marker is not in the block")
    assert not problems, "\n".join(problems)


def test_command_blocks_are_labelled() -> None:
    """An unlabelled block that starts like a command is labelled ```bash (and then run)."""
    bad = [f"{b.where}: {b.text.splitlines()[0]!r}" for b in ALL_BLOCKS
           if not b.language and b.text.strip() and COMMAND_START.match(b.text.lstrip().splitlines()[0])]
    assert not bad, "unlabelled command blocks (label them ```bash, or ```text for output):\n" + "\n".join(bad)


def test_no_file_names_a_path_of_one_machine() -> None:
    """No tracked text file names a file by an absolute path of one machine (/work/..., /home/...,
    /root/...): the repository's own files are named relative to its top."""
    try:
        files = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True, check=True,
                               timeout=60).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    pattern = re.compile(r"(?<![\w.~-])/(work|home|root|Users)/\w")
    hits = []
    for name in files:
        path = REPO / name
        if path.suffix in {".png", ".mcap", ".db3", ".pdf"} or not path.is_file():
            continue
        try:
            text = path.read_text()
        except UnicodeDecodeError:
            continue
        hits += [f"{name}:{n}: {ln.strip()}" for n, ln in enumerate(text.split("\n"), 1) if pattern.search(ln)]
    assert not hits, "\n".join(hits)


# --------------------------------------------------------------------------- running the blocks


def script_of(block: Block, tmp: Path) -> str:
    """The block's text with its omit and replace markers applied."""
    lines = block.text.split("\n")
    for arg in block.marker("omit"):
        text = arg.split(" -- ")[0].strip('"')
        lines = [ln for ln in lines if text not in ln]
    out = "\n".join(lines)
    for arg in block.marker("replace"):
        old, new = (s.strip().strip('"') for s in arg.split(" => ", 1))
        out = out.replace(old, new.replace("{tmp}", str(tmp)).replace("{domain}", os.environ["ROS_DOMAIN_ID"]))
    return out


def _default_signals() -> None:
    """SIGINT / SIGTERM as a terminal gives them to a command, whatever the suite inherited (a
    suite started in the background by a non-interactive shell has SIGINT ignored, and a block's
    process would then lose a SIGINT that came before rclpy installed its handler)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


@contextlib.contextmanager
def _graph_watch() -> Iterator[Any]:
    """A node of its own context that looks at the ROS graph, destroyed after."""
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node

    ctx = Context()
    rclpy.init(context=ctx)
    node = Node("doc_test_graph_watch", context=ctx)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def _node_is_gone(name: str) -> bool:
    """No node ``name`` is left in the ROS graph (one of an earlier block or test, which the graph
    may still show for a while after its process ended): a node of that name seen afterwards is
    the block's own."""
    with _graph_watch() as node:
        time.sleep(1.0)  # (discovery of what is there, before a look can say "none")
        return wait_until(lambda: all(n != name for n, _ in node.get_node_names_and_namespaces()), 60.0,
                          interval=0.2)


def _node_is_up(name: str) -> bool:
    """A node ``name`` is in the ROS graph with a topic of its own (beyond /rosout and
    /parameter_events): it got past creating its subscriptions or publishers."""
    def has_topics(node: Any) -> bool:
        for n, ns in node.get_node_names_and_namespaces():
            if n != name:
                continue
            topics = node.get_subscriber_names_and_types_by_node(n, ns) + \
                node.get_publisher_names_and_types_by_node(n, ns)
            if {t for t, _ in topics} - {"/rosout", "/parameter_events"}:
                return True
        return False

    with _graph_watch() as node:
        return wait_until(lambda: has_topics(node), 2.0, interval=0.1)  # one look: discovery of what is there


def _tracked_state() -> str | None:
    try:
        # where the documented commands write (bags, the analysis figures and tables); a file
        # edited elsewhere (docs/*.md) while the test runs is not the commands' doing
        return subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", "bags", "docs/analysis"],
                              cwd=REPO,
                              capture_output=True, text=True, check=True, timeout=60).stdout
    except (OSError, subprocess.CalledProcessError):
        return None


def run_block(block: Block, tmp: Path) -> str:
    """Run one block; returns its output (AssertionError naming the block if it fails)."""
    body = script_of(block, tmp)
    n = block.line
    if block.language == "python":
        src = tmp / f"block_{n}.py"
        src.write_text(body)
        body = f'exec python "{src}"\n'
    script = tmp / f"block_{n}.sh"
    script.write_text(f"set -e\ncd \"{REPO}\"\nset +u\n. .venv/bin/cdpr-env\n\n{body}")
    log = tmp / f"block_{n}.log"
    timeout = float(block.marker("timeout")[0]) if block.marker("timeout") else DEFAULT_TIMEOUT
    until, until_node = block.marker("until"), block.marker("until-node")
    if until_node and not _node_is_gone(until_node[0]):
        raise AssertionError(f"{block.where}: a node {until_node[0]} of an earlier run is still in the ROS graph")
    with open(log, "w") as out:
        proc = subprocess.Popen(["bash", str(script)], stdout=out, stderr=subprocess.STDOUT, cwd=REPO,
                                env=dict(os.environ), start_new_session=True, preexec_fn=_default_signals)
    t_end = time.monotonic() + timeout
    try:
        if until or until_node:
            def up() -> bool:
                if proc.poll() is not None:
                    raise AssertionError(f"{block.where}: exited ({proc.returncode}) before it was stopped:\n"
                                         f"{log.read_text()[-4000:]}")
                return bool((until and until[0].strip('"') in log.read_text())
                            or (until_node and _node_is_up(until_node[0])))

            if not wait_until(up, timeout, interval=0.2):
                raise AssertionError(f"{block.where}: no {until or until_node} after {timeout} s:\n"
                                     f"{log.read_text()[-4000:]}")
            os.killpg(proc.pid, signal.SIGINT)
            rc = proc.wait(timeout=60)
            ok = rc in (0, 130, -signal.SIGINT)
        else:
            rc = proc.wait(timeout=max(1.0, t_end - time.monotonic()))
            ok = rc == 0
    except subprocess.TimeoutExpired:
        raise AssertionError(f"{block.where}: still running after {timeout} s:\n{log.read_text()[-4000:]}") from None
    finally:
        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
    text = log.read_text()
    assert ok, f"{block.where}: exit {rc}:\n{body}\n--- output:\n{text[-6000:]}"
    return text


FILES_WITH_COMMANDS = [p for p in DOCS if any(b.language in RUN_LANGUAGES for b in blocks_of(p))]


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize("path", FILES_WITH_COMMANDS, ids=[str(p.relative_to(REPO)) for p in FILES_WITH_COMMANDS])
def test_command_blocks_run(path: Path, tmp_path: Path) -> None:
    bags = REPO / "bags"
    before_bags = set(bags.iterdir()) if bags.is_dir() else set()
    before = _tracked_state()
    ran, not_run = [], []
    try:
        for block in blocks_of(path):
            if block.language not in RUN_LANGUAGES:
                continue
            if not block.runs:
                not_run.append(f"{block.where}: " + "; ".join(f"{k} {a}".strip() for k, a in block.markers))
                continue
            t0 = time.monotonic()
            run_block(block, tmp_path)
            ran.append(f"{block.where} ({time.monotonic() - t0:.1f} s)")
            for arg in block.marker("omit"):
                not_run.append(f"{block.where}: omit {arg}")
    finally:
        for new in (set(bags.iterdir()) if bags.is_dir() else set()) - before_bags:
            shutil.rmtree(new, ignore_errors=True) if new.is_dir() else new.unlink()
    print(f"\n[docs] ran {', '.join(ran) or 'nothing'}" + "".join(f"\n[docs] not run: {s}" for s in not_run))
    assert _tracked_state() == before, f"{path.name}: the commands changed tracked files"
