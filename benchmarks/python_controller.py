"""A plain-NumPy controller at engine speed: NumPy PD at 100 Hz against the compiled PD.

The same closed loop both ways: the attitude-and-altitude PD sampled at 100 Hz on the Euler
plant, RK4 at dt = 1 ms, N runs from random tilts, recording every 10th step. One is the
compiled PD law inside the engine's loop (``control_period=0.01``); the other
``quadtrack.controllers.vectorized.NumpyPD``, called once per sample for the whole batch, the
runs integrated between samples by the stepper. Both are timed in the same process, in turn,
the best of ``--repeat`` runs each after a warm-up (compilation excluded), as vehicle-steps
per second; the ratio is the NumPy run's time over the compiled one's (1.0: as fast).

Run: ``python benchmarks/python_controller.py [--runs 4096] [--duration 2] [--threads 2]``.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import quadtrack as qt
from quadtrack.controllers import PD
from quadtrack.controllers.vectorized import NumpyPD


def _initial_states(n: int) -> np.ndarray:
    rng = np.random.default_rng(0)
    x0 = np.zeros((n, 12))
    x0[:, [0, 2, 4]] = rng.uniform(-0.5, 0.5, (n, 3))
    return x0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=4096)
    parser.add_argument("--duration", type=float, default=2.0, help="simulated seconds")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    common = {
        "initial_state": _initial_states(args.runs), "n_runs": args.runs,
        "duration": args.duration, "record_every": 10, "threads": args.threads,
        "reference": qt.Reference.constant(z=1.0),
    }  # fmt: skip
    work = args.runs * round(args.duration / 1e-3)
    runs = {
        "compiled": lambda: qt.simulate(PD(), control_period=0.01, **common),
        "numpy": lambda: qt.simulate(NumpyPD(sample_rate=100.0), **common),
    }
    times: dict[str, list[float]] = {name: [] for name in runs}
    for run in runs.values():
        run()  # warm-up: compile or load
    for _ in range(args.repeat):  # in turn, so that both see the same load
        for name, run in runs.items():
            start = time.perf_counter()
            run()
            times[name].append(time.perf_counter() - start)
    compiled, numpy = min(times["compiled"]), min(times["numpy"])
    print(json.dumps({
        "runs": args.runs, "threads": args.threads, "duration_s": args.duration,
        "compiled_pd_vehicle_steps_per_s": round(work / compiled),
        "numpy_pd_vehicle_steps_per_s": round(work / numpy),
        "compiled_over_numpy": round(numpy / compiled, 3),
    }))  # fmt: skip


if __name__ == "__main__":
    main()
