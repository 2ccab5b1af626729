"""Engine throughput: single-run steps/s and batched vehicle-steps/s, against solve_ivp.

The closed loop is the model with the attitude-and-altitude PD controller, float64, RK4 at
dt = 1 ms, continuous control, recording every 100th step, on each plant: the paper's Euler
model and the rigid body (quaternion, body rates, rotors lagging with tau_m = 20 ms); the
rigid body's column gives its throughput as a fraction of the Euler plant's, measured in the
same run. The baseline is the same closed
loop through ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-9) restarted at every 1 ms control
period with the command held, the usual way a sampled controller is simulated with SciPy; its
right-hand side is quadtrack's compiled model. Each figure is
the best of ``--repeat`` timed runs after a warm-up (compilation excluded).

Run: ``python benchmarks/engine.py [--duration 10] [--batch 1 100 10000]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
from scipy.integrate import solve_ivp

import quadtrack as qt
from quadtrack import layout
from quadtrack.controllers import PD
from quadtrack.kernels.laws.pd import pd_law
from quadtrack.kernels.model import coupled

STILL_AIR = (0.0, 0.0, 0.0)  # the model's air velocity [m/s]: no wind


def _initial_states(n: int) -> np.ndarray:
    rng = np.random.default_rng(0)
    x0 = np.zeros((n, 12))
    x0[:, [0, 2, 4]] = rng.uniform(-0.5, 0.5, (n, 3))
    return x0


def _best(fn, repeat: int) -> float:  # type: ignore[no-untyped-def]
    fn()
    return min(_timed(fn) for _ in range(repeat))


def _timed(fn) -> float:  # type: ignore[no-untyped-def]
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def solve_ivp_rate(params: qt.QuadrotorParams, duration: float, dt: float) -> float:
    """Steps/s of the PD closed loop through solve_ivp, restarted each control period."""
    bound = PD().bind(params, "coupled")
    gains = tuple(bound.gains)
    # The compiled model itself as right-hand side: the baseline pays for solve_ivp, not for
    # a slow model.
    coef = tuple(layout.coefficients(params))
    ref = (0.0,) * 9 + (1.0,) + (0.0,) * 8
    x = _initial_states(1)[0]
    n_steps = round(duration / dt)
    # Compiled (or loaded) before the clock starts: the baseline pays for solve_ivp only.
    u, _ = pd_law(0.0, tuple(x), ref, gains, qt.controllers.ZERO_MEMORY)
    coupled(tuple(x), u, coef, STILL_AIR)
    start = time.perf_counter()
    for n in range(n_steps):
        u, _ = pd_law(n * dt, tuple(x), ref, gains, qt.controllers.ZERO_MEMORY)
        sol = solve_ivp(
            lambda t, y, u=u: np.array(coupled(tuple(y), u, coef, STILL_AIR)[0]),
            (n * dt, (n + 1) * dt),
            x,
            rtol=1e-9,
            atol=1e-12,
        )
        x = sol.y[:, -1]
    return n_steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds")
    parser.add_argument("--batch", type=int, nargs="+", default=[1, 100, 10_000])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--baseline-seconds", type=float, default=1.0,
                        help="simulated seconds for the (slow) solve_ivp baseline")  # fmt: skip
    args = parser.parse_args()
    params = qt.QuadrotorParams.preset("os4")
    vehicles = {"euler": params, "rigid-body": dataclasses.replace(params, tau_m=0.02)}
    reference = qt.Reference.constant(z=1.0)
    dt = 1e-3
    n_steps = round(args.duration / dt)

    def rates(n: int) -> dict[str, float]:
        """Vehicle-steps/s of ``n`` runs on each plant (a single run for n = 1)."""
        x0 = _initial_states(n) if n > 1 else _initial_states(1)[0]
        out = {}
        for plant, vehicle in vehicles.items():

            def job(plant: str = plant, vehicle: qt.QuadrotorParams = vehicle) -> None:
                qt.simulate(PD(), params=vehicle, initial_state=x0, reference=reference,
                            n_runs=n if n > 1 else None, duration=args.duration, dt=dt,
                            record_every=100, plant=plant)  # fmt: skip

            out[plant] = n * n_steps / _best(job, args.repeat)
        return out

    baseline = solve_ivp_rate(params, args.baseline_seconds, dt)
    print(f"solve_ivp per control period : {baseline:14,.0f} steps/s (baseline, Euler plant)")
    print(f"{'':29}   {'euler':>14}   {'rigid-body':>14}   rigid/euler")
    for n in [1, *(k for k in args.batch if k != 1)]:
        r = rates(n)
        label = "single run" if n == 1 else f"batch N={n}"
        print(
            f"quadtrack {label:<19} : {r['euler']:14,.0f}   {r['rigid-body']:14,.0f}   "
            f"{r['rigid-body'] / r['euler']:.2f}  ({r['euler'] / baseline:,.0f}x baseline)"
        )


if __name__ == "__main__":
    main()
