"""``quadtrack reproduce``: the paper's four scenarios, Table 2, the figures and the report."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from quadtrack.errors import MissingExtraError
from quadtrack.io import check_writable


def register(commands: Any) -> None:
    """Add the ``reproduce`` command to the ``quadtrack`` parser."""
    rep = commands.add_parser(
        "reproduce", help="the paper's four scenarios, Table 2, figures and report"
    )
    rep.add_argument("--out", default="quadtrack-out", help="output folder (default: %(default)s)")
    rep.add_argument(
        "--nmpc",
        action="store_true",
        help="fly the nonlinear MPC too in the model-mismatch section's MPC part (needs the nmpc "
        "extra; its ten runs take about 75 s of compute, 40 s more on two cores)",
    )
    rep.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Carry out the command; its exit code."""
    check_writable(args.out, f"--out {args.out}")
    from quadtrack.report import mismatch_mpc
    from quadtrack.report.reproduce import reproduce, summary_lines

    mpcs = mismatch_mpc.WITH_NMPC if args.nmpc else mismatch_mpc.MPC_CONTROLLERS
    why = mismatch_mpc.missing(mpcs)
    if args.nmpc and why is not None:
        raise MissingExtraError(f"--nmpc: {why}")

    def progress(message: str) -> None:
        print(f"running {message} ...", file=sys.stderr, flush=True)

    rep = reproduce(Path(args.out), progress=progress, mpcs=mpcs)
    for line in summary_lines(rep):
        print(line)
    print(f"wrote {len(rep.files)} files to {rep.directory.resolve()}")
    print(f"report: {(rep.directory / 'report.html').resolve()}")
    return 0
