"""Closed-loop throughput of each controller: single-run steps/s and batched vehicle-steps/s.

Scenario I's initial condition (angles -1 rad, x = y = z = 1 m, references 0), preset "paper",
coupled model, RK4 at 1 ms, continuous control, recording every 100th step. Best of
``--repeat`` timed runs after a warm-up (compilation excluded). Baseline in the same run: the
same engine and model under a constant hover command (``open loop``), so each controller's
figure shows what its law costs on top of the model it drives.

Run: ``python benchmarks/controllers.py [--duration 10] [--batch 10000]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
from numba import njit

import quadtrack as qt
from quadtrack.controllers import ZERO_MEMORY, Controller, FunctionController, make


@njit(forceinline=True)
def hover(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    """Constant hover thrust: the open-loop baseline."""
    return (gains[0], 0.0, 0.0, 0.0, 0.0, 0.0), ZERO_MEMORY


def best_of(fn: Callable[[], object], repeat: int) -> float:
    """Shortest wall time of ``repeat`` calls after one warm-up call [s]."""
    fn()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--batch", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument(
        "--controllers", nargs="+", default=["smc-bs", "lqr", "backstepping", "pid"]
    )
    args = parser.parse_args()
    params = qt.QuadrotorParams.preset("paper")
    x0 = np.zeros(12)
    x0[[0, 2, 4]] = -1.0
    x0[[6, 8, 10]] = 1.0
    rng = np.random.default_rng(0)
    x0s = np.tile(x0, (args.batch, 1))
    x0s[:, [0, 2, 4]] += rng.uniform(-0.1, 0.1, (args.batch, 3))
    n_steps = round(args.duration / 1e-3)
    open_loop = FunctionController(hover, (params.m * params.g,), "open loop", memory_size=0)
    for name in ["open loop", *args.controllers]:
        controller = open_loop if name == "open loop" else make(name)

        def single(controller: Controller = controller) -> object:
            return qt.simulate(controller, params=params, initial_state=x0, duration=args.duration,
                               record_every=100)  # fmt: skip

        def batch(controller: Controller = controller) -> object:
            return qt.simulate(controller, params=params, initial_state=x0s, duration=args.duration,
                               record_every=100)  # fmt: skip

        single_rate = n_steps / best_of(single, args.repeat)
        batch_rate = args.batch * n_steps / best_of(batch, args.repeat)
        print(f"{name:<13} single {single_rate:13,.0f} steps/s   "
              f"batch N={args.batch} {batch_rate:14,.0f} vehicle-steps/s")  # fmt: skip


if __name__ == "__main__":
    main()
