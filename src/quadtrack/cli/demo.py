"""``quadtrack demo``: hover and step responses of the built-in controllers."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from quadtrack.io import check_writable


def register(commands: Any) -> None:
    """Add the ``demo`` command to the ``quadtrack`` parser."""
    demo = commands.add_parser("demo", help="hover and step responses of the built-in controllers")
    demo.add_argument("--out", default="quadtrack-out", help="output folder (default: %(default)s)")
    demo.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Carry out the command; its exit code."""
    check_writable(args.out, f"--out {args.out}")
    from quadtrack.demo import run_demo

    out = run_demo(Path(args.out))
    print(f"wrote {len(out.files)} files to {out.directory.resolve()}")
    for line in out.summary:
        print(f"  {line}")
    return 0
