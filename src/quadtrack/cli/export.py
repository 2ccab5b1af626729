"""``quadtrack export``: write the time series of a file saved by ``run --save`` as CSV."""

from __future__ import annotations

import argparse
from typing import Any

from quadtrack.io import check_writable


def register(commands: Any) -> None:
    """Add the ``export`` command to the ``quadtrack`` parser."""
    export = commands.add_parser(
        "export", help="write the time series of a file saved by 'run --save' as CSV"
    )
    export.add_argument("file", help="a .npz file written by 'quadtrack run --save'")
    export.add_argument(
        "--csv", required=True, metavar="DIR", help="folder for one CSV file per run (SI units)"
    )
    export.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Carry out the command; its exit code."""
    from quadtrack.storage import export_csv, load

    results = load(args.file)
    check_writable(args.csv, f"--csv {args.csv}")
    for path in export_csv(results, args.csv):
        print(path.resolve())
    return 0
