"""One 10 s run of each MPC as ``quadtrack run`` flies it: wall time, and its split.

Each controller flies the built-in scenario (default ``figure8-fast``: rotors limited to
200 rad/s) once after a warm-up run (numba's kernels and CasADi's functions built), on the
scenario's plant or ``--plant``. The split: the controller's own time (its calls summed, as
``SimResult.metadata["compute"]`` records them) and the rest (the engine integrating between
samples, the reference, recording). The compute figures per sample are those
``quadtrack run`` prints. The compiled LQR's run of the same scenario, in the same process,
is the baseline.

Run: ``python benchmarks/mpc_run.py [--scenario figure8-fast] [--controllers mpc,nmpc]``.
"""

from __future__ import annotations

import argparse
import json
import time

from quadtrack import scenarios


def _timed(scenario: scenarios.Scenario, name: str) -> dict[str, float]:
    scenario.run(name)  # warm-up: compilation and solver set-up excluded
    started = time.perf_counter()
    result = scenario.run(name)
    wall = time.perf_counter() - started
    compute = result.metadata.get("compute")
    row = {"wall_s": wall, "status": result.message()}
    if compute is not None:
        row.update({
            "controller_s": compute["total_s"], "engine_s": wall - compute["total_s"],
            "median_ms": 1e3 * compute["median_s"], "p99_ms": 1e3 * compute["p99_s"],
            "max_ms": 1e3 * compute["max_s"], "period_ms": 1e3 * compute["period_s"],
        })  # fmt: skip
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="figure8-fast")
    parser.add_argument("--controllers", default="mpc,nmpc")
    parser.add_argument("--plant", default=None, help="euler or rigid-body (default: the file's)")
    args = parser.parse_args()
    scenario = scenarios.load(args.scenario)
    if args.plant:
        scenario = scenarios.on_plant(scenario, args.plant)
    rows = {name: _timed(scenario, name) for name in ["lqr", *args.controllers.split(",")]}
    print(json.dumps({"scenario": scenario.name, "plant": scenario.plant,
                      "duration_s": scenario.duration, "runs": rows}, indent=2))  # fmt: skip


if __name__ == "__main__":
    main()
