"""Every controller's default gains on every preset: hover, a 1 m step and the figure-8.

Each built-in controller flies each preset of docs/vehicles.md on the rigid-body plant (the real
presets' motor lag needs it): hover from a perturbed start, a 1 m step in x from hover, and the
built-in figure-8 at 1 m/s. A flight passes when the run completes and the signals the
controller drives end near their references. The combinations that cannot fly with the default
gains are listed in CANNOT_FLY with the reason; the test fails both when one of them starts to
fly (update the list) and when any other stops.
"""

from __future__ import annotations

import tomllib
from typing import Any

import numpy as np
import pytest

from quadtrack import controllers, scenarios
from quadtrack.engine.result import Status
from quadtrack.scenarios.builtins import builtin_text

PRESETS = ("paper", "crazyflie-2.1", "hummingbird", "px4-sih-1kg")
NAMES = tuple(controllers.REGISTRY)
# x, y, z of the state (eq. 5 order) and of the reference's channels.
POSITION = [8, 10, 6]
REFERENCE_POSITION = [4, 5, 3]

# The SIH quadrotor turns about z by at most (d/b) m g / Iz = 6.5 rad/s^2 while holding its
# weight (the Crazyflie 307, the Hummingbird 17), through a 50 ms motor lag. In these flights
# the lagging rotors' yaw torque runs yaw away (50 to 100 deg) and the rotors saturate at 0 or
# omega_max; with tau_m = 0, or ten times SIH_Q_MAX (d), each of them flies. Softer yaw gains
# are no rule for all: a yaw loop four times slower flies SMC-BS on all three, but leaves
# NTSMC's figure-8 failing and makes STA-SMC's fail.
SIH_LAG = "px4-sih-1kg: 6.5 rad/s^2 of yaw authority through a 50 ms motor lag"
CANNOT_FLY: dict[tuple[str, str, str], str] = {
    ("px4-sih-1kg", "hover", "smc-bs"): SIH_LAG,
    ("px4-sih-1kg", "hover", "sta-smc"): SIH_LAG,
    ("px4-sih-1kg", "figure8", "smc-bs"): SIH_LAG,
    ("px4-sih-1kg", "figure8", "ntsmc"): SIH_LAG,
}


def _hover(preset: str) -> dict[str, Any]:
    return {
        "name": "hover", "duration": 5.0, "plant": "rigid-body", "controllers": list(NAMES),
        "vehicle": {"preset": preset},
        "initial": {"z": 1.2, "x": 0.2, "y": -0.2, "phi": 0.2, "theta": -0.2, "psi": 0.1},
        "reference": [{"channel": "z", "initial": 1.0, "segments": []}],
    }  # fmt: skip


def _step(preset: str) -> dict[str, Any]:
    return {
        "name": "step", "duration": 8.0, "plant": "rigid-body", "controllers": list(NAMES),
        "vehicle": {"preset": preset}, "initial": {"z": 1.0},
        "reference": [{"channel": "z", "initial": 1.0, "segments": []},
                      {"channel": "x", "segments": [{"start": 1.0, "target": 1.0}]}],
    }  # fmt: skip


def _figure8(preset: str) -> dict[str, Any]:
    data = tomllib.loads(builtin_text("figure8"))
    data.update(vehicle={"preset": preset}, plant="rigid-body", controllers=list(NAMES))
    return data


FLIGHTS = {"hover": _hover, "step": _step, "figure8": _figure8}
TOLERANCE = {"hover": 0.05, "step": 0.05, "figure8": 0.25}  # final position error [m]


def _flies(preset: str, flight: str, name: str) -> tuple[bool, str]:
    scenario = scenarios.parse(FLIGHTS[flight](preset), flight)
    run = scenario.run(name)
    if run.status != Status.COMPLETED:
        return False, run.message()
    # Where it ends: near the reference on each position axis it drives (the PD drives z
    # only). The figure-8's reference still moves: PID, with no drag feed-forward, trails it
    # by 14 cm on the SIH quadrotor (1 s drag time constant).
    signals = controllers.controlled_signals(scenario.controller(name))
    drives = [axis for axis in "xyz" if axis in signals]
    index = ["xyz".index(axis) for axis in drives]
    error = np.abs(run.state[-1, POSITION] - run.reference[-1, REFERENCE_POSITION, 0])[index]
    return bool(np.all(error < TOLERANCE[flight])), f"final position error {error} m on {drives}"


@pytest.mark.slow
@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("flight", list(FLIGHTS))
def test_every_default_controller_flies_every_preset(preset: str, flight: str) -> None:
    outcome = {name: _flies(preset, flight, name) for name in NAMES}
    expected = {name: (preset, flight, name) not in CANNOT_FLY for name in NAMES}
    wrong = {name: detail for name, (flies, detail) in outcome.items() if flies != expected[name]}
    assert not wrong, wrong
