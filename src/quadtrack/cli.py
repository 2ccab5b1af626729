"""Command-line interface: argument parsing and printing only; the work is in the library."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import quadtrack
from quadtrack.errors import QuadtrackError


def _demo(args: argparse.Namespace) -> int:
    from quadtrack.demo import run_demo

    out = run_demo(Path(args.out))
    print(f"wrote {len(out.files)} files to {out.directory.resolve()}")
    for line in out.summary:
        print(f"  {line}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``quadtrack`` argument parser."""
    parser = argparse.ArgumentParser(
        prog="quadtrack",
        description="Design, simulate and compare quadrotor flight controllers.",
    )
    parser.add_argument("--version", action="version", version=f"quadtrack {quadtrack.__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    demo = commands.add_parser("demo", help="hover and step responses of the built-in controllers")
    demo.add_argument("--out", default="quadtrack-out", help="output folder (default: %(default)s)")
    demo.set_defaults(handler=_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``quadtrack`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        code: int = args.handler(args)
    except QuadtrackError as error:
        if args.debug:
            raise
        print(f"quadtrack: error: {error}", file=sys.stderr)
        return 2
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
