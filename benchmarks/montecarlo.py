"""End-to-end Monte Carlo throughput: draws, engine, metrics and Parquet, per controller.

A 10,000-run campaign of Scenario I (10 s at 1 ms, RK4, the file's recording every 10 ms)
with the default spreads (vehicle +-10 %), timed after a 64-run warm-up campaign that compiles
the kernels. Baseline in the same run: the engine alone on the same perturbed runs (one
``simulate`` call, no metrics, no files), so the ratio shows what the campaign machinery costs.

Run: ``python benchmarks/montecarlo.py [--runs 10000] [--controllers smc-bs,lqr]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from quadtrack import montecarlo, scenarios


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10_000)
    parser.add_argument("--controllers", default="smc-bs,lqr,backstepping,pid")
    args = parser.parse_args()
    scenario = scenarios.load("I")
    steps = round(scenario.duration / scenario.dt)
    for name in args.controllers.split(","):
        with tempfile.TemporaryDirectory() as tmp:
            montecarlo.run_campaign(scenario, Path(tmp) / "warm", n=64, controllers=(name,))
            start = time.perf_counter()
            montecarlo.simulate_runs(scenario, name, 0, scenario.seed, range(args.runs), None)
            engine = time.perf_counter() - start
            start = time.perf_counter()
            montecarlo.run_campaign(scenario, Path(tmp) / "mc", n=args.runs, controllers=(name,))
            campaign = time.perf_counter() - start
        rate = args.runs * steps / campaign
        print(
            f"{name:<13} campaign {campaign:6.1f} s ({rate / 1e6:5.2f} M vehicle-steps/s)   "
            f"engine alone {engine:6.1f} s   campaign/engine {campaign / engine:4.2f}",
            flush=True,
        )


if __name__ == "__main__":
    main()
