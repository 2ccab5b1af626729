"""The MPCs as registered controllers, flown by the engine as every command flies them.

``tests/test_mpc.py`` and ``tests/test_nmpc.py`` check the controllers' formulas in a loop of
their own; here they fly the built-in scenarios through :meth:`Scenario.run` (the sampled
Python-controller path of :func:`quadtrack.simulate`), on both plants, where the rotor limit is
what decides: the plant's clipping must never engage.
"""

from __future__ import annotations

import numpy as np
import pytest

from quadtrack import codes, scenarios

pytest.importorskip("osqp")


def _limited(name: str, plant: str) -> tuple[object, float]:
    scenario = scenarios.load("figure8-fast")
    if plant != scenario.plant:
        scenario = scenarios.on_plant(scenario, plant)
    assert scenario.params.omega_max == 200.0  # the scenario's point: rotors limited
    return scenario.run(name), scenario.params.omega_max


@pytest.mark.parametrize("plant", ["euler", "rigid-body"])
@pytest.mark.parametrize("name", ["mpc", pytest.param("nmpc", marks=[pytest.mark.slow])])
def test_figure8_fast_is_flown_without_the_rotor_limit_engaging(name: str, plant: str) -> None:
    if name == "nmpc":
        pytest.importorskip("casadi")
    result, limit = _limited(name, plant)
    assert result.statuses()[0].name == "COMPLETED", result.message()  # type: ignore[attr-defined]
    labels = [e.label for e, _ in result.run_events()]  # type: ignore[attr-defined]
    assert "rotor_limit" not in labels, labels
    assert not np.any(result.events & codes.ROTOR_LIMIT)  # type: ignore[attr-defined]
    speeds = result.rotor_speeds  # type: ignore[attr-defined]
    assert speeds.max() <= limit * (1.0 + 1e-9)
    assert speeds.max() > 0.9 * limit  # the path asks for the limit: the constraint is active


def test_a_start_beyond_the_tilt_bound_falls_back_and_is_reported() -> None:
    """Scenario I starts 57 deg tilted, past the 45 deg bound on the predicted tilt: the first
    QPs have no solution; each such sample falls back (an event), and the run goes on."""
    scenario = scenarios.load("I")
    result = scenario.run("mpc")
    assert result.statuses()[0].name == "COMPLETED"
    events = result.metadata["controller_events"]
    assert events["count"] >= 1
    first = events["first"][0]
    assert first["t"] == 0.0 and first["action"] in ("last_plan", "lqr")
    assert first["status"] != "solved"
    compute = result.metadata["compute"]
    assert compute["calls"] == 501 and compute["period_s"] == 0.02
