"""The parameter tables of docs/nodes.md, generated from the nodes' declarations.

``python -m cdpr_monitor.nodes.paramdoc`` prints them; ``--write docs/nodes.md`` rewrites
each table between its ``<!-- parameters:NODE begin -->`` / ``<!-- parameters:NODE end -->``
markers; ``--check docs/nodes.md`` exits 1 when the file differs (``test/ros/test_names.py``
runs the check, so the documented parameters are the declared ones).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from .. import settings
from . import common
from .certifier import PARAMETERS as CERTIFIER
from .joint_input import PARAMETERS as JOINT_INPUT
from .recorder import PARAMETERS as RECORDER
from .trajectory_checker import PARAMETERS as TRAJECTORY_CHECKER
from .winch_sim import PARAMETERS as WINCH_SIM

#: node executable -> its parameter table, in the order of docs/nodes.md
TABLES: dict[str, common.ParameterTable] = {"winch_sim": WINCH_SIM, "certifier": CERTIFIER, "recorder": RECORDER,
                                            "joint_input": JOINT_INPUT, "trajectory_checker": TRAJECTORY_CHECKER}


#: setting group -> its table of settings (not node parameters), after the node tables
SETTINGS: dict[str, settings.SettingGroup] = {"tracker": settings.TRACKER}


def _tables() -> dict[str, str]:
    """marker name -> generated Markdown table."""
    out = {node: common.parameter_table(table) for node, table in TABLES.items()}
    out.update({f"settings:{name}": settings.markdown_table(group) for name, group in SETTINGS.items()})
    return out


def _markers(node: str) -> tuple[str, str]:
    return f"<!-- parameters:{node} begin (generated: python -m cdpr_monitor.nodes.paramdoc) -->", \
        f"<!-- parameters:{node} end -->"


def render(text: str) -> str:
    """``text`` with every node's table between its markers replaced by the generated one;
    raises ``ValueError`` naming a node whose markers are missing."""
    for node, table in _tables().items():
        begin, end = _markers(node)
        a, b = text.find(begin), text.find(end)
        if a < 0 or b < a:
            raise ValueError(f"no markers {begin!r} ... {end!r}")
        text = text[: a + len(begin)] + "\n" + table + "\n" + text[b:]
    return text


def main(argv: Sequence[str] | None = None) -> int:
    """Print, write or check the parameter tables; returns the exit code."""
    p = argparse.ArgumentParser(prog="python -m cdpr_monitor.nodes.paramdoc", description=__doc__.split("\n\n")[0])
    g = p.add_mutually_exclusive_group()
    g.add_argument("--write", metavar="FILE.md", help="rewrite the tables between the markers of FILE.md")
    g.add_argument("--check", metavar="FILE.md", help="exit 1 if the tables of FILE.md differ from the declarations")
    args = p.parse_args(argv)
    path = Path(args.write or args.check) if (args.write or args.check) else None
    if path is None:
        for node, table in _tables().items():
            print(f"{node}:\n\n{table}\n")
        return 0
    try:
        old = path.read_text()
        new = render(old)
    except (OSError, ValueError) as err:
        print(f"paramdoc: {path}: {err}", file=sys.stderr)
        return 2
    if args.write:
        path.write_text(new)
        return 0
    if new != old:
        print(f"paramdoc: {path}: the parameter tables differ from the nodes' declarations; "
              f"run python -m cdpr_monitor.nodes.paramdoc --write {path}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
