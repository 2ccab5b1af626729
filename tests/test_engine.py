"""The engine: tableaux, convergence order, statuses, batches, modes, references, noise."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from numba import njit
from scipy.integrate import solve_ivp

import quadtrack as qt
from conftest import open_loop_law, zero_law
from quadtrack import codes, dynamics
from quadtrack.controllers import PD, ZERO_MEMORY, BoundController
from quadtrack.disturbances import Disturbance, MeasurementNoise, Sinusoid
from quadtrack.engine.tableau import SCHEMES, ButcherTableau
from quadtrack.errors import ConfigurationError, ParameterError


@pytest.mark.parametrize("name", sorted(SCHEMES))
def test_tableau_consistency(name: str) -> None:
    t = SCHEMES[name]
    assert t.b.sum() == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(t.a.sum(axis=1), t.c, atol=1e-15)
    assert np.all(np.triu(t.a) == 0.0)


def test_implicit_tableau_is_refused() -> None:
    with pytest.raises(ConfigurationError, match="strictly lower triangular"):
        ButcherTableau("bad", 1, np.array([[1.0]]), np.array([1.0]), np.array([1.0]))


def test_free_fall_matches_closed_form(params: qt.QuadrotorParams) -> None:
    # dz' = -g - k dz from rest at z0: z(t) = z0 - (g/k) t + (g/k^2)(1 - exp(-k t)).
    x0 = np.zeros(12)
    x0[6] = 100.0
    r = qt.simulate(zero_law, params=params, initial_state=x0, duration=3.0, dt=1e-3)
    k = params.K4 * params.l / params.m
    g = params.g
    expected = 100.0 - g / k * r.t + g / k**2 * (1 - np.exp(-k * r.t))
    np.testing.assert_allclose(r.state[:, 6], expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(r.state[:, 7], -g / k * (1 - np.exp(-k * r.t)), atol=1e-10)


def test_hover_stays_put(params: qt.QuadrotorParams) -> None:
    x0 = np.zeros(12)
    x0[[4, 6, 8, 10]] = (0.7, 2.0, -1.0, 3.0)
    ref = qt.Reference.constant(psi=0.7, z=2.0)
    r = qt.simulate(PD(), params=params, initial_state=x0, reference=ref, duration=2.0)
    np.testing.assert_allclose(r.state, np.broadcast_to(x0, r.state.shape), atol=1e-12)


def _final_state(
    integrator: str, dt: float, params: qt.QuadrotorParams, x0: np.ndarray
) -> np.ndarray:
    r = qt.simulate(
        PD(), params=params, initial_state=x0, reference=qt.Reference.constant(z=1.0),
        duration=1.0, dt=dt, integrator=integrator, record_every=round(1.0 / dt),
    )  # fmt: skip
    return r.state[-1]


@pytest.mark.parametrize(("integrator", "order"), [("euler", 1), ("rk2", 2), ("rk4", 4)])
def test_convergence_order(
    integrator: str, order: int, params: qt.QuadrotorParams, tilted: np.ndarray
) -> None:
    exact = _final_state("rk4", 1e-4, params, tilted)
    steps = [0.02, 0.01, 0.005] if order == 4 else [0.004, 0.002, 0.001]
    errors = [np.abs(_final_state(integrator, h, params, tilted) - exact).max() for h in steps]
    slope = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert slope == pytest.approx(order, abs=0.25)


def test_rk4_agrees_with_solve_ivp(params: qt.QuadrotorParams, tilted: np.ndarray) -> None:
    # An independent integrator on the same closed loop (the law evaluated inside the RHS).
    gains = (params.m * params.g, 0.002, -0.003, 1e-4)
    r = qt.simulate(
        open_loop_law,
        gains=gains,
        params=params,
        initial_state=tilted,
        duration=2.0,
        record_every=100,
    )

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        u, _ = open_loop_law(t, tuple(y), (0.0,) * 18, gains, ZERO_MEMORY)
        return dynamics.derivatives(y, np.array(u[:4]), params)

    sol = solve_ivp(rhs, (0, 2.0), tilted, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=r.t)
    np.testing.assert_allclose(r.state, sol.y.T, atol=1e-9)


def test_batch_equals_single_runs(params: qt.QuadrotorParams) -> None:
    rng = np.random.default_rng(2)
    n = 70  # several blocks of lanes, and a partial block
    x0 = np.zeros((n, 12))
    x0[:, [0, 2, 4]] = rng.uniform(-0.5, 0.5, (n, 3))
    vehicles = [qt.QuadrotorParams.preset("os4", m=m) for m in rng.uniform(0.5, 0.8, n)]
    ref = qt.Reference.constant(z=1.0)
    kw = dict(reference=ref, duration=1.0, record_every=50, nominal=params)
    batch = qt.simulate(PD(), params=vehicles, initial_state=x0, **kw)
    assert batch.state.shape == (n, 21, 12)
    for k in (0, 31, 63, 64, 69):
        single = qt.simulate(PD(), params=vehicles[k], initial_state=x0[k], **kw)
        np.testing.assert_allclose(batch.state[k], single.state, rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.inputs[k], single.inputs, rtol=0, atol=1e-12)


@pytest.mark.parametrize("plant", ["euler", "rigid-body"])
def test_a_batch_mixes_limited_and_unlimited_rotors(
    params: qt.QuadrotorParams, tilted: np.ndarray, plant: str
) -> None:
    # Rotor limits are the vehicle's run-time flag: one loop runs both kinds of vehicle, and
    # each batch member is its own run, bit for bit, with the limit engaged only where set.
    hover = math.sqrt(params.m * params.g / (4 * params.b))
    limited = replace(params, omega_min=0.0, omega_max=1.2 * hover)
    vehicles = [limited, params, params, limited, params]
    kw = dict(initial_state=tilted, duration=0.5, record_every=10, nominal=params, plant=plant)
    batch = qt.simulate(PD(), params=vehicles, **kw)
    for k, vehicle in enumerate(vehicles):
        single = qt.simulate(PD(), params=vehicle, block=codes.BLOCK, **kw)  # same rounding
        np.testing.assert_array_equal(batch.state[k], single.state)
        np.testing.assert_array_equal(batch.rotor_speeds[k], single.rotor_speeds)
        if vehicle is limited:
            assert batch.events[k] & codes.ROTOR_LIMIT
            assert batch.rotor_speeds[k].max() <= 1.2 * hover * (1 + 1e-12)
        else:  # asks for more than the limited ones get
            assert batch.rotor_speeds[k].max() > 1.2 * hover


def test_batch_result_does_not_depend_on_threads(params: qt.QuadrotorParams) -> None:
    x0 = np.zeros((200, 12))
    x0[:, 0] = np.linspace(-0.4, 0.4, 200)
    runs = [
        qt.simulate(
            PD(), params=params, initial_state=x0, duration=0.5, threads=t, record_every=100
        )
        for t in (1, 2, 3)
    ]
    for other in runs[1:]:
        np.testing.assert_array_equal(runs[0].state, other.state)


def test_compiled_equals_python_path(params: qt.QuadrotorParams, tilted: np.ndarray) -> None:
    bound = PD().bind(params, "coupled")

    class PythonPD:
        name = "pd-python"

        def bind(self, p: qt.QuadrotorParams, variant: str) -> BoundController:
            return BoundController(self.name, bound.law.py_func, bound.gains)

    ref = qt.Reference.constant(z=1.0)
    for plant, vehicle in (("euler", params), ("rigid-body", replace(params, tau_m=0.02))):
        kw = dict(params=vehicle, initial_state=tilted, reference=ref, duration=0.3, plant=plant)
        fast = qt.simulate(PD(), control_period=0.002, measurement_delay=1, **kw)  # type: ignore[arg-type]
        slow = qt.simulate(PythonPD(), control_period=0.002, measurement_delay=1, **kw)  # type: ignore[arg-type]
        assert not slow.metadata["compiled"] and fast.metadata["compiled"]
        np.testing.assert_allclose(fast.state, slow.state, rtol=0, atol=1e-12)
        fast = qt.simulate(PD(), **kw)  # type: ignore[arg-type]
        slow = qt.simulate(PythonPD(), **kw)  # type: ignore[arg-type]
        np.testing.assert_allclose(fast.state, slow.state, rtol=0, atol=1e-12)


def test_plain_python_controller(params: qt.QuadrotorParams) -> None:
    def hover(t, state, reference, gains, memory):  # type: ignore[no-untyped-def]
        return [gains[0] * (1 + 0.5 * (reference[9] - state[6]) - 0.5 * state[7]), 0.0, 0.0, 0.0]

    ref = qt.Reference.constant(z=0.5)
    r = qt.simulate(
        hover,
        gains=[params.m * params.g],
        params=params,
        reference=ref,
        duration=3.0,
        record_every=10,
    )
    assert r.statuses() == [qt.Status.COMPLETED]
    assert r.state[-1, 6] > 0.3


def test_python_controller_memory_is_integrated(params: qt.QuadrotorParams) -> None:
    # memory_rate = 1 gives memory = t exactly (RK4 integrates a constant rate exactly).
    def law(t, state, reference, gains, memory):  # type: ignore[no-untyped-def]
        return [params.m * params.g, 0, 0, 0], [1.0, 2.0 * t]

    r = qt.simulate(law, params=params, duration=1.0, record_every=100)
    np.testing.assert_allclose(r.memory[:, 0], r.t, atol=1e-12)
    np.testing.assert_allclose(r.memory[:, 1], r.t**2, atol=1e-12)


def test_memory_is_recorded_only_for_laws_with_memory(params: qt.QuadrotorParams) -> None:
    # A law without memory keeps its initial memory (the kernel skips recording it); a law
    # with memory records what RK4 integrates.
    @njit
    def law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
        rate = (1.0,) + (0.0,) * 11
        return (gains[0], 0.0, 0.0, 0.0, 0.0, 0.0), rate

    initial = np.arange(1.0, 13.0)

    class Probe:
        name = "probe"

        def __init__(self, size: int) -> None:
            self.size = size

        def bind(self, p: qt.QuadrotorParams, variant: str) -> BoundController:
            return BoundController(
                "probe", law, np.array([p.m * p.g]), self.size, initial_memory=lambda x: initial
            )

    for size in (0, 12):
        r = qt.simulate(Probe(size), params=params, duration=1.0, record_every=100, n_runs=3)
        held = initial if size == 0 else np.concatenate([[np.nan], initial[1:]])
        np.testing.assert_array_equal(r.memory[:, :, 1:], np.broadcast_to(held[1:], (3, 11, 11)))
        if size == 0:
            np.testing.assert_array_equal(r.memory[:, :, 0], 1.0)
        else:  # slot 0 integrates a unit rate from 1 (exactly, with RK4)
            np.testing.assert_allclose(r.memory[:, :, 0], np.tile(1.0 + r.t, (3, 1)), atol=1e-12)


def test_sampled_mode_holds_the_command(params: qt.QuadrotorParams, tilted: np.ndarray) -> None:
    r = qt.simulate(PD(), params=params, initial_state=tilted, duration=0.2, control_period=0.01)
    u = r.inputs[:, 1]
    for k in range(20):
        block = u[10 * k : 10 * k + 10]
        assert np.all(block == block[0])
    assert not np.all(u[::10][1:] == u[0])
    cont = qt.simulate(PD(), params=params, initial_state=tilted, duration=0.2)
    assert np.abs(cont.state[-1] - r.state[-1]).max() < 0.05  # close, but not the same law
    with pytest.raises(ParameterError, match="control_period must be a whole multiple"):
        qt.simulate(PD(), params=params, duration=0.2, control_period=0.0015)


@njit(error_model="numpy")
def _nan_from_half_a_second(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    # A law that breaks (returns NaN) at t = 0.5 s: the state after that step is not finite.
    return (gains[0] if t < 0.5 else np.nan, 0.0, 0.0, 0.0, 0.0, 0.0), ZERO_MEMORY


@njit(error_model="numpy")
def _flip(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    return (gains[0], 0.2, 0.0, 0.0, 0.0, 0.0), ZERO_MEMORY


def test_every_status_is_reachable(params: qt.QuadrotorParams) -> None:
    ok = qt.simulate(zero_law, params=params, duration=0.1)
    assert ok.statuses() == [qt.Status.COMPLETED] and ok.t_end == pytest.approx(0.1)
    assert "completed" in ok.message()

    nan = qt.simulate(
        _nan_from_half_a_second, gains=(params.m * params.g,), params=params, duration=2.0
    )
    assert nan.statuses() == [qt.Status.CONTROLLER_NAN]
    # The step from 0.499 s has its last RK4 stage at 0.5 s: 0.499 s is the last good state.
    assert nan.t_end == pytest.approx(0.499) and np.all(np.isfinite(nan.final_state))
    assert np.all(np.isfinite(nan.state)) and nan.t[-1] == pytest.approx(float(nan.t_end))
    assert "returned a non-finite command (NaN or infinity) in the step from t = 0.499 s" in (
        nan.message()
    )

    x0 = np.zeros(12)
    x0[1] = 1e200  # the plant overflows in its first step, under a finite law
    div = qt.simulate(zero_law, params=params, initial_state=x0, duration=0.1)
    assert div.statuses() == [qt.Status.DIVERGED] and div.t_end == 0.0
    assert "diverged after t = 0 s" in div.message()

    env = qt.simulate(_flip, gains=(params.m * params.g,), params=params, duration=3.0)
    assert env.statuses() == [qt.Status.LEFT_ENVELOPE]
    assert abs(env.final_state[0]) < math.pi / 2 <= abs(env.final_state[0]) + 0.1
    assert "left the envelope" in env.message()

    tight = qt.simulate(
        _flip, gains=(params.m * params.g,), params=params, duration=3.0, envelope_deg=30
    )
    assert tight.statuses() == [qt.Status.LEFT_ENVELOPE] and tight.t_end < env.t_end


def test_a_diverged_run_does_not_spoil_the_batch(params: qt.QuadrotorParams) -> None:
    x0 = np.zeros((130, 12))
    x0[:, 0] = np.linspace(-0.3, 0.3, 130)
    x0[77, 1] = 1e200  # this one overflows at once
    r = qt.simulate(PD(), params=params, initial_state=x0, duration=0.5, record_every=50)
    codes = r.statuses()
    assert codes[77] is qt.Status.DIVERGED
    assert all(c is qt.Status.COMPLETED for k, c in enumerate(codes) if k != 77)
    assert r.status_counts() == {
        "completed": 129, "diverged": 1, "left_envelope": 0, "unstable": 0, "crashed": 0,
        "controller_nan": 0,
    }  # fmt: skip
    assert np.isnan(r.state[77, 1:]).all() and np.isfinite(np.delete(r.state, 77, axis=0)).all()
    alone = qt.simulate(PD(), params=params, initial_state=x0[76], duration=0.5, record_every=50)
    np.testing.assert_allclose(r.state[76], alone.state, atol=1e-12)


def test_reference_derivatives_are_analytic() -> None:
    ref = qt.Reference(
        initial={"z": 1.0},
        segments={
            "z": [qt.Segment(1.0, 3.0, 2.0, "minimum-jerk"), qt.Segment(4.0, 0.0, 1.0, "ramp")],
            "psi": [qt.Segment(0.5, 2.0)],
        },
    )
    t = np.linspace(0, 6, 6001)
    v = ref.evaluate(t)
    z, dz, ddz = v[:, 3, 0], v[:, 3, 1], v[:, 3, 2]
    assert z[0] == 1.0 and z[-1] == 0.0 and v[t.searchsorted(3.5), 3, 0] == 3.0
    inner = (t > 1.01) & (t < 2.99)
    np.testing.assert_allclose(np.gradient(z, t)[inner], dz[inner], atol=1e-5)
    np.testing.assert_allclose(np.gradient(dz, t)[inner], ddz[inner], atol=1e-4)
    assert dz[t.searchsorted(4.5)] == pytest.approx(-3.0)
    assert v[t.searchsorted(0.49), 2, 0] == 0.0 and v[t.searchsorted(0.5), 2, 0] == 2.0


def test_reference_validation() -> None:
    with pytest.raises(ConfigurationError, match="unknown reference channel 'yaw'"):
        qt.Reference(initial={"yaw": 1.0})
    with pytest.raises(ParameterError, match="before the previous transition ends"):
        qt.Reference(segments={"z": [qt.Segment(0.0, 1.0, 2.0, "ramp"), qt.Segment(1.0, 2.0)]})
    with pytest.raises(ConfigurationError, match="allowed: step, ramp, minimum-jerk"):
        qt.Segment(0.0, 1.0, 1.0, "cubic")
    with pytest.raises(ParameterError, match="duration must be > 0 for a ramp"):
        qt.Segment(0.0, 1.0, 0.0, "ramp")


def test_disturbance_on_z_matches_solve_ivp(params: qt.QuadrotorParams) -> None:
    dist = Disturbance(sinusoids=[Sinusoid("z", 1.0, 2.0)])
    r = qt.simulate(zero_law, params=params, disturbance=dist, duration=2.0, record_every=100)
    k = params.K4 * params.l / params.m
    sol = solve_ivp(lambda t, y: [y[1], -params.g - k * y[1] + math.sin(2 * t)], (0, 2), [0, 0],
                    rtol=1e-12, atol=1e-12, t_eval=r.t)  # fmt: skip
    np.testing.assert_allclose(r.state[:, 6], sol.y[0], atol=1e-10)


def test_noise_is_reproducible_and_independent_of_batch_size(
    params: qt.QuadrotorParams, tilted: np.ndarray
) -> None:
    noise = MeasurementNoise({"phi": 1e-4, "theta": 1e-4, "psi": 1e-4}, sample_period=1e-3)
    kw = dict(params=params, noise=noise, seed=42, duration=0.5, record_every=50)
    a = qt.simulate(PD(), initial_state=np.tile(tilted, (5, 1)), **kw)
    b = qt.simulate(PD(), initial_state=np.tile(tilted, (3, 1)), **kw)
    np.testing.assert_array_equal(a.state[:3], b.state)
    assert not np.array_equal(a.state[0], a.state[1])  # different runs, different streams
    clean = qt.simulate(PD(), params=params, initial_state=tilted, duration=0.5, record_every=50)
    assert not np.array_equal(a.state[0], clean.state)
    draws = noise.samples(1000, 1e-3, seed=1)
    assert draws[:, 0].var() == pytest.approx(1e-4, rel=0.15) and np.all(draws[:, 6:] == 0)
    held = MeasurementNoise({"phi": 1.0}, sample_period=5e-3).samples(20, 1e-3, seed=0)
    assert np.all(held[:5, 0] == held[0, 0]) and held[5, 0] != held[0, 0]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dt": 0.0}, "simulate.dt must be > 0"),
        ({"dt": -1e-3}, "simulate.dt must be > 0"),
        ({"duration": math.nan}, "simulate.duration must be finite"),
        ({"duration": 1.0005}, "duration must be a whole multiple of dt"),
        ({"record_every": 0}, "record_every must be an integer >= 1"),
        ({"envelope_deg": 120.0}, "envelope_deg must be <= 90"),
        ({"integrator": "rk45"}, "allowed: euler, rk2, rk4"),
        ({"variant": "exact"}, "allowed: coupled, paper-literal"),
        ({"initial_state": np.zeros(11)}, r"initial_state must have shape \(12,\)"),
        ({"initial_state": np.full(12, np.nan)}, "initial_state must be finite"),
        ({"n_runs": 0}, "n_runs must be an integer >= 1"),
        ({"threads": 0}, "threads must be an integer >= 1"),
        ({"n_runs": 10**7, "duration": 10.0}, "GiB"),
    ],
)
def test_bad_arguments_are_refused(kwargs: dict, message: str) -> None:  # type: ignore[type-arg]
    with pytest.raises((ParameterError, ConfigurationError), match=message):
        qt.simulate(zero_law, **kwargs)


def test_per_run_disturbances_match_lone_runs(params: qt.QuadrotorParams) -> None:
    # Amplitude and phase differ per run; each batch member equals its own lone run.
    runs = [
        Disturbance(bias={"x": 0.1 * k}, sinusoids=(Sinusoid("z", 1.0 + k, 2.0, 0.3 * k),))
        for k in range(3)
    ]
    batch = qt.simulate(PD(), params=params, disturbance=runs, duration=1.0, record_every=10)
    assert batch.n_runs == 3
    for k, d in enumerate(runs):
        alone = qt.simulate(PD(), params=params, disturbance=d, duration=1.0, record_every=10)
        np.testing.assert_allclose(batch.state[k], alone.state, rtol=0, atol=1e-12)
    with pytest.raises(ConfigurationError, match="same channels and frequencies"):
        qt.simulate(PD(), params=params, disturbance=[runs[0], Disturbance()], duration=0.1)


def test_batch_block_replays_a_batch_member_bit_for_bit(params: qt.QuadrotorParams) -> None:
    x0 = np.zeros((70, 12))
    x0[:, 0] = np.linspace(-0.4, 0.4, 70)
    noise = MeasurementNoise({"phi": 1e-4}, 0.001)
    batch = qt.simulate(PD(), params=params, initial_state=x0, noise=noise, duration=0.5,
                        seed=3)  # fmt: skip
    for k in (0, 41, 69):
        alone = qt.simulate(PD(), params=params, initial_state=x0[k], noise=noise, duration=0.5,
                            seed=3, first_run=k, block=codes.BLOCK)  # fmt: skip
        np.testing.assert_array_equal(alone.state, batch.state[k])
    with pytest.raises(ParameterError, match="block"):
        qt.simulate(PD(), params=params, duration=0.1, block=8)
