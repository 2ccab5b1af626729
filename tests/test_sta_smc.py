"""Super-twisting SMC: the scalar algorithm's finite-time convergence and continuity, the
Lyapunov bound of docs/derivations/sta-smc.md, the law by hand, and the quadrotor runs."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from numba import njit

import quadtrack as qt
from law_checks import assert_batch_equals_single, assert_compiled_equals_python, command
from quadtrack import scenarios
from quadtrack.controllers import SMCBS, STASMC, SMCBSGains, STASMCGains
from quadtrack.controllers.sta_smc import convergence_time_bound, gains_suffice
from quadtrack.errors import ParameterError
from quadtrack.kernels.laws._common import super_twisting
from quadtrack.metrics import chattering_index, step_info

# The perturbed double integrator: ẍ = u + d(t), d = A sin(ω t) + B, so |ḋ| ≤ L = A ω.
# Sliding variable s = ẋ + c x, u = −c ẋ + w with w the super-twisting term: ṡ = w + d.
K1, K2, C = 3.0, 3.0, 1.0
AMP, OMEGA, BIAS = 0.5, 2.0, 0.3
L = AMP * OMEGA  # 1.0


@njit(error_model="numpy")
def _rhs(t, x, dx, v, k1, k2, c, sign_law):  # type: ignore[no-untyped-def]
    s = dx + c * x
    if sign_law:  # first-order SMC for comparison: w = −k1 sign(s), no memory
        w, rate = -k1 * (1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)), 0.0
    else:
        w, rate = super_twisting(s, v, k1, k2)
    d = AMP * math.sin(OMEGA * t) + BIAS
    return dx, -c * dx + w + d, rate, w


@njit(error_model="numpy")
def double_integrator(k1, k2, c, state, t0, h, duration, tol, sign_law):  # type: ignore[no-untyped-def]
    """RK4 with step h from ``state = (x, ẋ, v)`` at t0. Returns the last times |s| or |ṡ|
    exceeded ``tol`` and ``tol / 100``, the largest |Δw| over a step, and the final state."""
    n = round(duration / h)
    x, dx, v = state
    last_out, last_out_fine = t0, t0
    _, _, _, w_prev = _rhs(t0, x, dx, v, k1, k2, c, sign_law)
    jump = 0.0
    for i in range(n):
        t = t0 + i * h
        a1, b1, c1, _ = _rhs(t, x, dx, v, k1, k2, c, sign_law)
        a2, b2, c2, _ = _rhs(t + h / 2, x + h / 2 * a1, dx + h / 2 * b1, v + h / 2 * c1, k1, k2, c,
                             sign_law)  # fmt: skip
        a3, b3, c3, _ = _rhs(t + h / 2, x + h / 2 * a2, dx + h / 2 * b2, v + h / 2 * c2, k1, k2, c,
                             sign_law)  # fmt: skip
        a4, b4, c4, _ = _rhs(t + h, x + h * a3, dx + h * b3, v + h * c3, k1, k2, c, sign_law)
        x += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        dx += h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
        v += h / 6 * (c1 + 2 * c2 + 2 * c3 + c4)
        s = dx + c * x
        _, ddx, _, w = _rhs(t + h, x, dx, v, k1, k2, c, sign_law)
        sdot = ddx + c * dx
        jump = max(jump, abs(w - w_prev))
        w_prev = w
        if abs(s) > tol or abs(sdot) > tol:
            last_out = t + h
        if abs(s) > tol / 100 or abs(sdot) > tol / 100:
            last_out_fine = t + h
    return last_out, last_out_fine, jump, (x, dx, v)


START = (1.0, 1.0, 0.0)  # x, ẋ, v: s(0) = ẋ + x = 2, ξ(0) = v + d(0) = 0.3


def test_gain_condition_and_bound() -> None:
    # k2 > L + 2 L²/k1²: 3 > 1 + 2/9; at k1 = 1 it needs k2 > 3.
    assert gains_suffice(3.0, 3.0, 1.0)
    assert not gains_suffice(1.0, 3.0, 1.0) and gains_suffice(1.0, 3.01, 1.0)
    assert not gains_suffice(5.0, 1.0, 1.0)  # k2 > L is necessary
    assert convergence_time_bound(1.0, 2.0, 1.0, 1.0, 0.0) == math.inf
    # Farther starts and larger disturbances take longer (same gains, so the same P).
    near = convergence_time_bound(K1, K2, L, 0.1, 0.0)
    assert near < convergence_time_bound(K1, K2, L, 1.0, 0.0) < math.inf
    far = convergence_time_bound(K1, K2, L, 1.0, 0.0)
    assert convergence_time_bound(K1, K2, 0.5, 1.0, 0.0) < far


def test_lyapunov_derivative_is_negative_under_the_condition() -> None:
    # The derivation's inequality itself, sampled: V = ζᵀPζ, ζ = (|s|^½ sign s, ξ), and
    # |ζ1| V̇ = 2 ζᵀP (A ζ + B ϱ) must be < 0 for every |ϱ| ≤ L |ζ1| when k2 > L + 2L²/k1²;
    # for gains that break the condition some sample must make it positive.
    rng = np.random.default_rng(3)

    def worst(k1: float, k2: float, bound: float) -> float:
        p = 0.5 * np.array([[4 * k2 + k1**2, -k1], [-k1, 2.0]])
        a = np.array([[-k1 / 2, 0.5], [-k2, 0.0]])
        zeta = rng.normal(size=(200_000, 2))
        rho = rng.uniform(-1, 1, size=200_000) * bound * np.abs(zeta[:, 0])
        flow = zeta @ a.T + np.outer(rho, [0.0, 1.0])
        vdot = 2 * np.einsum("ni,ij,nj->n", zeta, p, flow) / np.sum(zeta**2, axis=1)
        return float(vdot.max())

    for k1, k2, bound in ((3.0, 3.0, 1.0), (1.0, 3.2, 1.0), (10.0, 1.05, 1.0), (2.0, 10.0, 3.0)):
        assert gains_suffice(k1, k2, bound)
        assert worst(k1, k2, bound) < 0.0
    assert worst(1.0, 1.5, 1.0) > 0.0  # 1.5 < 1 + 2: the quadratic V is no certificate here


def test_super_twisting_reaches_zero_in_finite_time_within_the_bound() -> None:
    # From s(0) = 2, ξ(0) = 0.3. RK4 at h = 1e-5 to t = 1 s, where s is still far from 0, then
    # at h = 1e-7: the step's own error in ṡ is about k2 h = 3e-7, below the 1e-6 asked for.
    # (Measured: the 1e-4 and 1e-6 neighbourhoods are entered for good at 1.1457 s.)
    bound = convergence_time_bound(K1, K2, L, 2.0, BIAS)
    _, _, _, middle = double_integrator(K1, K2, C, START, 0.0, 1e-5, 1.0, 1e-4, False)
    assert abs(middle[1] + C * middle[0]) > 1e-3
    last_4, last_6, _, _ = double_integrator(K1, K2, C, middle, 1.0, 1e-7, 0.4, 1e-4, False)
    assert 1.0 < last_6 < 1.3  # in the 1e-6 neighbourhood from t = last_6 to 1.4 s
    assert last_6 < bound
    # Finite time, not exponential: 1e-4 and 1e-6 are entered within 5 ms of each other (an
    # exponential approach would need ln(100)/rate more: 0.46 s at the rate 10 /s).
    assert last_6 - last_4 < 5e-3


def test_super_twisting_command_is_continuous_unlike_sign() -> None:
    # Largest change of w over one step, over 3 s (reaching and sliding). Where s crosses 0 with
    # ṡ ≠ 0 (the reaching phase twists around the origin) a step moves |s| by about |ṡ| h, so
    # k1 |s|^½ changes by about k1 √(|ṡ| h): the largest jump falls like √h, a factor √10 per
    # decade of h, towards 0 (a continuous command). For sign it stays 2 k1 at every step size.
    steps = (1e-3, 1e-4, 1e-5)
    jumps = [double_integrator(K1, K2, C, START, 0.0, h, 3.0, 1e-6, False)[2] for h in steps]
    signs = [double_integrator(K1, K2, C, START, 0.0, h, 3.0, 1e-6, True)[2] for h in steps]
    # Where the crossing falls within a step is luck: each decade must at least shrink the jump
    # 2.5-fold, two decades like √100 = 10 within a factor 2 (measured: 0.146, 0.046, 0.012).
    for coarse, fine in itertools.pairwise(jumps):
        assert fine < coarse / 2.5
    assert 1 / 20 < jumps[2] / jumps[0] < 1 / 5
    assert jumps[0] < 0.05 * 2 * K1
    np.testing.assert_allclose(signs, 2 * K1)


@pytest.fixture
def paper() -> qt.QuadrotorParams:
    return qt.QuadrotorParams.preset("paper")


def test_sta_smc_by_hand(paper: qt.QuadrotorParams) -> None:
    # phi = 0.1 rad, all else 0, attitude mode, v_phi = 0.5 in memory; defaults α = 10,
    # k1 = 21, k2 = 60. e = −0.1, s = 0 − 0 − 10 (−0.1) = 1.
    # w = −21 √1 · 1 + 0.5 = −20.5; φ̈ asked = −α s − α² e + w = −10 + 10 − 20.5 = −20.5,
    # U2 = −20.5 Ix / l = −20.5 · 0.0075 / 0.23 = −0.66847826 N; v̇_φ = −k2 sign(s) = −60.
    # U1 = m g / cos 0.1 = 2.2653172 N (z channel at rest on target: s_z = 0, no v̇).
    x = np.zeros(12)
    x[0] = 0.1
    memory = np.zeros(12)
    memory[0] = 0.5
    u, rate = command(STASMC(position_control=False), paper, x, memory=memory)
    assert u[1] == pytest.approx(-0.66847826, abs=1e-8)
    assert u[0] == pytest.approx(2.2653172, abs=1e-7)
    assert u[2] == 0.0 and u[3] == 0.0
    assert rate[0] == -60.0 and rate[1:] == (0.0,) * 11
    # z = 0.2 m above a 0 reference, level, at rest: e = −0.2, s_z = 0 − 0 − 5.5 (−0.2) = 1.1,
    # w = −7 √1.1 = −7 · 1.0488088 = −7.3416620; z̈ asked = g − α s − α² e + w
    # = 9.8 − 6.05 + 6.05 − 7.3416620 = 2.4583380; U1 = 0.23 · 2.4583380 = 0.56541775 N;
    # v̇_z = −k2 sign(s) = −16.
    x = np.zeros(12)
    x[6] = 0.2
    u, rate = command(STASMC(position_control=False), paper, x)
    assert u[0] == pytest.approx(0.56541775, abs=1e-8)
    assert rate[3] == -16.0


def test_gains_validated() -> None:
    with pytest.raises(ParameterError, match=r"STASMCGains\.k2_z must be > 0"):
        STASMCGains(k2_z=0.0)
    with pytest.raises(ParameterError, match="max_tilt_deg must be < 90"):
        STASMCGains(max_tilt_deg=90.0)


def test_compiled_equals_python_and_batch_equals_single(paper: qt.QuadrotorParams) -> None:
    x0 = np.zeros(12)
    x0[[0, 2, 4, 6, 8]] = (0.3, -0.2, 0.5, 0.5, -0.5)
    assert_compiled_equals_python(STASMC(), paper, x0)
    assert_compiled_equals_python(STASMC(), paper, x0, variant="paper-literal")
    assert_batch_equals_single(STASMC(), paper)


def test_default_gains_complete_scenarios_one_to_three() -> None:
    for name in ("I", "II", "III"):
        scenario = scenarios.load(name)
        r = scenario.run("sta-smc")
        assert r.statuses() == [qt.Status.COMPLETED], name
        # Final state on the final reference (x, y, z, ψ).
        final = r.reference[-1, [4, 5, 3, 2], 0]
        np.testing.assert_allclose(r.state[-1, [8, 10, 6, 4]], final, atol=2e-3, err_msg=name)


def test_a_constant_disturbance_leaves_no_steady_error(paper: qt.QuadrotorParams) -> None:
    # 10 % heavier vehicle than the law's model: v absorbs the gravity offset, unlike SMC-BS.
    heavy = qt.QuadrotorParams.preset("paper", m=1.1 * paper.m)
    ref = qt.Reference.constant(z=1.0)
    r = qt.simulate(STASMC(), params=heavy, nominal=paper, reference=ref, duration=10.0)
    assert abs(r.state[-1, 6] - 1.0) < 1e-6


def test_chattering_does_not_grow_with_the_sampling_rate_unlike_sign(
    paper: qt.QuadrotorParams,
) -> None:
    # The SMC-BS chattering test's setting: tilted start, sampled control, late window. Sampled,
    # sign flips the command by 2 k at every period: its total variation per second grows like
    # 1/period. The super-twisting command moves by O(period) per period in its discrete
    # sliding mode (|s| = O(period²)), so its total variation per second stays the same.
    # Measured (N/s, U2): period 2 ms: sta-smc 9.93, smc-bs sign 67.3; 1 ms: 9.80, 132.4.
    x0 = np.zeros(12)
    x0[[0, 2]] = (0.5, -0.5)
    index: dict[tuple[str, float], float] = {}
    for period in (2e-3, 1e-3):
        sign = SMCBSGains(switching="sign", k1=2.0, k3=2.0)
        for ctrl in (STASMC(position_control=False), SMCBS(sign, position_control=False)):
            r = qt.simulate(ctrl, params=paper, initial_state=x0, duration=3.0,
                            control_period=period)  # fmt: skip
            late = r.t > 1.5
            index[ctrl.name, period] = max(chattering_index(r.t[late], r.inputs[late, 1:3]))
    assert index["smc-bs", 1e-3] / index["smc-bs", 2e-3] == pytest.approx(2.0, rel=0.1)
    assert index["sta-smc", 1e-3] / index["sta-smc", 2e-3] == pytest.approx(1.0, abs=0.05)
    assert index["sta-smc", 1e-3] < index["smc-bs", 1e-3] / 10


def step_overshoot(distance: float, **gains: float) -> float:
    """Overshoot [%] of x in a step of ``distance`` [m] from hover at the origin."""
    r = qt.simulate(STASMC(STASMCGains(**gains)), reference=qt.Reference.constant(x=distance),
                    duration=20.0, record_every=10)  # fmt: skip
    assert r.statuses() == [qt.Status.COMPLETED]
    return step_info(r.t, r.state[:, 8], y_initial=0.0, y_final=distance).overshoot_pct


def test_a_long_move_overshoots_no_more_than_a_short_one() -> None:
    # Without anti-wind-up the x integral ran through the 20 m step's reaching phase (about 5 s
    # with |s| up to 56 m/s, the tilt clipped for 0.4 s of it) into v = 2.6 m/s² and the step
    # overshot by 1.65 %, against 0.009 % for 1 m.
    short, long = step_overshoot(1.0), step_overshoot(20.0)
    assert long <= short
    assert step_overshoot(20.0, integral_band_xy=1e9) > 100 * short  # the wind-up it prevents


def test_the_integral_band_leaves_scenario_one_alone() -> None:
    # Scenario I's |s_x|, |s_y| stay below 2.97 m/s, inside the 5 m/s band: bit for bit the run
    # without the band.
    scenario = scenarios.load("I")
    wide = dataclasses.replace(scenario, gains={"sta-smc": {"integral_band_xy": 1e9}})
    np.testing.assert_array_equal(scenario.run("sta-smc").state, wide.run("sta-smc").state)
