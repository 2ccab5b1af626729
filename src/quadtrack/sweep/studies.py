"""The built-in studies: sweeps run by name (``quadtrack sweep speed-paper``), defined as data.

A study is a scenario, its ``--set`` axes, and optionally the controllers, the Monte Carlo
runs per cell and the x axis of its figures; :data:`STUDIES` is the one table of them, so a
new study is a new entry. A study's name is never a built-in scenario's (that name sweeps the
scenario).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Study:
    """A sweep run by name: what ``quadtrack sweep SCENARIO --set …`` it stands for."""

    scenario: str  # a built-in scenario name (or a file path)
    sets: tuple[str, ...]  # the --set axes, "KEY=VALUES" (quadtrack.sweep.axes.Axis.parse)
    about: str  # one line: the question it answers
    controllers: tuple[str, ...] | None = None  # default: the scenario's
    montecarlo: int | None = None  # perturbed runs per cell; None: one run per cell
    against: str = "value"  # x axis of the figures: the first key's "value" or "peak-speed"


# The lemniscate's peak speed is (2π / period) √(L²/4 + W²) = 17.77 m / period for the built-in
# 4 m x 2 m figure-8, so these periods give 0.49 … 7.9 m/s; the paper's vehicle has no rotor
# limit in figure8, so the tilt limits and the envelope decide where each controller fails.
STUDIES: dict[str, Study] = {
    "speed-paper": Study(
        scenario="figure8",
        sets=("path.period=36,18,12,9,6,4.5,3.6,3,2.6,2.25",),
        about="the figure-8 on the paper's vehicle at peak speeds 0.5-7.9 m/s: tracking error "
        "against speed",
        controllers=("smc-bs", "lqr", "backstepping", "pid", "pd", "sta-smc", "ntsmc", "geometric"),
        against="peak-speed",
    ),
    # The same speeds on two real vehicles (docs/vehicles.md), each on the rigid body with its
    # own motor lag and rotor limits: where each controller loses the path is now also where
    # the rotors run out.
    "speed": Study(
        scenario="figure8",
        sets=(
            "path.period=36,18,12,9,6,4.5,3.6,3,2.6,2.25",
            "vehicle.preset=crazyflie-2.1,hummingbird",
            "plant=rigid-body",
        ),
        about="the figure-8 on the Crazyflie 2.1 and the AscTec Hummingbird at peak speeds "
        "0.5-7.9 m/s: tracking error against speed",
        controllers=("smc-bs", "lqr", "backstepping", "pid", "sta-smc", "ntsmc", "geometric"),
        against="peak-speed",
    ),
    # The helix in a mean wind along x of 0-10 m/s with Dryden turbulence at 10 m whose wind
    # speed at 6 m is the mean wind's (w20 left to its default: calm air is still, a 10 m/s
    # wind carries sigma_u = 1.9 m/s), on the PX4 SIH quadrotor (its linear drag is what the
    # wind pushes on; the Crazyflie and Hummingbird presets carry no linear drag), 100
    # perturbed runs per point.
    "wind": Study(
        scenario="helix",
        sets=(
            "wind.steady=[0.0,0.0,0.0],[1.0,0.0,0.0],[2.0,0.0,0.0],[4.0,0.0,0.0],"
            "[6.0,0.0,0.0],[8.0,0.0,0.0],[10.0,0.0,0.0]",
            "wind.dryden.height=10.0",
            "vehicle.preset=px4-sih-1kg",
            "plant=rigid-body",
        ),
        about="the helix on the PX4 SIH quadrotor in a mean wind of 0-10 m/s with Dryden "
        "turbulence of that wind: success rate and tracking error over 100 perturbed runs "
        "per point",
        controllers=("smc-bs", "lqr", "backstepping", "pid", "sta-smc", "ntsmc", "geometric"),
        montecarlo=100,
    ),
}
