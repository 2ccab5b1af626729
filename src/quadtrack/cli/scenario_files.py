"""``quadtrack list`` and ``quadtrack show``: the built-in scenario files and the template."""

from __future__ import annotations

import argparse
from typing import Any


def register(commands: Any) -> None:
    """Add the ``list`` and ``show`` commands to the ``quadtrack`` parser."""
    lst = commands.add_parser("list", help="list the built-in scenarios")
    lst.set_defaults(handler=handle_list)
    show = commands.add_parser(
        "show", help="print a built-in scenario file, or the commented template (to copy)"
    )
    shown = show.add_mutually_exclusive_group(required=True)  # exactly one of the two
    shown.add_argument("name", nargs="?", help="built-in scenario name (see quadtrack list)")
    shown.add_argument("--template", action="store_true",
                       help="a template listing every key with its default, commented")  # fmt: skip
    show.set_defaults(handler=handle_show)


def handle_list(args: argparse.Namespace) -> int:
    """Carry out the command; its exit code."""
    from quadtrack import scenarios

    width = max(len(name) for name in scenarios.BUILTIN)
    for name in scenarios.BUILTIN:
        print(f"{name:<{width}}  {scenarios.builtin_title(name)}")
    return 0


def handle_show(args: argparse.Namespace) -> int:
    """Carry out the command; its exit code."""
    from quadtrack.scenarios import builtins

    text = builtins.template_text() if args.template else builtins.builtin_text(args.name)
    print(text, end="")
    return 0
