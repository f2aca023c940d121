"""The README's library example runs as written and prints the certified changes it promises."""

from __future__ import annotations

import contextlib
import io
import os
import re
from pathlib import Path


def test_readme_library_example_runs(repo_root: Path) -> None:
    text = (repo_root / "README.md").read_text(encoding="utf-8")
    section = text.split("## The library in a few lines", 1)[1]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block is not None, "no python block under 'The library in a few lines'"
    out = io.StringIO()
    cwd = os.getcwd()
    try:
        os.chdir(repo_root)
        with contextlib.redirect_stdout(out):
            exec(compile(block.group(1), "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    lines = out.getvalue().splitlines()
    changes = [ln for ln in lines if "->" in ln]
    assert len(changes) == 4, lines
    assert changes[0].startswith("[0.0934045")
    assert "345678 -> 235678, cable 2, CABLE_BECAME_TAUT, certified True" in changes[0]
    assert all("certified True" in ln for ln in changes)
    last = lines[-1].split()
    assert last[:5] == ["FEASIBLE", "345678", "smallest", "taut", "tension"], last
    assert float(last[6]) > 0.0, last
