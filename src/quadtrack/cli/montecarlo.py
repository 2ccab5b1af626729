"""``quadtrack montecarlo``: a robustness campaign of perturbed vehicles, states, disturbances."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from quadtrack.cli.common import controller_names, interrupted, progress_bar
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


# Runs of a campaign from which a Python controller's cost is estimated before it starts.
LARGE_CAMPAIGN = 200


def _estimate_python_cost(scenario: Any, chosen: tuple[str, ...], n: int) -> None:
    """Say on stderr what a large campaign of a Python controller (an MPC: a solve per run
    and sample) may cost, from one run of its first case timed here."""
    if not isinstance(n, int) or n < LARGE_CAMPAIGN:
        return
    for name in chosen:
        if not scenario.entry(name).python:
            continue
        started = time.perf_counter()
        scenario.run(name)
        seconds = time.perf_counter() - started
        total = seconds * n * len(scenario.cases)
        print(f"montecarlo: {name} is a Python controller, called once per sample for the "
              f"batch; one run took {seconds:.2g} s here, so {n} runs per case may take up to "
              f"about {total / 60:.0f} min (interrupt to stop: finished chunks are kept)",
              file=sys.stderr)  # fmt: skip


def handle(args: argparse.Namespace) -> int:
    """Carry out the command; its exit code."""
    from quadtrack import montecarlo, scenarios

    scenario = scenarios.load(args.scenario)
    out = Path(args.out or f"quadtrack-mc-{scenario.name}")
    check_writable(out, f"--out {out}")
    scenario, chosen = controller_names(args.controllers, scenario)
    _estimate_python_cost(scenario, chosen, scenario.mc_runs if args.n is None else args.n)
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
