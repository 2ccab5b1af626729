"""The stepper: the same physics as ``simulate`` bit for bit, resets, command levels."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import quadtrack as qt
from quadtrack import codes
from quadtrack.controllers import PD
from quadtrack.disturbances import Sinusoid
from quadtrack.engine.stepper import RateLoop, Stepper
from quadtrack.errors import QuadtrackError
from quadtrack.wind import Dryden, Gust, Wind

N = 37  # more than two blocks, the last one padded


def _starts(n: int, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x0 = np.zeros((n, 12))
    x0[:, [0, 2, 4]] = rng.uniform(-0.3, 0.3, (n, 3))
    x0[:, [1, 3, 5]] = rng.uniform(-1.0, 1.0, (n, 3))
    x0[:, 6] = rng.uniform(-1.0, 1.0, n)
    return x0


@pytest.mark.parametrize("plant", ["euler", "rigid-body"])
def test_pd_commands_at_100_hz_give_simulate_bit_for_bit(plant: str) -> None:
    # simulate in sampled mode records the held command (applied as given: no rotor limits,
    # instant rotors); the stepper fed those commands 10 steps at a time must land on every
    # sample exactly, with the same events, since it runs the same passes.
    x0 = _starts(N)
    params = [qt.QuadrotorParams.preset("paper", m=0.23 + 0.002 * k) for k in range(N)]
    r = qt.simulate(PD(), params=params, initial_state=x0, n_runs=N, duration=1.0, dt=1e-3,
                    control_period=0.01, plant=plant, nominal=params[0])  # fmt: skip
    s = Stepper(N, params=params, plant=plant, dt=1e-3, initial_state=x0)
    assert np.array_equal(s.state, r.state[:, 0])
    for k in range(100):
        s.step(r.inputs[:, 10 * k, :4], 10)
        assert np.array_equal(s.state, r.state[:, 10 * (k + 1)]), f"sample {k + 1}"
        assert np.array_equal(s.rotor_speeds, r.rotor_speeds[:, 10 * k + 9])
    if plant == "rigid-body":
        assert np.array_equal(s.plant_state, r.plant_state[:, -1])
    assert np.array_equal(s.events, r.events)
    assert np.array_equal(s.event_time, r.event_time, equal_nan=True)
    assert np.all(s.status == codes.RUNNING)
    np.testing.assert_array_equal(s.time, np.full(N, 100 * 10 * 1e-3))


def _winds(n: int) -> list[Wind]:
    """Steady wind, gusts (as many as 0 to 2 per vehicle: padded rows) and turbulence."""
    dryden = Dryden.low_altitude(2.0, 4.0)
    gusts = (Gust(0.2, 0.3, (1.5, -1.0, 0.4)), Gust(0.5, 0.2, (-0.8, 0.0, 0.0)))
    return [Wind(steady=(2.0 + 0.05 * k, -1.0, 0.0), gusts=gusts[: k % 3], dryden=dryden)
            for k in range(n)]  # fmt: skip


@pytest.mark.parametrize("plant", ["euler", "rigid-body"])
def test_pd_commands_in_wind_give_simulate_bit_for_bit(plant: str) -> None:
    # Each vehicle's own steady wind, gusts and turbulence from (seed, first_run + k): the
    # stepper's lanes, which keep time apart, must see the wind simulate's blocks see at one
    # time, at every stage.
    x0, winds = _starts(N), _winds(N)
    common = {"initial_state": x0, "plant": plant, "wind": winds, "seed": 3, "first_run": 11}
    r = qt.simulate(PD(), n_runs=N, duration=0.8, dt=1e-3, control_period=0.01, **common)
    s = Stepper(N, dt=1e-3, horizon=0.8, **common)  # type: ignore[arg-type]
    assert r.wind is not None and np.ptp(r.wind[..., 2]) > 0.1  # turbulence in the record
    for k in range(80):
        assert np.array_equal(s.wind, r.wind[:, 10 * k]), f"wind at sample {k}"
        s.step(r.inputs[:, 10 * k, :4], 10)
        assert np.array_equal(s.state, r.state[:, 10 * (k + 1)]), f"sample {k + 1}"
    assert np.array_equal(s.wind, r.wind[:, -1])
    still = Stepper(N, dt=1e-3, initial_state=x0, plant=plant)
    for k in range(80):
        still.step(r.inputs[:, 10 * k, :4], 10)
    assert np.abs(still.state - s.state).max() > 1e-3  # the wind moved the vehicles


def test_pd_commands_under_a_disturbance_give_simulate_bit_for_bit() -> None:
    # Each vehicle's own phases and bias on the same sinusoids: the stepper's lanes read the
    # sines at their own step, simulate's blocks at one.
    x0 = _starts(N)
    disturbances = [
        qt.Disturbance(bias={"x": 0.02 * k}, sinusoids=[
            Sinusoid("phi", 0.4, 2.0, 0.2 * k), Sinusoid("z", 0.3, 5.0, -0.1 * k),
        ]) for k in range(N)
    ]  # fmt: skip
    common = {"initial_state": x0, "disturbance": disturbances}
    r = qt.simulate(PD(), n_runs=N, duration=0.5, control_period=0.01, **common)
    s = Stepper(N, horizon=0.5, **common)  # type: ignore[arg-type]
    for k in range(50):
        s.step(r.inputs[:, 10 * k, :4], 10)
        assert np.array_equal(s.state, r.state[:, 10 * (k + 1)]), f"sample {k + 1}"
    with pytest.raises(QuadtrackError, match=r"would fly past horizon=0\.5 s"):
        s.step(r.inputs[:, -1, :4], 2)  # one step past it is allowed, two are not
    plain = Stepper(N, initial_state=x0)
    biased = Stepper(N, initial_state=x0, disturbance=qt.Disturbance(bias={"z": 0.5}))
    for stepper in (plain, biased):  # a bias alone needs no horizon
        stepper.step(stepper.hover_command(), 100)
    # 0.5 m/s^2 more on z for 0.1 s; the drag on the faster climb takes a little of it.
    np.testing.assert_allclose(biased.state[:, 7] - plain.state[:, 7], 0.05, rtol=1e-2)


def test_a_reset_draws_new_turbulence_and_named_streams_replay() -> None:
    winds = _winds(N)
    s = Stepper(N, wind=winds, horizon=0.6, seed=2)  # drawn to 0.65 s, a sample past
    first = []
    for _ in range(20):
        s.step(s.hover_command(), 10)
        first.append(s.wind)
    with pytest.raises(QuadtrackError, match=r"vehicle \d+ would fly past horizon=0.6 s"):
        s.step(s.hover_command(), 500)
    mask = np.zeros(N, bool)
    mask[[3, 20]] = True
    s.reset(mask)  # their second episode: streams of their own
    again = []
    for _ in range(20):
        s.step(s.hover_command(), 10)
        again.append(s.wind)
    with pytest.raises(QuadtrackError, match="would fly past horizon"):
        s.step(s.hover_command(), 300)  # the others would, at 0.7 s
    assert not np.array_equal(first[5][mask], again[5][mask])
    replay = Stepper(N, wind=winds, horizon=0.6, seed=2)
    replay.reset(mask, runs=np.array([3, 20]))  # their first streams: first_run + g
    for k in range(20):
        replay.step(replay.hover_command(), 10)
        assert np.array_equal(replay.wind[mask], first[k][mask])
    episode = Stepper(N, wind=winds, horizon=0.6, seed=2)
    episode.reset(mask, runs=np.array([3 + N, 20 + N]))  # the default of a second start
    for k in range(20):
        episode.step(episode.hover_command(), 10)
        assert np.array_equal(episode.wind[mask], again[k][mask])


def test_reset_of_a_subset_leaves_the_others_bit_identical() -> None:
    x0 = _starts(N, seed=2)
    a = Stepper(N, plant="rigid-body", initial_state=x0, command="ctbr")
    b = Stepper(N, plant="rigid-body", initial_state=x0, command="ctbr")
    commands = a.hover_command()
    commands[:, 1:] = 0.1
    for stepper in (a, b):
        stepper.step(commands, 25)
    mask = np.zeros(N, bool)
    mask[[0, 5, 17, 36]] = True
    b.reset(mask, _starts(4, seed=3))
    for stepper in (a, b):
        stepper.step(commands, 25)
    assert np.array_equal(a.plant_state[~mask], b.plant_state[~mask])
    assert np.array_equal(a.state[~mask], b.state[~mask])
    np.testing.assert_array_equal(b.time[mask], 0.025)
    np.testing.assert_array_equal(b.time[~mask], 0.05)
    fresh = Stepper(4, plant="rigid-body", initial_state=_starts(4, seed=3), command="ctbr")
    fresh.step(commands[mask], 25)
    assert np.array_equal(fresh.state, b.state[mask])


def test_set_vehicles_flies_the_new_vehicles_as_a_stepper_built_with_them() -> None:
    # A stepper built with every vehicle its own (the constructor's path) is the reference:
    # vehicles set later, then reset, must fly bit for bit as it does, the rate loop tuned
    # for the same nominal vehicle, and the lanes left out must not move at all.
    nominal = qt.QuadrotorParams.preset("paper")
    others = [
        replace(nominal, m=0.2 + 0.01 * k, Ix=nominal.Ix * (1.1 - 0.02 * k)) for k in range(4)
    ]
    chosen = [3, 5, 17, 36]  # vehicle 0, the reference's nominal, stays
    mask = np.zeros(N, bool)
    mask[chosen] = True
    built = [nominal] * N
    for k, p in zip(chosen, others, strict=True):
        built[k] = p
    x0 = _starts(N, seed=4)
    reference = Stepper(N, params=built, plant="rigid-body", command="ctbr", initial_state=x0)
    s = Stepper(N, params=nominal, plant="rigid-body", command="ctbr", own_vehicles=True)
    untouched = Stepper(N, params=nominal, plant="rigid-body", command="ctbr", own_vehicles=True)
    s.set_vehicles(mask, others)
    for stepper in (s, untouched):
        stepper.reset(states=x0)
    commands = np.column_stack([np.full(N, nominal.m * nominal.g), np.full((N, 3), 0.2)])
    for stepper in (reference, s, untouched):
        stepper.step(commands, 50)
    assert np.array_equal(s.plant_state, reference.plant_state)
    assert np.array_equal(s.state[~mask], untouched.state[~mask])
    assert np.all(np.any(s.state[mask] != untouched.state[mask], axis=1))
    np.testing.assert_array_equal(s.hover_command()[mask, 0], [p.m * p.g for p in others])


def _rate_response(rates: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Body rates after 0.15 s of a CTBR command from rest, and the held-loop closed form."""
    tiny = 1e-12
    vehicle = qt.QuadrotorParams.preset(
        "paper", Iy=9e-3, Jr=tiny, K1=tiny, K2=tiny, K3=tiny, K4=tiny, K5=tiny, K6=tiny
    )
    loop = RateLoop(k_roll_pitch=20.0, k_yaw=8.0)
    s = Stepper(1, params=vehicle, plant="rigid-body", command="ctbr", rate_loop=loop, dt=dt)
    n = round(0.15 / dt)
    s.step([[vehicle.m * vehicle.g, *rates]], n)
    k = np.array([20.0, 20.0, 8.0])
    return s.plant_state[0, 10:13], rates * (1.0 - (1.0 - k * dt) ** n)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_rate_loop_makes_each_body_rate_first_order(axis: int) -> None:
    # Rigid body without drag, rotor inertia or lag: the loop runs once per step, its torque
    # held, so d omega/dt = k (omega_c - omega_n) over step n and from rest
    # omega_n = omega_c (1 - (1 - k dt)^n) exactly, for one axis at a time.
    rates = np.zeros(3)
    rates[axis] = 0.8
    got, expected = _rate_response(rates, 1e-3)
    # atol: the rotor inertia Jr = 1e-12 (parameters must be > 0) couples ~1e-12 rad/s in
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-10)


def test_rate_loop_cancels_the_gyroscopic_coupling() -> None:
    # Three rates at once, unequal inertias: omega x (I omega) couples the axes, and the loop
    # cancels it with the term at the start of each step, so what is left of the coupling
    # is first order in dt (without the term it would not shrink with dt).
    rates = np.array([0.8, -0.5, 1.2])
    errors = [np.abs(np.subtract(*_rate_response(rates, dt))).max() for dt in (1e-3, 1e-4)]
    assert 8.0 < errors[0] / errors[1] < 12.0


def test_rotor_speeds_are_mixed_with_each_vehicles_coefficients() -> None:
    # The mixer written out in NumPy (paper's "+" layout) against the compiled level.
    vehicles = [qt.QuadrotorParams.preset("paper"), qt.QuadrotorParams.preset("os4")]
    speeds = np.array([[500.0, 520.0, 505.0, 480.0], [610.0, 600.0, 640.0, 590.0]])
    w = speeds**2
    b = np.array([p.b for p in vehicles])
    d = np.array([p.d for p in vehicles])
    inputs = np.column_stack([
        b * w.sum(1), b * (w[:, 3] - w[:, 1]), b * (w[:, 2] - w[:, 0]),
        d * (w[:, 0] - w[:, 1] + w[:, 2] - w[:, 3]),
    ])  # fmt: skip
    by_speed = Stepper(2, params=vehicles, command="rotor-speeds")
    by_input = Stepper(2, params=vehicles, command="inputs")
    by_speed.step(speeds, 200)
    by_input.step(inputs, 200)
    np.testing.assert_allclose(by_speed.state, by_input.state, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(by_speed.rotor_speeds, speeds, rtol=1e-12)


def test_a_vehicle_that_leaves_the_envelope_stops_alone() -> None:
    s = Stepper(3, envelope_deg=30.0)
    commands = s.hover_command()
    commands[1, 1] = 0.5  # a roll torque [N] that tips vehicle 1 over
    s.step(commands, 400)
    assert list(s.status) == [codes.RUNNING, codes.LEFT_ENVELOPE, codes.RUNNING]
    stopped = s.time[1]
    assert 0.0 < stopped < 0.4
    frozen = s.state[1]
    s.step(commands, 10)
    assert s.time[1] == stopped and np.array_equal(s.state[1], frozen)
    assert abs(frozen[0]) < np.radians(30.0)  # the last good state
    s.reset(np.array([False, True, False]))
    assert s.status[1] == codes.RUNNING and s.time[1] == 0.0


def test_zero_substeps_applies_the_command_only() -> None:
    s = Stepper(2, params=replace(qt.QuadrotorParams.preset("paper"), omega_max=300.0))
    s.step(np.array([[20.0, 0, 0, 0], [2.0, 0, 0, 0]]), 0)
    assert np.all(s.time == 0.0) and np.array_equal(s.state, np.zeros((2, 12)))
    assert s.events[0] == codes.ROTOR_LIMIT and s.events[1] == 0
    assert s.applied[0, 0] < 20.0  # clipped to the rotors' most thrust


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: Stepper(2, command="attitude"), "unknown command level 'attitude'"),
        (lambda: Stepper(0), "n_vehicles must be an integer >= 1"),
        (lambda: Stepper(2).step(np.zeros((3, 4))), r"commands must have shape \(2, 4\)"),
        (lambda: Stepper(2).step(np.zeros((2, 4)), -1), "substeps must be an integer >= 0"),
        (lambda: Stepper(2).reset(np.ones(2)), "mask must be booleans of shape"),
        (lambda: Stepper(2).reset(states=np.zeros((3, 12))), "states must have shape"),
        (lambda: Stepper(2).reset(runs=[0]), r"runs must be 2 integers >= 0"),
        (
            lambda: Stepper(2, wind=Wind(steady=(3.0, 0, 0), dryden=Dryden.low_altitude(2, 4))),
            "tabulated ahead: give horizon=",
        ),
        (lambda: Stepper(2, wind=[Wind()] * 3), "wind has 3 entries for n_runs=2"),
        (lambda: Stepper(2, horizon=-1.0), "horizon must be > 0"),
        (
            lambda: Stepper(2).set_vehicles(np.ones(2, bool), qt.QuadrotorParams.preset("paper")),
            "shares one vehicle's coefficients; build it with own_vehicles=True",
        ),
        (
            lambda: Stepper(2, own_vehicles=True).set_vehicles(
                np.ones(2, bool), [qt.QuadrotorParams.preset("paper")] * 3
            ),
            r"params must be one vehicle or 2 \(one per selected vehicle\), got 3",
        ),
    ],
)
def test_bad_stepper_arguments_are_refused_in_one_line(call: object, message: str) -> None:
    with pytest.raises(QuadtrackError, match=message):
        call()  # type: ignore[operator]


def test_a_helper_threads_error_reaches_the_caller_and_the_helpers_keep_working() -> None:
    from quadtrack.engine.helpers import Helpers

    helpers = Helpers(2)
    seen: list[int] = []

    def work(k: int) -> None:
        if k == 2:
            raise ValueError("chunk 2 failed")
        seen.append(k)

    with pytest.raises(ValueError, match="chunk 2 failed"):
        helpers.run(work, [(0,), (1,), (2,)])
    assert sorted(seen) == [0, 1]  # the other chunks ran to the end
    seen.clear()
    helpers.run(work, [(0,), (1,)])  # fewer chunks than helpers
    assert sorted(seen) == [0, 1]
    with pytest.raises(ValueError, match="chunk 2 failed"):  # this thread's chunk fails too
        helpers.run(work, [(2,), (2,), (0,)])
    seen.clear()
    helpers.run(work, [(0,), (1,), (3,)])  # and no error is left behind for the next call
    assert sorted(seen) == [0, 1, 3]
    helpers.close()
    assert not any(thread.is_alive() for thread in helpers._threads)
