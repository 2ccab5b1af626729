"""Fault injection: every termination status and every event, provoked on purpose.

Each test builds the fault from first principles (a law that breaks, a loop made unstable by
construction, a state or command placed at the singularity) and checks that the engine
reports it with the right time and state, keeps the other runs of a batch intact, and never
hands out a NaN where a number is promised.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

import quadtrack as qt
from quadtrack import codes
from quadtrack.controllers import SMCBS, ZERO_MEMORY, make
from quadtrack.errors import ParameterError


@njit(error_model="numpy")
def _positive_altitude_feedback(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    # U1 = m g + m k dz: dz' = k dz - (drag), an exponentially unstable altitude loop.
    m, g, k = gains[0], gains[1], gains[2]
    return (m * g + m * k * x[7], 0.0, 0.0, 0.0, 0.0, 0.0), ZERO_MEMORY


@njit(error_model="numpy")
def _hover(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    return (gains[0], 0.0, 0.0, 0.0, 0.0, 0.0), ZERO_MEMORY


@njit(error_model="numpy")
def _roll_kick(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    # Hover thrust and a U2 so large that rotor 2 would need a negative squared speed.
    return (gains[0], gains[1], 0.0, 0.0, 0.0, 0.0), ZERO_MEMORY


def test_unstable_loop_is_reported_when_it_runs_away(params: qt.QuadrotorParams) -> None:
    k = 5.0
    x0 = np.zeros(12)
    x0[7] = 1.0
    r = qt.simulate(
        _positive_altitude_feedback,
        gains=(params.m, params.g, k),
        params=params,
        initial_state=x0,
        duration=5.0,
    )
    assert r.statuses() == [qt.Status.UNSTABLE]
    # Without drag dz = e^{kt} (and z = (e^{kt} - 1)/k < dz): dz is the first state past 1e4,
    # at t = ln(1e4)/k; drag K4 l/m slows it a little, so no earlier and within a few percent.
    drag_free = math.log(1e4) / k
    assert drag_free <= float(r.t_end) < 1.05 * drag_free
    assert np.abs(r.final_state).max() == abs(r.final_state[7]) <= 1e4
    assert np.all(np.isfinite(r.state))
    assert "unstable" in r.message() and "exceeded 10000" in r.message()


def test_runaway_bound_is_the_users(params: qt.QuadrotorParams) -> None:
    x0 = np.zeros(12)
    x0[7] = 1.0
    gains = (params.m, params.g, 5.0)
    kwargs = {"gains": gains, "params": params, "initial_state": x0, "duration": 5.0}
    low = qt.simulate(_positive_altitude_feedback, runaway=10.0, **kwargs)  # type: ignore[arg-type]
    high = qt.simulate(_positive_altitude_feedback, **kwargs)  # type: ignore[arg-type]
    assert low.statuses() == [qt.Status.UNSTABLE] and low.t_end < high.t_end
    with pytest.raises(ParameterError, match="runaway"):
        qt.simulate(_positive_altitude_feedback, runaway=-1.0, **kwargs)  # type: ignore[arg-type]


def test_statuses_are_counted_separately_in_a_batch(params: qt.QuadrotorParams) -> None:
    # One batch holding a completed, a left-envelope and an unstable run (and padding lanes).
    x0 = np.zeros((3, 12))
    x0[1, 0] = 1.5707  # just inside 90 deg roll with no torque to hold it: falls out
    x0[1, 1] = 1.0
    x0[2, 7] = 50.0  # climbing fast with positive feedback: runs away
    gains = (params.m, params.g, 0.0)
    base = qt.simulate(
        _positive_altitude_feedback, gains=gains, params=params, initial_state=x0[:2],
        duration=1.0,
    )  # fmt: skip
    assert base.statuses() == [qt.Status.COMPLETED, qt.Status.LEFT_ENVELOPE]
    r = qt.simulate(
        _positive_altitude_feedback, gains=(params.m, params.g, 20.0), params=params,
        initial_state=x0, duration=1.0,
    )  # fmt: skip
    assert r.statuses()[1:] == [qt.Status.LEFT_ENVELOPE, qt.Status.UNSTABLE]
    counts = r.status_counts()
    assert sum(counts.values()) == 3 and counts["unstable"] == 1 and counts["left_envelope"] == 1


def test_thrust_singularity_event(params: qt.QuadrotorParams) -> None:
    x0 = np.zeros(12)
    x0[0] = 1.5  # cos(1.5) = 0.0707 < 0.1
    hover = (params.m * params.g,)
    r = qt.simulate(_hover, gains=hover, params=params, initial_state=x0, duration=0.05)
    events = dict(r.run_events())
    assert events[qt.Event.THRUST_SINGULAR] == 0.0
    np.testing.assert_array_equal(r.event_state[qt.Event.THRUST_SINGULAR.index], x0)
    # Just outside the threshold: cos(phi) = 0.1 exactly is not below it.
    x0[0] = math.acos(codes.THRUST_COS_FLOOR) - 1e-9
    calm = qt.simulate(_hover, gains=hover, params=params, initial_state=x0, duration=0.001)
    assert qt.Event.THRUST_SINGULAR not in dict(calm.run_events())
    assert "thrust_singular from t = 0 s" in r.message()


def test_tilt_domain_event_from_a_far_position_target(params: qt.QuadrotorParams) -> None:
    # A 100 m step in x: the position loop of SMC-BS asks for more than horizontal thrust.
    far = qt.Reference(initial={"x": 100.0})
    r = qt.simulate(SMCBS(), params=params, reference=far, duration=0.2)
    times = dict(r.run_events())
    assert times[qt.Event.TILT_DOMAIN] == 0.0
    near = qt.simulate(SMCBS(), params=params, reference=qt.Reference(initial={"x": 0.1}),
                       duration=0.2)  # fmt: skip
    assert qt.Event.TILT_DOMAIN not in dict(near.run_events())
    # The run goes on: an event is recorded, not a termination.
    assert r.statuses() == [qt.Status.COMPLETED]


def test_rotor_limit_event_and_its_first_time(params: qt.QuadrotorParams) -> None:
    hover = params.m * params.g
    # U2 = b (W4 - W2) with W2 + W4 = U1 / (2 b) at zero yaw torque: W2 < 0 once U2 > U1 / 2.
    x0 = np.zeros((2, 12))
    ok = qt.simulate(_roll_kick, gains=(hover, 0.49 * hover), params=params, duration=0.01)
    assert ok.run_events() == []
    bad = qt.simulate(_roll_kick, gains=(hover, 0.51 * hover), params=params,
                      initial_state=x0, duration=0.01)  # fmt: skip
    assert bad.event_counts() == {
        "thrust_singular": 0, "tilt_domain": 0, "rotor_limit": 2, "euler_singular": 0,
    }  # fmt: skip
    assert bad.event_time[0, qt.Event.ROTOR_LIMIT.index] == 0.0
    assert np.isnan(bad.event_time[0, qt.Event.TILT_DOMAIN.index])


def test_rotor_limit_event_with_rotor_limits(params: qt.QuadrotorParams) -> None:
    # Rotors with 10 % of speed to spare above hover: a 1 m climb at once asks for more.
    hover_speed = math.sqrt(params.m * params.g / (4 * params.b))
    weak = qt.QuadrotorParams.preset("os4", omega_min=0.0, omega_max=1.1 * hover_speed)
    climb = qt.Reference(initial={"z": 1.0})
    r = qt.simulate(make("lqr"), params=weak, reference=climb, duration=0.05)
    assert dict(r.run_events())[qt.Event.ROTOR_LIMIT] == 0.0
    assert np.all(r.rotor_speeds <= 1.1 * hover_speed * (1 + 1e-12))
    assert np.max(r.rotor_speeds) == pytest.approx(1.1 * hover_speed, rel=1e-12)


def test_event_state_is_the_true_state_at_the_event(params: qt.QuadrotorParams) -> None:
    # The roll kick starts at t = 0.3 s; the recorded state then is the event's state.
    @njit(error_model="numpy")
    def late_kick(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
        return (gains[0], gains[1] if t >= 0.3 else 0.0, 0.0, 0.0, 0.0, 0.0), ZERO_MEMORY

    x0 = np.zeros(12)
    x0[2] = 0.1
    r = qt.simulate(late_kick, gains=(params.m * params.g, 0.6 * params.m * params.g),
                    params=params, initial_state=x0, duration=0.5)  # fmt: skip
    e = qt.Event.ROTOR_LIMIT.index
    assert r.event_time[e] == pytest.approx(0.3)
    np.testing.assert_array_equal(r.event_state[e], r.state[300])


def test_events_and_statuses_survive_save_and_load(tmp_path, params: qt.QuadrotorParams) -> None:  # type: ignore[no-untyped-def]
    far = qt.Reference(initial={"x": 100.0})
    r = qt.simulate(SMCBS(), params=params, reference=far, duration=0.1)
    back = qt.load_results(qt.save_results(tmp_path / "r.npz", {"far": r}))["far"]
    assert back.message() == r.message() and back.runaway == r.runaway
    np.testing.assert_array_equal(back.event_time, r.event_time)
