"""Closed-loop throughput of each controller: single-run steps/s and batched vehicle-steps/s.

Scenario I's initial condition (angles -1 rad, x = y = z = 1 m, references 0), preset "paper",
coupled model, RK4 at 1 ms, continuous control, recording every 100th step. Best of
``--repeat`` timed runs after a warm-up (compilation excluded). Baseline in the same run: the
same engine and model under a constant hover command (``open loop``), so each controller's
figure shows what its law costs on top of the model it drives.

``--references`` runs each controller on Scenario I's step reference (``step``) and on
tracking paths (``helix``, ``figure8``, ``waypoints``, the built-in scenarios' paths), and
prints each path's time per step relative to ``step``'s, measured in the same run.

Run: ``python benchmarks/controllers.py [--duration 10] [--batch 10000] [--references step helix]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
from numba import njit

import quadtrack as qt
from quadtrack import scenarios
from quadtrack.controllers import ZERO_MEMORY, Controller, FunctionController, make
from quadtrack.references import Reference, Trajectory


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
    parser.add_argument(
        "--references",
        nargs="+",
        default=["step"],
        choices=["step", "helix", "figure8", "waypoints"],
    )
    args = parser.parse_args()
    references: dict[str, Reference | Trajectory] = {
        name: Reference() if name == "step" else scenarios.load(name).reference
        for name in args.references
    }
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
        first: tuple[float, float] | None = None
        for label, reference in references.items():
            kwargs = {"params": params, "reference": reference, "duration": args.duration,
                      "record_every": 100}  # fmt: skip

            def single(controller: Controller = controller, kw: dict = kwargs) -> object:  # type: ignore[type-arg]
                return qt.simulate(controller, initial_state=x0, **kw)

            def batch(controller: Controller = controller, kw: dict = kwargs) -> object:  # type: ignore[type-arg]
                return qt.simulate(controller, initial_state=x0s, **kw)

            single_rate = n_steps / best_of(single, args.repeat)
            batch_rate = args.batch * n_steps / best_of(batch, args.repeat)
            first = first or (single_rate, batch_rate)
            slower = (first[0] / single_rate, first[1] / batch_rate)
            relative = ""
            if len(references) > 1:
                relative = f"   time/step vs {args.references[0]}: {slower[0]:.3f}, {slower[1]:.3f}"
            print(f"{name:<13} {label:<9} single {single_rate:13,.0f} steps/s   batch "
                  f"N={args.batch} {batch_rate:14,.0f} vehicle-steps/s{relative}")  # fmt: skip


if __name__ == "__main__":
    main()
