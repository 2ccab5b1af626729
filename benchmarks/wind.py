"""Batched throughput in wind against still air, in the same window: each figure and its ratio.

N runs of 2 s (the yardstick's initial attitudes, hover), RK4 at 1 ms, continuous control,
recording every 100th step, for PD and SMC-BS: in still air, in a steady 5 m/s wind with a
gust, and with moderate Dryden turbulence (MIL-F-8785C at 10 m) on top. A figure is the whole
``simulate`` call, so the turbulence's per-run draw (before the loop) counts against it. The
three are timed in turn, ``--repeat`` times, so that a busy machine slows all three alike; the
best of each is the figure and ratio, and every repeat's wall time is printed too
(``walls_s``; compilation excluded: one warm-up call each). The turbulence's draw alone is timed
as well (``turbulence_table_s``), so the loop's own ratio can be told from the whole call's.
Prints one JSON line.

Run: ``python benchmarks/wind.py [--runs 4096] [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import json
import time

import quadtrack as qt
from quadtrack.controllers import make
from quadtrack.wind import Dryden, Gust, Wind, turbulence_table
from yardstick import yardstick_states  # benchmarks/yardstick.py, beside this script

AIRS = {
    "still": None,
    "steady_and_gust": Wind(steady=(5.0, 0.0, 0.0), gusts=(Gust(1.0, 0.3, (0.0, 2.0, 0.0)),)),
    "turbulent": Wind(
        steady=(5.0, 0.0, 0.0),
        gusts=(Gust(1.0, 0.3, (0.0, 2.0, 0.0)),),
        dryden=Dryden.low_altitude(10.0, 15.4),
    ),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=4096)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    x0s = yardstick_states(args.runs)
    figures: dict[str, float] = {}
    walls: dict[str, list[float]] = {}
    for name in ("pd", "smc-bs"):
        controller = make(name)

        def batch(wind: Wind | None, controller: object = controller) -> None:
            qt.simulate(controller, initial_state=x0s, duration=2.0, record_every=100,
                        wind=wind)  # fmt: skip

        for wind in AIRS.values():
            batch(wind)  # compile, or load from the cache
        for air in AIRS:
            walls[f"{name}_{air}"] = []
        for _ in range(args.repeat):  # in turn, so that drift hits all three alike
            for air, wind in AIRS.items():
                start = time.perf_counter()
                batch(wind)
                walls[f"{name}_{air}"].append(round(time.perf_counter() - start, 3))
        for air in AIRS:
            figures[f"{name}_{air}"] = args.runs * 2000 / min(walls[f"{name}_{air}"])
        for air in ("steady_and_gust", "turbulent"):
            figures[f"{name}_{air}_ratio"] = figures[f"{name}_{air}"] / figures[f"{name}_still"]
    table = float("inf")
    for _ in range(args.repeat):
        start = time.perf_counter()
        turbulence_table([AIRS["turbulent"]] * args.runs, 2.0, seed=0, first_run=0)
        table = min(table, time.perf_counter() - start)
    out = {k: round(v, 3) if k.endswith("ratio") else round(v) for k, v in figures.items()}
    print(json.dumps({**out, "turbulence_table_s": round(table, 4), "walls_s": walls}))


if __name__ == "__main__":
    main()
