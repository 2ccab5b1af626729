"""The Euler-angle model against an independent rigid body (rotation matrix and body rates).

The rigid body here is built from first principles: position and velocity in the earth frame,
orientation as a rotation matrix R (body to earth, ZYX convention), body rates omega, with

    m dv/dt = R (0, 0, U1) - m g e3 - drag,     dR/dt = R [omega]x,
    I domega/dt = tau - omega x (I omega) - omega x (0, 0, Jr Omega_r) - drag.

The paper's model writes the rotational equations directly in Euler angles and treats the Euler
rates as body rates. That is exact to first order about hover, so the two agree closely at small
angles; at large angles they differ because Euler rates = T(phi, theta) omega with T != identity
(the paper's own T matrix), which the Euler model ignores. The second test shows the gap.

The rotor speeds come from the mixer equations solved here (``numpy.linalg.solve``), not from
``dynamics.mix``, so the rotors' gyroscopic torque is computed independently too. The last
test makes that torque dominate the pitch motion (errata E3): with the sign of eq. (3) as
printed the pitch would differ from the rigid body's by about twice the torque's effect.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pytest
from numba import njit
from scipy.integrate import solve_ivp

import quadtrack as qt
from conftest import open_loop_law
from quadtrack.controllers import ZERO_MEMORY
from quadtrack.disturbances import Disturbance


@njit(error_model="numpy")
def spinning_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    """Hover thrust, a roll rocking ``gains[1] sin(2 t)`` and a constant yaw torque ``gains[2]``
    (rotors 1, 3 faster than 2, 4: a large rotor momentum ``Jr Omega_r``)."""
    return (gains[0], gains[1] * np.sin(2.0 * t), 0.0, gains[2], 0.0, 0.0), ZERO_MEMORY


def rotor_speeds(u: np.ndarray, p: qt.QuadrotorParams) -> np.ndarray:
    """Rotor speeds [rad/s] that give ``u = (U1, U2, U3, U4)``: the mixer of eq. (4) (rotors
    1, 3 on the x axis, 2, 4 on the y axis; 1, 3 spin the other way from 2, 4), inverted."""
    b, d = p.b, p.d
    mixer = np.array([[b, b, b, b], [0, -b, 0, b], [-b, 0, b, 0], [d, -d, d, -d]])
    return np.sqrt(np.linalg.solve(mixer, u))


def euler_to_matrix(phi: float, theta: float, psi: float) -> np.ndarray:
    cf, sf, ct, st, cp, sp = (
        np.cos(phi),
        np.sin(phi),
        np.cos(theta),
        np.sin(theta),
        np.cos(psi),
        np.sin(psi),
    )
    rz = np.array([[cp, -sp, 0], [sp, cp, 0], [0, 0, 1]])
    ry = np.array([[ct, 0, st], [0, 1, 0], [-st, 0, ct]])
    rx = np.array([[1, 0, 0], [0, cf, -sf], [0, sf, cf]])
    return rz @ ry @ rx


def matrix_to_euler(r: np.ndarray) -> tuple[float, float, float]:
    return (
        float(np.arctan2(r[2, 1], r[2, 2])),
        float(-np.arcsin(r[2, 0])),
        float(np.arctan2(r[1, 0], r[0, 0])),
    )


def rigid_body_rhs(  # type: ignore[no-untyped-def]
    p: qt.QuadrotorParams,
    gains: tuple[float, ...],
    law: Callable[..., tuple[tuple[float, ...], object]] = open_loop_law,
    yaw_torque: float = 0.0,
):
    """Right-hand side of the rigid body under ``law``, with an extra body yaw torque [N m]."""
    inertia = np.diag([p.Ix, p.Iy, p.Iz])

    def rhs(t: float, s: np.ndarray) -> np.ndarray:
        v, r, w = s[3:6], s[6:15].reshape(3, 3), s[15:18]
        u, _ = law(t, (0.0,) * 12, (0.0,) * 18, gains, ZERO_MEMORY)
        omega = rotor_speeds(np.array(u[:4]), p)
        omega_r = -omega[0] + omega[1] - omega[2] + omega[3]
        force = r @ np.array([0, 0, u[0]]) - np.array([0, 0, p.m * p.g])
        force -= p.l * np.array([p.K5, p.K6, p.K4]) * v
        torque = np.array([p.l * u[1], p.l * u[2], u[3] + yaw_torque])
        torque -= np.cross(w, inertia @ w) + np.cross(w, [0, 0, p.Jr * omega_r])
        torque -= p.l * np.array([p.K1, p.K2, p.K3]) * w
        w_hat = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        return np.concatenate(
            [v, force / p.m, (r @ w_hat).ravel(), np.linalg.solve(inertia, torque)]
        )

    return rhs


def rigid_body_angles(
    p: qt.QuadrotorParams, t: np.ndarray, rhs: Callable[[float, np.ndarray], np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """Euler angles ``(n, 3)`` [rad] and positions ``(3, n)`` [m] of the rigid body from rest."""
    s0 = np.concatenate([np.zeros(6), np.eye(3).ravel(), np.zeros(3)])
    sol = solve_ivp(rhs, (0, t[-1]), s0, method="DOP853", rtol=1e-11, atol=1e-12, t_eval=t)
    angles = np.array(
        [matrix_to_euler(sol.y[6:15, k].reshape(3, 3)) for k in range(sol.y.shape[1])]
    )
    return angles, sol.y[0:3]


def compare(amplitude: float, p: qt.QuadrotorParams) -> float:
    """Largest angle difference [rad] between the two models over 1.5 s of open-loop input."""
    gains = (p.m * p.g, amplitude, -0.8 * amplitude, 0.3 * amplitude * p.Iz / p.l)
    euler = qt.simulate(open_loop_law, gains=gains, params=p, duration=1.5, record_every=10)
    angles, positions = rigid_body_angles(p, euler.t, rigid_body_rhs(p, gains))
    gap = np.abs(angles - euler.state[:, [0, 2, 4]]).max()
    position_gap = np.abs(positions.T - euler.state[:, [8, 10, 6]]).max()
    return float(max(gap, position_gap / 10))


def test_small_angles_agree(params: qt.QuadrotorParams) -> None:
    # Angles stay below 0.002 rad: the Euler-rate approximation errs at second order (8e-7).
    peak = compare(1e-4, params)
    assert peak < 2e-6


def test_large_angles_depart_at_second_order(params: qt.QuadrotorParams) -> None:
    # Ten times the input (angles up to 0.02 rad): the gap grows like the angles squared.
    small, large = compare(1e-4, params), compare(1e-3, params)
    assert large > 30 * small
    assert large == pytest.approx(100 * small, rel=0.5)


def test_gyroscopic_pitch_torque_has_the_rigid_body_sign(params: qt.QuadrotorParams) -> None:
    # Errata E3. A yaw torque of 0.02 N m spins rotors 1, 3 at 240 rad/s and 2, 4 at 210 rad/s:
    # Omega_r = -59 rad/s. A bias of -U4/Iz on the yaw channel (a torque -U4 on the rigid body)
    # cancels its yaw acceleration, so yaw stays still and the rotors' momentum turns the roll
    # rocking (up to 0.01 rad) into pitch: +Jr p Omega_r / Iy = -0.47 p rad/s^2.
    u4 = 0.02
    gains = (params.m * params.g, 5e-4, u4)
    spin = Disturbance(bias={"psi": -u4 / params.Iz})
    euler = qt.simulate(spinning_law, gains=gains, params=params, duration=1.5, record_every=10,
                        disturbance=spin)  # fmt: skip
    rhs = rigid_body_rhs(params, gains, spinning_law, yaw_torque=-u4)
    angles, _ = rigid_body_angles(params, euler.t, rhs)
    without_rotors = dataclasses.replace(params, Jr=1e-12)  # rotors of no inertia
    no_gyro, _ = rigid_body_angles(
        params, euler.t, rigid_body_rhs(without_rotors, gains, spinning_law, yaw_torque=-u4)
    )
    pitch_from_rotors = np.abs(angles[:, 1] - no_gyro[:, 1]).max()
    gap = np.abs(angles - euler.state[:, [0, 2, 4]]).max()
    # The rotors' torque moves pitch by 1.8e-3 rad; the models agree to 1e-5 rad (the second
    # order gap of the first tests). With the sign as printed the Euler model's pitch would be
    # off by twice the torque's effect, 3.7e-3 rad.
    assert pitch_from_rotors > 1e-3
    assert gap < pitch_from_rotors / 100


def test_euler_round_trip() -> None:
    for angles in [(0.1, -0.2, 0.3), (-1.0, 0.5, 2.0)]:
        assert matrix_to_euler(euler_to_matrix(*angles)) == pytest.approx(angles)
