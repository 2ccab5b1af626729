"""The model: hand-written reference values, fixed points, closed forms, mixer and Jacobians."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadtrack import QuadrotorParams, dynamics
from quadtrack.errors import ConfigurationError


def reference_derivative(x: np.ndarray, u: np.ndarray, p: QuadrotorParams) -> np.ndarray:
    """The corrected eq. (3), typed independently from the errata, with plain numpy."""
    phi, dphi, theta, dtheta, psi, dpsi, _, dz, _, dx, _, dy = x
    U1, U2, U3, U4 = u
    w4_minus_w2, w3_minus_w1 = U2 / p.b, U3 / p.b
    s13, s24 = (U1 / p.b + U4 / p.d) / 2, (U1 / p.b - U4 / p.d) / 2
    w1, w3 = (s13 - w3_minus_w1) / 2, (s13 + w3_minus_w1) / 2
    w2, w4 = (s24 - w4_minus_w2) / 2, (s24 + w4_minus_w2) / 2
    om = [math.sqrt(max(w, 0.0)) for w in (w1, w2, w3, w4)]
    omega_r = -om[0] + om[1] - om[2] + om[3]
    return np.array(
        [
            dphi,
            dtheta * dpsi * (p.Iy - p.Iz) / p.Ix - p.Jr / p.Ix * dtheta * omega_r
            + p.l / p.Ix * U2 - p.K1 * p.l / p.Ix * dphi,
            dtheta,
            dphi * dpsi * (p.Iz - p.Ix) / p.Iy + p.Jr / p.Iy * dphi * omega_r
            + p.l / p.Iy * U3 - p.K2 * p.l / p.Iy * dtheta,
            dpsi,
            dphi * dtheta * (p.Ix - p.Iy) / p.Iz + U4 / p.Iz - p.K3 * p.l / p.Iz * dpsi,
            dz,
            -p.g + math.cos(phi) * math.cos(theta) * U1 / p.m - p.K4 * p.l / p.m * dz,
            dx,
            (math.cos(phi) * math.sin(theta) * math.cos(psi) + math.sin(phi) * math.sin(psi))
            * U1 / p.m - p.K5 * p.l / p.m * dx,
            dy,
            (math.cos(phi) * math.sin(theta) * math.sin(psi) - math.sin(phi) * math.cos(psi))
            * U1 / p.m - p.K6 * p.l / p.m * dy,
        ]
    )  # fmt: skip


def test_hand_computed_point(params: QuadrotorParams) -> None:
    # OS4, phi = 0.1 rad, dtheta = 0.2, dpsi = 0.3 rad/s, U1 = m g, U2 = 0.01 N. By hand:
    # W = m g/(4b) = 50878.59, dW = U2/(2b) = 159.74; W1 = W3 = W, W2,4 = W -+ dW, so
    # Omega_r = sqrt(W - dW) + sqrt(W + dW) - 2 sqrt(W) = -5.56e-4 rad/s (about -dW^2/(4 W^1.5)).
    # ddphi = 0.2*0.3*(-0.0055/0.0075) - 0.008*0.2*(-5.56e-4) + (0.23/0.0075)*0.01
    #       = -0.044 + 8.9e-7 + 0.3066667 = 0.2626676.
    # ddtheta = -(0.01*0.23/0.0075)*0.2 = -0.0613333; ddpsi = -(0.01*0.23/0.013)*0.3 = -0.0530769.
    # ddz = cos(0.1) * 9.8 - 9.8 = -0.048959; ddy = -sin(0.1) * 9.8 = -0.978367.
    x = np.zeros(12)
    x[0], x[3], x[5] = 0.1, 0.2, 0.3
    u = np.array([params.m * params.g, 0.01, 0.0, 0.0])
    f = dynamics.derivatives(x, u, params)
    assert f[1] == pytest.approx(0.2626676, abs=2e-7)
    assert f[3] == pytest.approx(-0.0613333, abs=2e-7)
    assert f[5] == pytest.approx(-0.0530769, abs=2e-7)
    assert f[7] == pytest.approx(-0.048959, abs=2e-6)
    assert f[11] == pytest.approx(-0.978367, abs=2e-6)
    assert f[[0, 2, 4]] == pytest.approx([0.0, 0.2, 0.3])


def test_matches_independent_formula_at_random_points(params: QuadrotorParams) -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        x = rng.normal(size=12) * [1, 2, 1, 2, 3, 2, 5, 2, 5, 2, 5, 2]
        u = np.array([rng.uniform(0, 15), *rng.normal(scale=0.05, size=2), rng.normal(scale=1e-3)])
        np.testing.assert_allclose(
            dynamics.derivatives(x, u, params), reference_derivative(x, u, params),
            rtol=1e-12, atol=1e-12,
        )  # fmt: skip


def test_hover_is_a_fixed_point(params: QuadrotorParams) -> None:
    for psi in (0.0, 1.0, -2.5):
        x = np.zeros(12)
        x[4], x[6], x[8], x[10] = psi, 3.0, -1.0, 2.0
        f = dynamics.derivatives(x, dynamics.hover_inputs(params), params)
        np.testing.assert_allclose(f, 0.0, atol=1e-14)


def test_batch_shapes_and_broadcasting(params: QuadrotorParams) -> None:
    x = np.random.default_rng(0).normal(size=(3, 5, 12))
    u = dynamics.hover_inputs(params)
    f = dynamics.derivatives(x, u, params)
    assert f.shape == (3, 5, 12)
    np.testing.assert_array_equal(f[1, 2], dynamics.derivatives(x[1, 2], u, params))


def test_disturbance_adds_to_accelerations_only(params: QuadrotorParams) -> None:
    x = np.zeros(12)
    d = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    f0 = dynamics.derivatives(x, dynamics.hover_inputs(params), params)
    f1 = dynamics.derivatives(x, dynamics.hover_inputs(params), params, d)
    np.testing.assert_allclose(f1 - f0, [0, 1, 0, 2, 0, 3, 0, 4, 0, 5, 0, 6], atol=1e-14)


def test_gyroscopic_signs_are_opposite_on_roll_and_pitch(params: QuadrotorParams) -> None:
    # -omega x (0, 0, Jr Omega_r) = (-Jr q Omega_r, +Jr p Omega_r, 0): with Omega_r > 0 a roll
    # rate pushes pitch positive and a pitch rate pushes roll negative. U4 < 0 speeds up
    # rotors 2 and 4, so Omega_r = -O1 + O2 - O3 + O4 > 0.
    u = np.array([params.m * params.g, 0.0, 0.0, -0.005])
    x = np.zeros(12)
    x[1] = 1.0
    assert dynamics.derivatives(x, u, params)[3] > 0
    x = np.zeros(12)
    x[3] = 1.0
    f = dynamics.derivatives(x, u, params)
    assert f[1] < 0


def test_paper_literal_variant_uses_ux_uy(params: QuadrotorParams) -> None:
    x = np.zeros(12)
    x[0] = 0.5  # a roll that would push y in the coupled model
    u = np.array([params.m * params.g, 0, 0, 0, 0.1, -0.2])
    f = dynamics.derivatives(x, u, params, variant="paper-literal")
    assert f[9] == pytest.approx(0.1 * params.g)
    assert f[11] == pytest.approx(-0.2 * params.g)
    with pytest.raises(ConfigurationError, match=r"\(\.\.\., 6\)"):
        dynamics.derivatives(x, u[:4], params, variant="paper-literal")
    with pytest.raises(ConfigurationError, match="allowed: coupled, paper-literal"):
        dynamics.derivatives(x, u[:4], params, variant="literal")


def test_free_fall_with_drag_closed_form(params: QuadrotorParams) -> None:
    # U = 0: dz' = -g - k dz, k = K4 l/m: dz(t) = -(g/k)(1 - e^-kt) from rest (checked here on f).
    k = params.K4 * params.l / params.m
    for v in (0.0, -3.0, 2.0):
        x = np.zeros(12)
        x[7] = v
        assert dynamics.derivatives(x, np.zeros(4), params)[7] == pytest.approx(-params.g - k * v)


def test_mixer_round_trip(params: QuadrotorParams) -> None:
    rng = np.random.default_rng(5)
    omega = rng.uniform(100.0, 400.0, size=(50, 4))
    u = dynamics.unmix(omega, params)
    np.testing.assert_allclose(dynamics.mix(u, params), omega, rtol=1e-12)
    np.testing.assert_allclose(
        dynamics.unmix(dynamics.mix(u, params), params), u, rtol=1e-10, atol=1e-12
    )


def test_mixer_hover_and_infeasible(params: QuadrotorParams) -> None:
    np.testing.assert_allclose(
        dynamics.mix(dynamics.hover_inputs(params), params), params.hover_rotor_speed, rtol=1e-14
    )
    # A roll command larger than the thrust allows: Omega2^2 < 0 is realised as 0.
    speeds = dynamics.mix([0.1, 5.0, 0.0, 0.0], params)
    assert speeds[1] == 0.0 and np.all(np.isfinite(speeds))


def test_rotor_limits_clip_the_applied_inputs() -> None:
    p = QuadrotorParams.preset("os4", omega_min=50.0, omega_max=300.0)
    # Full-thrust command: every rotor would need sqrt(40/(4b)) = 565 rad/s > 300.
    u = np.array([40.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(dynamics.mix(u, p), 300.0)
    f = dynamics.derivatives(np.zeros(12), u, p)
    applied_thrust = 4 * p.b * 300.0**2
    assert f[7] == pytest.approx(applied_thrust / p.m - p.g)
    unlimited = dynamics.derivatives(np.zeros(12), u, QuadrotorParams.preset("os4"))
    assert unlimited[7] == pytest.approx(40.0 / p.m - p.g)


def _numeric_jacobians(x, u, p, variant="coupled", h=1e-6):  # type: ignore[no-untyped-def]
    f = lambda xx, uu: dynamics.derivatives(xx, uu, p, variant=variant)  # noqa: E731
    a = np.column_stack([(f(x + h * e, u) - f(x - h * e, u)) / (2 * h) for e in np.eye(12)])
    b = np.column_stack([(f(x, u + h * e) - f(x, u - h * e)) / (2 * h) for e in np.eye(u.size)])
    return a, b


@pytest.mark.parametrize("variant", ["coupled", "paper-literal"])
def test_linearize_matches_finite_differences(params: QuadrotorParams, variant: str) -> None:
    rng = np.random.default_rng(11)
    for _ in range(10):
        x = rng.normal(size=12) * 0.6
        u = np.array([rng.uniform(4, 9), *rng.normal(scale=0.03, size=2), rng.normal(scale=5e-4)])
        if variant == "paper-literal":
            u = np.concatenate([u, rng.normal(scale=0.3, size=2)])
        a, b = dynamics.linearize(x, u, params, variant=variant)
        a_num, b_num = _numeric_jacobians(x, u, params, variant)
        np.testing.assert_allclose(a, a_num, atol=2e-6 * (1 + np.abs(a_num).max()))
        np.testing.assert_allclose(b, b_num, atol=2e-6 * (1 + np.abs(b_num).max()))


def test_linearize_at_hover_reproduces_the_papers_entries(params: QuadrotorParams) -> None:
    p = params
    a, b = dynamics.linearize(np.zeros(12), dynamics.hover_inputs(p), p)
    # The paper's f1..f6 (drag) and b1..b3 (input gains), in the rows where they belong.
    f = [-p.K1 * p.l / p.Ix, -p.K2 * p.l / p.Iy, -p.K3 * p.l / p.Iz, -p.K4 * p.l / p.m,
         -p.K5 * p.l / p.m, -p.K6 * p.l / p.m]  # fmt: skip
    for k, row in enumerate((1, 3, 5, 7, 9, 11)):
        assert a[row, row] == pytest.approx(f[k])
        assert a[row - 1, row] == 1.0
    assert b[1, 1] == pytest.approx(p.l / p.Ix)
    assert b[3, 2] == pytest.approx(p.l / p.Iy)
    assert b[5, 3] == pytest.approx(1.0 / p.Iz)  # U4 is a torque: 1/Iz, not l/Iz
    # What the paper's A and B lack: the thrust column is 1/m on z (the paper prints -g), and
    # x, y couple to the attitude through gravity.
    assert b[7, 0] == pytest.approx(1.0 / p.m)
    assert a[9, 2] == pytest.approx(p.g)  # ddx = g theta
    assert a[11, 0] == pytest.approx(-p.g)  # ddy = -g phi
    # Nothing else is non-zero at hover (gyroscopic terms vanish with the rates).
    mask = np.zeros_like(a, dtype=bool)
    mask[[0, 2, 4, 6, 8, 10], [1, 3, 5, 7, 9, 11]] = True
    mask[[1, 3, 5, 7, 9, 11], [1, 3, 5, 7, 9, 11]] = True
    mask[9, 2] = mask[11, 0] = True
    assert np.all(a[~mask] == 0.0)


def test_coupled_hover_linearization_is_controllable(params: QuadrotorParams) -> None:
    a, b = dynamics.linearize(np.zeros(12), dynamics.hover_inputs(params), params)
    ctrb = np.hstack([np.linalg.matrix_power(a, k) @ b for k in range(12)])
    assert np.linalg.matrix_rank(ctrb) == 12


def test_bad_shapes_are_refused(params: QuadrotorParams) -> None:
    with pytest.raises(ConfigurationError, match=r"state must have shape \(\.\.\., 12\)"):
        dynamics.derivatives(np.zeros(11), np.zeros(4), params)
    with pytest.raises(ConfigurationError, match="inputs must have shape"):
        dynamics.derivatives(np.zeros(12), np.zeros(3), params)
    with pytest.raises(ConfigurationError, match=r"state must have shape \(12,\)"):
        dynamics.linearize(np.zeros((2, 12)), np.zeros(4), params)
