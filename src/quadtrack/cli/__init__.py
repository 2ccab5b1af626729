"""Command-line interface: argument parsing and printing only; the work is in the library.

Each command is a module of this package with ``register(commands)``, which adds its parser
and handler; :func:`main` registers them in :data:`COMMANDS` order (the order ``--help``
lists). A command module imports what its work needs inside its handler, so the parser, the
help and a refused argument cost only the standard library.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

import quadtrack
from quadtrack.cli.common import Parser
from quadtrack.errors import QuadtrackError

COMMANDS = (
    "demo", "reproduce", "warmup", "scenario_files", "run", "montecarlo", "tune", "compare",
    "sweep", "plot", "animate", "export",
)  # fmt: skip


def parser() -> Parser:
    """The ``quadtrack`` argument parser, every command registered."""
    top = Parser(
        prog="quadtrack",
        description="Design, simulate and compare quadrotor flight controllers.",
    )
    top.add_argument("--version", action="version", version=f"quadtrack {quadtrack.__version__}")
    top.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    commands = top.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for name in COMMANDS:
        importlib.import_module(f"quadtrack.cli.{name}").register(commands)
    return top


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``quadtrack`` console script; returns the exit code."""
    top = parser()
    args = top.parse_args(argv)
    if args.command is None:
        top.print_help()
        return 2
    try:
        code: int = args.handler(args)
    except QuadtrackError as error:
        if args.debug:
            raise
        print(f"quadtrack: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            "quadtrack: interrupted; the files already written are complete; run the same "
            "command again to finish",
            file=sys.stderr,
        )
        return 130
    except Exception:
        import traceback  # only here: importing it costs a rejected file's start-up 2 ms

        traceback.print_exc()
        print("quadtrack: internal error (a bug in quadtrack): please report it with the "
              "traceback above", file=sys.stderr)  # fmt: skip
        return 1
    return code


__all__ = ["COMMANDS", "main", "parser"]
