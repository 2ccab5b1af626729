"""The MPCs as registered controllers, flown by the engine as every command flies them.

``tests/test_mpc.py`` and ``tests/test_nmpc.py`` check the controllers' formulas in a loop of
their own; here they fly the built-in scenarios through :meth:`Scenario.run` (the sampled
Python-controller path of :func:`quadtrack.simulate`), on both plants, where the rotor limit is
what decides: the plant's clipping must never engage.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from quadtrack import codes, scenarios

pytest.importorskip("osqp")


def _limited(plant: str, offset: bool = False) -> scenarios.Scenario:
    """figure8-fast on ``plant``; with ``offset``, from half a metre below and beside the
    path's start, which the hover LQR's weights answer with more than the rotors give."""
    scenario = scenarios.load("figure8-fast")
    if plant != scenario.plant:
        scenario = scenarios.on_plant(scenario, plant)
    assert scenario.params.omega_max == 200.0  # the scenario's point: rotors limited
    if offset:
        start = scenario.initial_state.copy()
        start[6] -= 0.5
        start[8] += 0.5
        scenario = dataclasses.replace(scenario, initial_state=start)
    return scenario


def _within_limits(scenario: scenarios.Scenario, name: str) -> float:
    """The run's largest recorded rotor speed [rad/s], after checking it never engaged the
    plant's clipping."""
    result = scenario.run(name)
    assert result.statuses()[0].name == "COMPLETED", result.message()
    labels = [e.label for e, _ in result.run_events()]
    assert "rotor_limit" not in labels, labels
    assert not np.any(result.events & codes.ROTOR_LIMIT)
    assert result.rotor_speeds.max() <= 200.0 * (1.0 + 1e-9)
    return float(result.rotor_speeds.max())


@pytest.mark.parametrize("plant", ["euler", "rigid-body"])
@pytest.mark.parametrize("name", ["mpc", pytest.param("nmpc", marks=[pytest.mark.slow])])
def test_figure8_fast_is_flown_without_the_rotor_limit_engaging(name: str, plant: str) -> None:
    if name == "nmpc":
        pytest.importorskip("casadi")
    _within_limits(_limited(plant), name)


@pytest.mark.parametrize("plant", ["euler", "rigid-body"])
def test_where_the_lqr_is_clipped_the_mpc_stays_within_the_limit(plant: str) -> None:
    scenario = _limited(plant, offset=True)
    lqr = scenario.run("lqr")
    assert "rotor_limit" in [e.label for e, _ in lqr.run_events()]  # the plant clipped it
    assert _within_limits(scenario, "mpc") > 0.99 * 200.0  # at the limit: the constraint acts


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
