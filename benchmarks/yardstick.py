"""The engine against the yardstick, in the same window: each figure and its ratio.

The yardstick (``shared/bench/soa_reference.py`` beside the repository, a plain
structure-of-arrays RK4 loop of the same model with a PD law, nothing recorded) is run first in
a subprocess; it shows what this CPU does with the model. Then, on the same threads:

* PD and SMC-BS batched: N = 10,240 runs of 2 s, the yardstick's initial attitudes (±0.3 rad,
  hover), RK4 at 1 ms, continuous control, recording every 100th step;
* SMC-BS single: one 10 s run of Scenario I's initial state through ``simulate``, recording
  every 10th step (as the built-in scenarios do) and every step.

Best of ``--repeat`` timed runs after a warm-up (compilation excluded). Prints one JSON line.

Run: ``python benchmarks/yardstick.py [--yardstick PATH] [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

import quadtrack as qt
from controllers import best_of  # benchmarks/controllers.py, beside this script
from quadtrack.controllers import make

ROOT = Path(__file__).resolve().parent.parent


def yardstick_states(n: int) -> np.ndarray:
    """The yardstick's initial states, in quadtrack's state order (rows are runs)."""
    x = np.zeros((n, 12))
    k = np.arange(n)
    x[:, 0] = 0.3 * np.sin(0.7 * k)
    x[:, 2] = 0.3 * np.cos(1.3 * k)
    x[:, 4] = 0.2 * np.sin(2.1 * k)
    return x


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--yardstick", type=Path, default=ROOT.parent / "shared" / "bench"
                        / "soa_reference.py")  # fmt: skip
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--runs", type=int, default=10_240)
    args = parser.parse_args()
    done = subprocess.run(
        [sys.executable, str(args.yardstick)], check=True, capture_output=True, text=True
    )
    reference = json.loads(done.stdout.strip().splitlines()[-1])
    yard = reference["reference_vehicle_steps_per_s"]
    params = qt.QuadrotorParams.preset("paper")
    x0s = yardstick_states(args.runs)
    figures: dict[str, float] = {}
    for name in ("pd", "smc-bs"):
        controller = make(name)

        def batch(controller: object = controller) -> object:
            return qt.simulate(controller, params=params, initial_state=x0s, duration=2.0,
                               record_every=100)  # fmt: skip

        figures[f"{name}_batch"] = args.runs * 2000 / best_of(batch, args.repeat)
    x0 = np.zeros(12)
    x0[[0, 2, 4]] = -1.0
    x0[[6, 8, 10]] = 1.0
    smc = make("smc-bs")
    for every in (10, 1):

        def single(every: int = every) -> object:
            return qt.simulate(smc, params=params, initial_state=x0, duration=10.0,
                               record_every=every)  # fmt: skip

        figures[f"smc-bs_single_record_every_{every}"] = 10_000 / best_of(single, args.repeat)
    print(json.dumps({
        "yardstick_vehicle_steps_per_s": yard,
        "yardstick_one_core": reference["reference_one_core_vehicle_steps_per_s"],
        **{k: round(v) for k, v in figures.items()},
        "pd_batch_ratio": round(figures["pd_batch"] / yard, 3),
        "smc-bs_batch_ratio": round(figures["smc-bs_batch"] / yard, 3),
    }))  # fmt: skip


if __name__ == "__main__":
    main()
