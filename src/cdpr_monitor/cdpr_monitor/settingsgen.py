"""Generate :mod:`cdpr_monitor.node_params` (the nodes' typed parameters) from the declarations.

As ros2_controllers' ``generate_parameter_library`` turns one YAML into a ``Params`` struct,
this turns :data:`cdpr_monitor.settings.NODES` into one frozen dataclass per node, one typed
attribute per parameter (its default taken from the declaration, its unit, range and
description in the comment above it).  The module is written to the source tree so that mypy
and readers see the attributes; ``test/lib/test_node_params.py`` checks that it is current.

``python -m cdpr_monitor.settingsgen`` prints it, ``--write`` rewrites
``src/cdpr_monitor/cdpr_monitor/node_params.py``, ``--check`` exits 1 when that file differs.
ROS-free.
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from collections.abc import Sequence
from pathlib import Path

from .settings import NODES, Setting

#: the generated module
TARGET = Path(__file__).with_name("node_params.py")

#: setting kind -> the attribute's annotation
ANNOTATIONS = {"bool": "bool", "int": "int", "double": "float", "string": "str", "string[]": "tuple[str, ...]",
               "double[]": "tuple[float, ...]"}

_HEADER = '''"""The nodes' parameters as typed, frozen objects: one class per node, one attribute per parameter.

GENERATED from :data:`cdpr_monitor.settings.NODES` by ``python -m cdpr_monitor.settingsgen --write``:
do not edit (``test/lib/test_node_params.py`` checks that it is current).  A node reads its
parameters once into one of these (:func:`cdpr_monitor.nodes.parameters.read_parameters`) and
replaces it on a live update (:meth:`~cdpr_monitor.settings.NodeParams.replaced`); the values are
checked against their declarations when an object is built.  ROS-free.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from .settings import NODES, NodeParams, SettingGroup

__all__ = [
{names}
]
'''


def class_name(node: str) -> str:
    """'trajectory_checker' -> 'TrajectoryCheckerParams'."""
    return "".join(w.capitalize() for w in node.split("_")) + "Params"


def _comment(st: Setting) -> list[str]:
    facts = ", ".join(x for x in (st.unit, st.range_text(), "one of " + ", ".join(st.one_of) if st.one_of else "",
                                  "live" if not st.read_only else "") if x)
    text = (f"({facts}) " if facts else "") + st.description
    return textwrap.wrap(text, 120 - 8, initial_indent="    #: ", subsequent_indent="    #: ",
                         break_on_hyphens=False)


def source() -> str:
    """The text of :mod:`cdpr_monitor.node_params`."""
    out = [_HEADER.format(names="\n".join(f'    "{class_name(n)}",' for n in sorted(NODES, key=class_name)))]
    for node, group in NODES.items():
        out.append(f'''

@dataclass(frozen=True)
class {class_name(node)}(NodeParams):
    """The {node} node's parameters (:data:`cdpr_monitor.settings.NODES`)."""

    SETTINGS: ClassVar[SettingGroup] = NODES["{node}"]
''')
        for name, st in group.items():
            out.append("\n".join(["", *_comment(st), f"    {name}: {ANNOTATIONS[st.kind]} = "
                                  f'NODES["{node}"].default("{name}")']))
        out.append("\n")
    return "".join(out)


def main(argv: Sequence[str] | None = None) -> int:
    """Print, write or check the generated module; returns the exit code."""
    p = argparse.ArgumentParser(prog="python -m cdpr_monitor.settingsgen", description=__doc__.split("\n\n")[0])
    g = p.add_mutually_exclusive_group()
    g.add_argument("--write", action="store_true", help=f"rewrite {TARGET.name}")
    g.add_argument("--check", action="store_true", help=f"exit 1 if {TARGET.name} differs from the declarations")
    args = p.parse_args(argv)
    text = source()
    if args.write:
        TARGET.write_text(text)
    elif args.check:
        if not TARGET.exists() or TARGET.read_text() != text:
            print(f"settingsgen: {TARGET} differs from the declarations; run python -m cdpr_monitor.settingsgen "
                  "--write", file=sys.stderr)
            return 1
    else:
        print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
