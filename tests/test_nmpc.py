"""Nonlinear MPC (controllers/nmpc.py): its model is quadtrack's, limits honoured, fallback."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

import quadtrack as qt
from quadtrack import dynamics, scenarios
from quadtrack.controllers.mpc import SOLVED, STATE_OF_REFERENCE, mixer_matrix, nominal_input
from quadtrack.controllers.nmpc import NMPCOptions, NonlinearMPC, model
from quadtrack.errors import ParameterError
from test_mpc import _closed_loop

HOVER_REF = np.zeros(18)


@pytest.fixture(scope="module")
def fast_vehicle() -> qt.QuadrotorParams:
    """The figure8-fast scenario's vehicle: rotors limited to 200 rad/s."""
    return scenarios.load("figure8-fast").params


def _inputs_inside_the_limits(rng: np.random.Generator, params: qt.QuadrotorParams) -> np.ndarray:
    speeds = rng.uniform(60.0, 190.0, size=4)  # every rotor turning: Omega_r's sqrt is smooth
    return np.asarray(dynamics.unmix(speeds, params))


def test_model_is_quadtracks_derivative_at_random_states() -> None:
    params = qt.QuadrotorParams.preset("os4")
    rng = np.random.default_rng(5)
    for _ in range(20):
        state = rng.normal(scale=[0.5, 2, 0.5, 2, 1, 2, 1, 2, 1, 2, 1, 2])
        inputs = _inputs_inside_the_limits(rng, params)
        symbolic = np.asarray(model(ca.DM(state), ca.DM(inputs), params, ca)).ravel()
        expected = dynamics.derivatives(state, inputs, params)
        np.testing.assert_allclose(symbolic, expected, rtol=0, atol=1e-12)


def test_prediction_step_is_rk4_on_quadtracks_model(fast_vehicle: qt.QuadrotorParams) -> None:
    mpc = NonlinearMPC(NMPCOptions(rk4_steps=2))
    mpc.start(fast_vehicle, 1)
    rng = np.random.default_rng(6)
    state = rng.normal(scale=0.3, size=12)
    inputs = _inputs_inside_the_limits(rng, fast_vehicle)
    dt = 1.0 / (2 * mpc.sample_rate)
    expected = state
    for _ in range(2):
        k1 = dynamics.derivatives(expected, inputs, fast_vehicle)
        k2 = dynamics.derivatives(expected + dt / 2 * k1, inputs, fast_vehicle)
        k3 = dynamics.derivatives(expected + dt / 2 * k2, inputs, fast_vehicle)
        k4 = dynamics.derivatives(expected + dt * k3, inputs, fast_vehicle)
        expected = expected + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    stepped = np.asarray(mpc.step(ca.DM(state), ca.DM(inputs))).ravel()
    np.testing.assert_allclose(stepped, expected, rtol=0, atol=1e-12)


def test_on_the_reference_the_move_is_the_nominal_input(fast_vehicle: qt.QuadrotorParams) -> None:
    """A state on a fast path's reference: tracking the model's own continuation of it costs
    nothing under the nominal input, so that is the optimum (not a brake back to the point)."""
    ref = scenarios.load("figure8-fast").reference.evaluate([1.0], fast_vehicle).reshape(18)
    mpc = NonlinearMPC()
    mpc.start(fast_vehicle, 1)
    command = mpc(1.0, ref[STATE_OF_REFERENCE][None], ref)
    assert mpc.statuses[0, 0] == SOLVED
    np.testing.assert_allclose(command[0], nominal_input(ref, fast_vehicle), rtol=1e-6, atol=1e-8)


def test_closed_loop_keeps_every_rotor_within_its_limit(fast_vehicle: qt.QuadrotorParams) -> None:
    offset = np.zeros(12)
    offset[6], offset[8] = -0.5, 0.5
    mpc = NonlinearMPC()
    speeds = _closed_loop(mpc, fast_vehicle, 2.0, offset)
    assert speeds.max() <= 200.0
    assert speeds.max() > 0.99 * 200.0  # the limit was reached: the constraint did the work
    assert np.mean(mpc.statuses == SOLVED) > 0.95


def test_infeasible_start_falls_back_without_crashing(fast_vehicle: qt.QuadrotorParams) -> None:
    mpc = NonlinearMPC()
    mpc.start(fast_vehicle, 1)
    state = np.zeros((1, 12))
    state[0, 2] = math.radians(mpc.options.max_tilt_deg + 15.0)
    commands = mpc(0.0, state, HOVER_REF)
    assert mpc.statuses[0, 0] != SOLVED
    assert [(event.run, event.action) for event in mpc.events] == [(0, "lqr")]
    speeds = np.sqrt(np.linalg.solve(mixer_matrix(fast_vehicle), commands[0]))
    assert np.all(speeds <= 200.0)


def test_bad_options_are_refused_naming_the_field() -> None:
    with pytest.raises(ParameterError, match=r"^NMPCOptions.rk4_steps must be an integer >= 1"):
        NMPCOptions(rk4_steps=0)
