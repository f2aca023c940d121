"""Command-line interface of cdpr_monitor (``cdpr-monitor``).

Subcommands are registered in :func:`build_parser`; their implementations are
filled in by later work.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="cdpr-monitor",
        description="Certify which cables of a cable-driven parallel robot are taut.",
    )
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.add_parser("analyze", help="analyze a recorded bag (not implemented yet)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.version:
        from cdpr_monitor import __version__

        print(__version__)
        return 0
    if args.command is None:
        parser.print_help()
        return 0
    print(f"cdpr-monitor: subcommand {args.command!r} is not implemented yet", file=sys.stderr)
    return 2


def analyze_main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``analyze`` executable: same as ``cdpr-monitor analyze``."""
    return main(["analyze", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
