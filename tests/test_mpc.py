"""Linear MPC (controllers/mpc.py): discretisation, LQR equivalence, rotor limits, fallback."""

from __future__ import annotations

import dataclasses
import math

import control
import numpy as np
import pytest
from scipy.signal import cont2discrete

import quadtrack as qt
from quadtrack import dynamics, scenarios
from quadtrack.controllers.mpc import (
    SOLVED,
    UNCONSTRAINED,
    LinearMPC,
    MPCOptions,
    discretize,
    mixer_matrix,
    nominal_input,
)
from quadtrack.controllers.mpc_path import PathMPC
from quadtrack.errors import ParameterError

HOVER_REF = np.zeros(18)


@pytest.fixture(scope="module")
def fast_vehicle() -> qt.QuadrotorParams:
    """The figure8-fast scenario's vehicle: rotors limited to 200 rad/s."""
    vehicle = scenarios.load("figure8-fast").params
    assert vehicle.omega_max == 200.0
    return vehicle


def test_exact_discretisation_matches_scipy_zero_order_hold() -> None:
    params = qt.QuadrotorParams.preset("os4")
    # Away from hover, so that A has its attitude couplings and gyroscopic terms.
    state = np.random.default_rng(3).normal(scale=0.3, size=12)
    a, b = dynamics.linearize(state, dynamics.hover_inputs(params) * 1.1, params)
    a_d, b_d = discretize(a, b, 0.02)
    expected_a, expected_b, *_ = cont2discrete(
        (a, b, np.eye(12), np.zeros((12, 4))), 0.02, method="zoh"
    )
    np.testing.assert_allclose(a_d, expected_a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b_d, expected_b, rtol=0, atol=1e-12)


def test_mixer_matrix_is_unmix() -> None:
    params = qt.QuadrotorParams.preset("paper")
    speeds = np.random.default_rng(4).uniform(50.0, 250.0, size=(5, 4))
    np.testing.assert_allclose(
        (mixer_matrix(params) @ (speeds**2).T).T, dynamics.unmix(speeds, params), rtol=1e-14
    )


@pytest.mark.parametrize(("first", "status"), [(False, SOLVED), (True, UNCONSTRAINED)])
def test_unconstrained_first_move_is_the_discrete_lqr_move(
    fast_vehicle: qt.QuadrotorParams, first: bool, status: int
) -> None:
    """Constraints present but inactive: with the DARE as terminal cost the horizon's optimum
    is the infinite-horizon one, so the first move is python-control's dlqr move, from the QP
    (OSQP, polished) and from the rollout check that skips it."""
    mpc = LinearMPC(MPCOptions(unconstrained_first=first))
    mpc.start(fast_vehicle, 6)
    weights = mpc.options.weights
    k, _, _ = control.dlqr(mpc.a_d, mpc.b_d, np.diag(weights.q), np.diag(weights.r))
    errors = np.random.default_rng(7).normal(scale=0.02, size=(6, 12))
    commands = mpc(0.0, errors, HOVER_REF)
    assert np.all(mpc.statuses == status)
    np.testing.assert_allclose(
        commands - dynamics.hover_inputs(fast_vehicle), -errors @ k.T, rtol=1e-6, atol=1e-12
    )
    # Inactive indeed: the rotor speeds of these moves are well inside the limits.
    assert dynamics.mix(commands, fast_vehicle).max() < 0.9 * 200.0


def test_skipping_the_qp_where_no_constraint_is_active_changes_no_move(
    fast_vehicle: qt.QuadrotorParams,
) -> None:
    """States from well inside to far outside the constraints: the same plans either way."""
    states = np.random.default_rng(11).normal(size=(40, 12)) * np.geomspace(0.01, 0.6, 40)[:, None]
    plans = []
    for first in (False, True):
        mpc = LinearMPC(MPCOptions(unconstrained_first=first))
        mpc.start(fast_vehicle, 40)
        mpc(0.0, states, HOVER_REF)
        plans.append(mpc.plans)
        statuses = mpc.statuses
    assert np.sum(statuses == UNCONSTRAINED) >= 5 and np.sum(statuses == SOLVED) >= 5
    np.testing.assert_allclose(plans[1], plans[0], rtol=1e-6, atol=1e-9)


def test_nominal_input_keeps_the_model_on_a_path(fast_vehicle: qt.QuadrotorParams) -> None:
    """At the path's flat state, the model driven by the nominal input accelerates as the
    path does, in all six channels (the translation checks U1 and the flat attitude)."""
    scenario = scenarios.load("figure8-fast")
    times = np.array([0.3, 1.1, 2.7])
    refs = scenario.reference.evaluate(times, fast_vehicle).reshape(-1, 18)
    for ref in refs:
        rates = dynamics.derivatives(ref[[0, 1, 3, 4, 6, 7, 9, 10, 12, 13, 15, 16]],
                                     nominal_input(ref, fast_vehicle), fast_vehicle)  # fmt: skip
        np.testing.assert_allclose(rates[1::2], ref[[2, 5, 8, 11, 14, 17]], rtol=0, atol=1e-9)


def _closed_loop(
    mpc: LinearMPC, vehicle: qt.QuadrotorParams, duration: float, offset: np.ndarray
) -> np.ndarray:
    """Fly figure8-fast from ``offset`` off its start; the unclipped rotor speeds, per sample.

    RK4 at 1 ms between the 50 Hz samples, on the NumPy model with the commands held.
    """
    scenario = scenarios.load("figure8-fast")
    period = 1.0 / mpc.sample_rate
    times = np.arange(0.0, duration, period)
    refs = scenario.reference.evaluate(times, vehicle).reshape(-1, 18)
    unlimited = dataclasses.replace(vehicle, omega_max=None)  # mix() would clip
    state = (scenario.initial_state + offset)[None]
    mpc.start(vehicle, 1)
    steps, speeds = 20, []
    dt = period / steps
    for t, ref in zip(times, refs, strict=True):
        u = mpc(t, state, ref)
        speeds.append(dynamics.mix(u, unlimited))
        for _ in range(steps):
            k1 = dynamics.derivatives(state, u, vehicle)
            k2 = dynamics.derivatives(state + dt / 2 * k1, u, vehicle)
            k3 = dynamics.derivatives(state + dt / 2 * k2, u, vehicle)
            k4 = dynamics.derivatives(state + dt * k3, u, vehicle)
            state = state + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert np.all(np.isfinite(state))
    return np.array(speeds)


def test_closed_loop_keeps_every_rotor_within_its_limit(fast_vehicle: qt.QuadrotorParams) -> None:
    """Half a metre off the path's start: the hover LQR weights alone would ask 250 rad/s."""
    offset = np.zeros(12)
    offset[6], offset[8] = -0.5, 0.5
    mpc = LinearMPC()
    speeds = _closed_loop(mpc, fast_vehicle, 2.0, offset)
    assert mpc.events == []
    assert set(np.unique(mpc.statuses)) == {SOLVED, UNCONSTRAINED}  # both paths were taken
    assert speeds.max() <= 200.0
    assert speeds.max() > 0.99 * 200.0  # the limit was reached: the constraint did the work


@pytest.mark.parametrize(("first", "status"), [(False, SOLVED), (True, UNCONSTRAINED)])
def test_path_mpc_first_move_is_the_local_models_discrete_lqr_move(
    fast_vehicle: qt.QuadrotorParams, first: bool, status: int
) -> None:
    """Linearised at a fast path's reference (21° pitch, 1.8 rad/s roll rate): where nothing
    is active, the first move is python-control's dlqr move for that point's exact ZOH model."""
    ref = scenarios.load("figure8-fast").reference.evaluate([1.0], fast_vehicle).reshape(18)
    state, u_ref = ref[[0, 1, 3, 4, 6, 7, 9, 10, 12, 13, 15, 16]], nominal_input(ref, fast_vehicle)
    a, b = dynamics.linearize(state, u_ref, fast_vehicle)
    a_d, b_d, *_ = cont2discrete((a, b, np.eye(12), np.zeros((12, 4))), 0.02, method="zoh")
    mpc = PathMPC(MPCOptions(unconstrained_first=first))
    weights = mpc.options.weights
    k, _, _ = control.dlqr(a_d, b_d, np.diag(weights.q), np.diag(weights.r))
    errors = np.random.default_rng(8).normal(scale=0.01, size=(5, 12))
    mpc.start(fast_vehicle, 5)
    commands = mpc(1.0, state + errors, ref)
    assert np.all(mpc.statuses == status)
    np.testing.assert_allclose(commands - u_ref, -errors @ k.T, rtol=1e-6, atol=1e-10)


def test_path_mpc_keeps_every_rotor_within_its_limit(fast_vehicle: qt.QuadrotorParams) -> None:
    offset = np.zeros(12)
    offset[6], offset[8] = -0.5, 0.5
    mpc = PathMPC()
    speeds = _closed_loop(mpc, fast_vehicle, 2.0, offset)
    assert mpc.events == []
    assert 0.99 * 200.0 < speeds.max() <= 200.0


def test_infeasible_start_falls_back_without_crashing(fast_vehicle: qt.QuadrotorParams) -> None:
    """Tilted past the bound, beyond what one period of limited rotors can undo: OSQP reports
    the QP infeasible, and with no earlier plan the LQR move inside the rotor limits is used."""
    mpc = LinearMPC()
    mpc.start(fast_vehicle, 2)
    state = np.zeros((2, 12))
    state[0, 2] = math.radians(mpc.options.max_tilt_deg + 15.0)
    commands = mpc(0.0, state, HOVER_REF)
    assert mpc.statuses[0, 0] not in (SOLVED, UNCONSTRAINED)
    assert mpc.statuses[0, 1] == UNCONSTRAINED
    assert [(event.run, event.action) for event in mpc.events] == [(0, "lqr")]
    assert "infeasible" in mpc.events[0].status
    speeds = np.sqrt(np.linalg.solve(mixer_matrix(fast_vehicle), commands[0]))
    assert np.all(speeds <= 200.0)


def test_failed_solve_replays_the_last_feasible_plan(fast_vehicle: qt.QuadrotorParams) -> None:
    mpc = LinearMPC()
    mpc.start(fast_vehicle, 1)
    state = np.zeros((1, 12))
    state[0, 7] = 0.5  # climbing: a non-trivial plan
    mpc(0.0, state, HOVER_REF)
    plan = mpc.plans[0]
    state[0, 0] = math.radians(mpc.options.max_tilt_deg + 15.0)
    second = mpc(0.02, state, HOVER_REF)
    third = mpc(0.04, state, HOVER_REF)
    assert [event.action for event in mpc.events] == ["last_plan", "last_plan"]
    np.testing.assert_array_equal(second[0], plan[1])
    np.testing.assert_array_equal(third[0], plan[2])
    assert mpc.solve_times.shape == mpc.statuses.shape == (3, 1)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("horizon", 0, "MPCOptions.horizon must be an integer >= 1, got 0"),
        ("sample_rate", -50.0, "MPCOptions.sample_rate must be > 0, got -50.0"),
        ("max_tilt_deg", 90.0, "MPCOptions.max_tilt_deg must be < 90, got 90.0"),
    ],
)
def test_bad_options_are_refused_naming_the_field(field: str, value: object, message: str) -> None:
    with pytest.raises(ParameterError, match=f"^{message}$"):
        MPCOptions(**{field: value})
