"""The Euler-angle model against an independent rigid body (rotation matrix and body rates).

The rigid body here is built from first principles: position and velocity in the earth frame,
orientation as a rotation matrix R (body to earth, ZYX convention), body rates omega, with

    m dv/dt = R (0, 0, U1) - m g e3 - drag,     dR/dt = R [omega]x,
    I domega/dt = tau - omega x (I omega) - omega x (0, 0, Jr Omega_r) - drag.

The paper's model writes the rotational equations directly in Euler angles and treats the Euler
rates as body rates. That is exact to first order about hover, so the two agree closely at small
angles; at large angles they differ because Euler rates = T(phi, theta) omega with T != identity
(the paper's own T matrix), which the Euler model ignores. The second test shows the gap.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import quadtrack as qt
from conftest import open_loop_law
from quadtrack import dynamics
from quadtrack.controllers import ZERO_MEMORY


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


def rigid_body_rhs(p: qt.QuadrotorParams, gains: tuple[float, ...]):  # type: ignore[no-untyped-def]
    inertia = np.diag([p.Ix, p.Iy, p.Iz])

    def rhs(t: float, s: np.ndarray) -> np.ndarray:
        v, r, w = s[3:6], s[6:15].reshape(3, 3), s[15:18]
        u, _ = open_loop_law(t, (0.0,) * 12, (0.0,) * 18, gains, ZERO_MEMORY)
        omega = dynamics.mix(np.array(u[:4]), p)
        omega_r = -omega[0] + omega[1] - omega[2] + omega[3]
        force = r @ np.array([0, 0, u[0]]) - np.array([0, 0, p.m * p.g])
        force -= p.l * np.array([p.K5, p.K6, p.K4]) * v
        torque = np.array([p.l * u[1], p.l * u[2], u[3]])
        torque -= np.cross(w, inertia @ w) + np.cross(w, [0, 0, p.Jr * omega_r])
        torque -= p.l * np.array([p.K1, p.K2, p.K3]) * w
        w_hat = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        return np.concatenate(
            [v, force / p.m, (r @ w_hat).ravel(), np.linalg.solve(inertia, torque)]
        )

    return rhs


def compare(amplitude: float, p: qt.QuadrotorParams) -> float:
    """Largest angle difference [rad] between the two models over 1.5 s of open-loop input."""
    gains = (p.m * p.g, amplitude, -0.8 * amplitude, 0.3 * amplitude * p.Iz / p.l)
    euler = qt.simulate(open_loop_law, gains=gains, params=p, duration=1.5, record_every=10)
    s0 = np.concatenate([np.zeros(6), np.eye(3).ravel(), np.zeros(3)])
    sol = solve_ivp(rigid_body_rhs(p, gains), (0, 1.5), s0, method="DOP853", rtol=1e-11,
                    atol=1e-12, t_eval=euler.t)  # fmt: skip
    angles = np.array(
        [matrix_to_euler(sol.y[6:15, k].reshape(3, 3)) for k in range(sol.y.shape[1])]
    )
    gap = np.abs(angles - euler.state[:, [0, 2, 4]]).max()
    position_gap = np.abs(sol.y[0:3].T - euler.state[:, [8, 10, 6]]).max()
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


def test_euler_round_trip() -> None:
    for angles in [(0.1, -0.2, 0.3), (-1.0, 0.5, 2.0)]:
        assert matrix_to_euler(euler_to_matrix(*angles)) == pytest.approx(angles)
