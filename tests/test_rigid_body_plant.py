"""The rigid-body plant: conservation laws, the Euler plant as its small-angle limit, motor lag,
rotor gyroscopics, the measurement and the measurement delay.

References are independent of the plant's code: conservation of angular momentum and energy,
closed-form solutions (free fall with linear drag, the first-order lag), a hand evaluation of
the gyroscopic torque with ``numpy.cross``, SciPy's rotations for the measurement, and the
Euler plant itself, which must agree with the rigid body to first order about hover.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numba import njit
from scipy.spatial.transform import Rotation

import quadtrack as qt
from conftest import open_loop_law, zero_law
from quadtrack import plants
from quadtrack.controllers import ZERO_MEMORY
from quadtrack.engine.result import Event
from quadtrack.errors import ConfigurationError, ParameterError

# Table 1 with three distinct inertias (a true tumble) and drag too small to matter: the fields
# must be positive, and 1e-300 changes nothing at 1e-9.
NO_DRAG = {f"K{i}": 1e-300 for i in range(1, 7)}


def asymmetric() -> qt.QuadrotorParams:
    return qt.QuadrotorParams.preset("os4", Ix=5e-3, Iy=7.5e-3, Iz=1.3e-2, **NO_DRAG)


def rotation(plant_state: np.ndarray) -> np.ndarray:
    """Rotation matrices of recorded states (SciPy takes quaternions scalar-last)."""
    q = plant_state[..., [7, 8, 9, 6]]
    return Rotation.from_quat(q.reshape(-1, 4)).as_matrix()


def test_torque_free_tumble_conserves_momentum_and_energy() -> None:
    p = asymmetric()
    inertia = np.diag([p.Ix, p.Iy, p.Iz])
    x0 = np.zeros(12)
    x0[[0, 2, 4]] = (0.2, -0.1, 0.3)
    x0[[1, 3, 5]] = (0.6, -0.5, 3.0)  # spinning mostly about the major axis, wobbling
    run = qt.simulate(zero_law, params=p, initial_state=x0, duration=10.0, dt=1e-3,
                      plant="rigid-body")  # fmt: skip
    assert run.message() == "completed at t = 10 s"
    s = run.plant_state
    assert s is not None
    omega = s[:, 10:13]
    momentum = np.einsum("nij,nj->ni", rotation(s), omega @ inertia)  # inertial frame
    energy = 0.5 * np.einsum("ni,ij,nj->n", omega, inertia, omega)
    drift_l = np.abs(momentum - momentum[0]).max() / np.linalg.norm(momentum[0])
    drift_e = np.abs(energy - energy[0]).max() / energy[0]
    norm = np.abs(np.linalg.norm(s[:, 6:10], axis=1) - 1.0).max()
    assert drift_l <= 1e-9
    assert drift_e <= 1e-9
    assert norm <= 1e-12
    # The yaw went round several times and was measured continuously.
    assert run.state[-1, 4] > 4 * math.pi
    assert np.abs(np.diff(run.state[:, 4])).max() < 0.01


def test_measurement_matches_scipy_euler_angles_and_rates() -> None:
    rng = np.random.default_rng(3)
    angles = rng.uniform([-3, -1.4, -3], [3, 1.4, 3], (200, 3))
    rates = rng.uniform(-2, 2, (200, 3))
    x = np.zeros((200, 12))
    x[:, [0, 2, 4]] = angles
    x[:, [1, 3, 5]] = rates
    x[:, 6:] = rng.normal(size=(200, 6))
    p = qt.QuadrotorParams.preset("os4")
    state = plants.initial_state("rigid-body", x, [p] * 200)
    expected = Rotation.from_euler("ZYX", angles[:, ::-1]).as_quat()  # (x, y, z, w)
    same = np.abs(state[:, [7, 8, 9, 6]] - expected).max(axis=1)
    opposite = np.abs(state[:, [7, 8, 9, 6]] + expected).max(axis=1)
    assert np.minimum(same, opposite).max() < 1e-15
    # The measurement inverts the initial conversion: angles, Euler rates, position, velocity.
    assert np.abs(plants.measure(state) - x).max() < 5e-13


def test_small_attitudes_agree_with_the_euler_plant_to_second_order() -> None:
    p = qt.QuadrotorParams.preset("os4")
    gaps = []
    for size in (1e-2, 1e-3):
        x0 = np.zeros(12)
        x0[[0, 1, 2, 3, 4, 5]] = size * np.array([0.5, 1.0, -0.4, 0.7, 0.3, -0.6])
        gains = (p.m * p.g, size * 0.05, -size * 0.04, size * 0.3 * p.Iz / p.l)
        runs = {
            plant: qt.simulate(open_loop_law, gains=gains, params=p, initial_state=x0,
                               duration=1.5, record_every=10, plant=plant).state
            for plant in plants.PLANTS
        }  # fmt: skip
        gaps.append(np.abs(runs["rigid-body"] - runs["euler"]).max())
    slope = math.log10(gaps[0] / gaps[1])
    assert slope == pytest.approx(2.0, abs=0.2)


def test_linear_responses_at_hover_agree() -> None:
    # The symmetric difference of the responses to +d and -d perturbations cancels every even
    # order: what is left is the linear response plus O(d^2). The two plants' differ only at
    # second order, so their linear responses agree.
    p = qt.QuadrotorParams.preset("os4")
    d = 1e-5
    direction = np.array([0.5, 1.0, -0.4, 0.7, 0.3, -0.6, 0.2, -0.1, 0.4, 0.3, -0.2, 0.1])

    def response(plant: str) -> np.ndarray:
        out = []
        for sign in (1.0, -1.0):
            x0 = sign * d * direction
            gains = (p.m * p.g, sign * d * 0.05, -sign * d * 0.04, sign * d * 0.3 * p.Iz / p.l)
            run = qt.simulate(open_loop_law, gains=gains, params=p, initial_state=x0,
                              duration=1.0, record_every=10, plant=plant)  # fmt: skip
            out.append(run.state)
        return (out[0] - out[1]) / (2 * d)

    euler, rigid = response("euler"), response("rigid-body")
    assert np.abs(euler).max() > 1.0  # a real response, not zeros
    assert np.abs(rigid - euler).max() <= 1e-9 * np.abs(euler).max()


@njit(error_model="numpy")
def rotor_step_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    """Every rotor commanded to ``gains[0]`` rad/s from t = 0 (``gains[1]`` is b)."""
    return (4.0 * gains[1] * gains[0] ** 2, 0.0, 0.0, 0.0, 0.0, 0.0), ZERO_MEMORY


def test_motor_lag_reaches_63_percent_at_tau() -> None:
    tau = 0.02
    p = qt.QuadrotorParams.preset("os4", tau_m=tau)
    hover, target = p.hover_rotor_speed, 1.2 * p.hover_rotor_speed
    # dt = tau / 200: RK4's error on the lag, (dt/tau)^5 / 120 per step, is below 1e-13.
    dt = tau / 200
    run = qt.simulate(rotor_step_law, gains=(target, p.b), params=p, duration=0.05, dt=dt,
                      plant="rigid-body")  # fmt: skip
    k = 200
    assert run.t[k] == pytest.approx(tau)
    fraction = (run.rotor_speeds[k] - hover) / (target - hover)
    assert fraction == pytest.approx(np.full(4, 1 - math.exp(-1)), abs=1e-11)
    assert run.rotor_speeds[0] == pytest.approx(np.full(4, hover), rel=1e-15)
    # The applied thrust follows the rotors, not the command.
    assert run.inputs[k, 0] == pytest.approx(4 * p.b * run.rotor_speeds[k, 0] ** 2, rel=1e-12)


def test_instant_rotors_are_the_limit_of_fast_motors() -> None:
    p = qt.QuadrotorParams.preset("os4")
    x0 = np.zeros(12)
    x0[[0, 2]] = (0.1, -0.1)
    gains = (p.m * p.g, 0.05, -0.04, 0.3 * p.Iz / p.l)

    def final(tau: float) -> np.ndarray:
        return qt.simulate(open_loop_law, gains=gains, params=dataclasses.replace(p, tau_m=tau),
                           initial_state=x0, duration=1.0, dt=2.5e-4, record_every=40,
                           plant="rigid-body").state  # fmt: skip

    instant = final(0.0)
    gap = [np.abs(final(tau) - instant).max() for tau in (2e-3, 1e-3)]
    assert gap[0] / gap[1] == pytest.approx(2.0, rel=0.05)


def test_free_fall_with_drag_by_hand() -> None:
    p = qt.QuadrotorParams.preset("os4")
    x0 = np.zeros(12)
    x0[[0, 2, 4, 6]] = (0.3, -0.2, 1.0, 5.0)  # any attitude: no thrust, no torque
    run = qt.simulate(zero_law, params=p, initial_state=x0, duration=1.0, plant="rigid-body")
    k = p.K4 * p.l / p.m
    t = run.t
    # z = z0 - (g/k) (t - (1 - exp(-k t))/k), summed as its series in k t (< 0.005 here; the
    # closed form cancels 12 digits).
    z = 5.0 - p.g * sum((-k) ** (n - 2) * t**n / math.factorial(n) for n in range(2, 12))
    assert np.abs(run.state[:, 6] - z).max() < 1e-11
    assert np.abs(run.state[:, [0, 2, 4]] - x0[[0, 2, 4]]).max() < 1e-12


@njit(error_model="numpy")
def hover_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    """Thrust ``gains[0]``, no torque."""
    return (gains[0], 0.0, 0.0, 0.0, 0.0, 0.0), ZERO_MEMORY


def test_hover_holds_exactly() -> None:
    p = qt.QuadrotorParams.preset("os4", tau_m=0.02)
    x0 = np.zeros(12)
    x0[[4, 6, 8, 10]] = (0.7, 2.0, 1.0, -1.0)
    run = qt.simulate(hover_law, gains=(p.m * p.g,), params=p, initial_state=x0, duration=2.0,
                      plant="rigid-body")  # fmt: skip
    assert np.abs(run.state - x0).max() < 1e-12
    assert np.abs(run.rotor_speeds / p.hover_rotor_speed - 1.0).max() < 1e-14


def test_gyroscopic_torque_by_hand() -> None:
    p = qt.QuadrotorParams.preset("os4")
    speeds = np.array([250.0, 200.0, 240.0, 210.0])  # rotors 1, 3 spin the other way from 2, 4
    b, d = p.b, p.d
    w = speeds**2
    u = np.array(
        [b * w.sum(), b * (w[3] - w[1]), b * (w[2] - w[0]), d * (w[0] - w[1] + w[2] - w[3])]
    )
    omega = np.array([2.0, -1.0, 0.5])
    state = np.zeros(18)
    state[6] = 1.0
    state[10:13] = omega
    state[13:17] = speeds  # unused with instant rotors; the command sets the speeds
    f = plants.rigid_body_derivative(state, u, p)[0]
    inertia = np.diag([p.Ix, p.Iy, p.Iz])
    omega_r = -speeds[0] + speeds[1] - speeds[2] + speeds[3]
    torque = np.array([p.l * u[1], p.l * u[2], u[3]])
    torque -= np.cross(omega, inertia @ omega) + np.cross(omega, [0.0, 0.0, p.Jr * omega_r])
    torque -= p.l * np.array([p.K1, p.K2, p.K3]) * omega
    assert f[10:13] == pytest.approx(np.linalg.solve(inertia, torque), rel=1e-13)
    # The rotors' share alone: -omega x (0, 0, Jr Omega_r) = (-Jr q Omega_r, Jr p Omega_r, 0).
    no_rotors = plants.rigid_body_derivative(state, u, dataclasses.replace(p, Jr=1e-300))[0]
    gyro = (f[10:13] - no_rotors[10:13]) * np.array([p.Ix, p.Iy, p.Iz])
    assert gyro == pytest.approx(p.Jr * omega_r * np.array([-omega[1], omega[0], 0.0]), rel=1e-12)


@njit(error_model="numpy")
def echo_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    """A thrust step at 0.05 s, and a yaw torque proportional to the measured z: the echo of
    what the law measured. Level, the yaw does not move z, so the motion of z is the same
    whatever the law measures."""
    u1 = gains[0] * (1.2 if t >= 0.05 else 1.0)
    return (u1, 0.0, 0.0, 1e-4 * x[6], 0.0, 0.0), ZERO_MEMORY


@pytest.mark.parametrize("plant", plants.PLANTS)
def test_delay_shifts_the_measurement_by_whole_samples(plant: str) -> None:
    p = qt.QuadrotorParams.preset("os4")
    runs = {
        k: qt.simulate(echo_law, gains=(p.m * p.g,), params=p, duration=0.3, dt=1e-3,
                       control_period=5e-3, measurement_delay=k, plant=plant, record_every=5)
        for k in (0, 3)
    }  # fmt: skip
    z = runs[0].state[:, 6]
    assert z[-1] > z[0] + 0.01  # the step moved z
    assert np.array_equal(runs[3].state[:, 6], z)
    # One record per control sample: the delayed echo is the undelayed one 3 samples later,
    # and the first measurement until then.
    now, late = runs[0].inputs[:, 3], runs[3].inputs[:, 3]
    assert np.array_equal(late[3:], now[:-3])
    assert np.array_equal(late[:3], np.full(3, now[0]))
    assert np.any(now[1:] != now[0])


def test_rigid_body_errors_are_one_line() -> None:
    p = qt.QuadrotorParams.preset("os4", tau_m=0.02)
    with pytest.raises(ConfigurationError, match="needs plant 'rigid-body'"):
        qt.simulate(zero_law, params=p, duration=0.01)
    with pytest.raises(ParameterError, match="too short for dt"):
        qt.simulate(zero_law, params=dataclasses.replace(p, tau_m=1e-4), duration=0.01,
                    plant="rigid-body")  # fmt: skip
    with pytest.raises(ConfigurationError, match="variant 'coupled'"):
        qt.simulate(zero_law, duration=0.01, plant="rigid-body", variant="paper-literal")
    with pytest.raises(ConfigurationError, match="unknown plant 'rigid'"):
        qt.simulate(zero_law, duration=0.01, plant="rigid")
    with pytest.raises(ConfigurationError, match="needs sampled control"):
        qt.simulate(zero_law, duration=0.01, measurement_delay=2)
    with pytest.raises(ParameterError, match="tau_m must be >= 0"):
        qt.QuadrotorParams.preset("os4", tau_m=-1.0)


def test_the_euler_singularity_is_an_event_not_a_nan() -> None:
    p = qt.QuadrotorParams.preset("os4")
    x0 = np.zeros(12)
    x0[2], x0[3] = math.pi / 2 - 1e-7, 0.5  # pitching up through 90 deg, no torque
    run = qt.simulate(zero_law, params=p, initial_state=x0, duration=0.1, plant="rigid-body")
    assert np.all(np.isfinite(run.state))
    assert (Event.EULER_SINGULAR, 0.0) in run.run_events()
    assert "theta = ±90 deg" in Event.EULER_SINGULAR.meaning
    # Exactly at 90 deg the measurement is finite too.
    at_90 = np.zeros(18)
    at_90[[6, 8]] = math.sqrt(0.5)
    at_90[10:13] = (0.3, 0.2, 0.1)
    assert np.all(np.isfinite(plants.measure(at_90)))
