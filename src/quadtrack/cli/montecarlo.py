"""``quadtrack montecarlo``: a robustness campaign of perturbed vehicles, states, disturbances."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from quadtrack.cli.common import interrupted, progress_bar
from quadtrack.io import check_writable


def register(commands: Any) -> None:
    """Add the ``montecarlo`` command to the ``quadtrack`` parser."""
    mc = commands.add_parser(
        "montecarlo", help="robustness campaign: perturbed vehicles, states, disturbances"
    )
    mc.add_argument("scenario", help="a scenario TOML file, or a built-in name (quadtrack list)")
    mc.add_argument("-n", type=int, help="number of runs (default: the file's montecarlo.runs)")
    mc.add_argument("--controllers", help="comma-separated controllers (default: the file's)")
    mc.add_argument("--seed", type=int, help="campaign seed (default: the file's seed)")
    mc.add_argument("--chunk", type=int, help="runs per chunk file (default: montecarlo.chunk)")
    mc.add_argument("--out", help="campaign folder (default: quadtrack-mc-NAME)")
    mc.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler, e.g. tcp://host:8786")
    mc.add_argument("--json", action="store_true", help="print the summary as JSON, no progress")
    mc.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Carry out the command; its exit code."""
    from quadtrack import montecarlo, scenarios

    scenario = scenarios.load(args.scenario)
    out = Path(args.out or f"quadtrack-mc-{scenario.name}")
    check_writable(out, f"--out {out}")
    chosen = tuple(args.controllers.split(",")) if args.controllers else None
    try:
        campaign = montecarlo.run_campaign(
            scenario, out, n=args.n, controllers=chosen, seed=args.seed, chunk=args.chunk,
            scheduler=args.scheduler, progress=progress_bar("run", args.json, "mc"),
        )  # fmt: skip
    except KeyboardInterrupt:
        return interrupted("finished chunks", out)
    if args.json:
        print(json.dumps(campaign.summary, indent=2, allow_nan=False))
        return 0
    for key, entry in campaign.summary.items():
        counts = ", ".join(f"{k} {v}" for k, v in entry["status"].items() if v)
        print(f"{key}: success {100 * entry['success_rate']:.2f} % of {entry['runs']} ({counts})")
        for finding in entry["systematic"]:
            print(f"  systematic: {finding['text']}")
    print(f"chunks: {campaign.chunks_run} run, {campaign.chunks_reused} reused")
    print(f"wrote {out.resolve()}")
    return 0
