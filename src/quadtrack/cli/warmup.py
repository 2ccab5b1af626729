"""``quadtrack warmup``: compile the built-in kernels once per machine."""

from __future__ import annotations

import argparse
from typing import Any


def register(commands: Any) -> None:
    """Add the ``warmup`` command to the ``quadtrack`` parser."""
    warm = commands.add_parser(
        "warmup",
        help="compile the built-in kernels once per machine (later commands start at once)",
    )
    warm.add_argument("--all", action="store_true",
                      help="also every law with every integrator and control mode")  # fmt: skip
    warm.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Carry out the command; its exit code."""
    from quadtrack import warmup

    done = warmup.warm(everything=args.all)
    for label, seconds in done:
        print(f"{seconds:6.1f} s  {label}")
    print(f"{len(done)} kernels ready in {warmup.cache_folder()}")
    return 0
