"""Nonsingular terminal SMC: finite at ė = 0, the convergence-time bounds of
docs/derivations/ntsmc.md on a perturbed double integrator, the law by hand, quadrotor runs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

import quadtrack as qt
from law_checks import assert_batch_equals_single, assert_compiled_equals_python, command
from quadtrack import scenarios
from quadtrack.controllers import NTSMC, NTSMCGains
from quadtrack.controllers.ntsmc import (
    convergence_time_bound,
    reaching_time_bound,
    sliding_time_bound,
)
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.kernels.laws._common import ntsmc_acceleration

BETA, POWER, K, LAM = 0.5, 1.4, 2.0, 1.0
AMP, OMEGA = 0.5, 3.0  # d(t) = AMP sin(OMEGA t): |d| <= 0.5 < k


@njit(error_model="numpy")
def double_integrator(e0, de0, beta, power, k, lam, h, duration):  # type: ignore[no-untyped-def]
    """ë = a(e, ė) + d(t) with the sign law, RK4 at step h. Returns the times t, e, ė, s."""
    n = round(duration / h)
    out = np.empty((n + 1, 4))
    e, de = e0, de0
    for i in range(n + 1):
        t = i * h
        a1, s = ntsmc_acceleration(e, de, beta, power, k, lam, 1.0, True)
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = t, e, de, s
        a1 += AMP * math.sin(OMEGA * t)
        e2, de2 = e + h / 2 * de, de + h / 2 * a1
        a2, _ = ntsmc_acceleration(e2, de2, beta, power, k, lam, 1.0, True)
        a2 += AMP * math.sin(OMEGA * (t + h / 2))
        e3, de3 = e + h / 2 * de2, de + h / 2 * a2
        a3, _ = ntsmc_acceleration(e3, de3, beta, power, k, lam, 1.0, True)
        a3 += AMP * math.sin(OMEGA * (t + h / 2))
        e4, de4 = e + h * de3, de + h * a3
        a4, _ = ntsmc_acceleration(e4, de4, beta, power, k, lam, 1.0, True)
        a4 += AMP * math.sin(OMEGA * (t + h))
        e += h / 6 * (de + 2 * de2 + 2 * de3 + de4)
        de += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    return out


def test_finite_and_continuous_at_zero_error_rate() -> None:
    # ė = 0 exactly, from many errors and gains: ë = −k switch(e) − λ e (s = e), finite;
    # ė = ±1e-12 changes it by |ė|^(2−r)/(β r) + β |ė|^r (k/Φ + λ), tiny (no blow-up).
    rng = np.random.default_rng(5)
    for _ in range(2000):
        e = rng.uniform(-3, 3)
        beta, power = rng.uniform(0.01, 2.0), rng.uniform(1.01, 1.99)
        k, lam, width = rng.uniform(0.1, 20), rng.uniform(0.1, 200), rng.uniform(0.01, 1)
        acc, s = ntsmc_acceleration(e, 0.0, beta, power, k, lam, width, False)
        assert s == e
        assert acc == pytest.approx(-k * min(max(e / width, -1.0), 1.0) - lam * e, rel=1e-14)
        for tiny in (1e-12, -1e-12):
            near, _ = ntsmc_acceleration(e, tiny, beta, power, k, lam, width, False)
            step = 1e-12 ** (2 - power) / (beta * power) + beta * 1e-12**power * (k / width + lam)
            assert abs(near - acc) <= 1.01 * step
    # The singular terminal surface s = ė + β |e|^(q/p) sign(e) would need β (q/p) |e|^(q/p−1) ė:
    # at e = 1e-12, ė = 1, q/p = 1/1.4 it is 2.7e3 β and grows without bound as e → 0. Here the
    # one fractional power, |ė|^(2−r), stays below 1/(β r) for |ė| <= 1, at any e.
    for e in (0.0, 1e-300, 1e-12, 1.0):
        acc, _ = ntsmc_acceleration(e, 1.0, BETA, POWER, 0.0, 0.0, 1.0, True)
        assert acc == pytest.approx(-1.0 / (BETA * POWER))


def test_full_law_is_finite_with_rates_at_zero() -> None:
    # The quadrotor law at random attitudes and positions with every rate exactly 0.
    params = qt.QuadrotorParams.preset("paper")
    bound = NTSMC().bind(params, "coupled")
    gains = tuple(bound.gains)
    rng = np.random.default_rng(9)
    for _ in range(500):
        x = np.zeros(12)
        x[[0, 2, 4]] = rng.uniform(-1.2, 1.2, 3)
        x[[6, 8, 10]] = rng.uniform(-5, 5, 3)
        ref = np.zeros(18)
        ref[[9, 12, 15]] = rng.uniform(-5, 5, 3)
        u, _ = bound.law(0.0, tuple(x), tuple(ref), gains, (0.0,) * 12)
        assert np.all(np.isfinite(u)) and np.abs(u[:4]).max() < 100.0


def test_bounds_by_hand() -> None:
    # Sliding: β^(1/r) |e|^(1−1/r) / (1 − 1/r); β = 0.5, r = 1.4, e = 1: 0.5^(1/1.4) / (0.4/1.4)
    # = 0.6095068 / 0.2857143 = 2.1332738 s.
    assert sliding_time_bound(1.0, BETA, POWER) == pytest.approx(2.1332738, rel=1e-7)
    # Reaching from (e, ė) = (1, 0), k − D = 1.5: s = 1, no phase A; ē = (0.5·1.4·1.5)^(1/0.6)
    # = 1.05^(5/3) = 1.0847146; rise ē/2 / (1.5 (1 − 2^−0.6)) = 0.5423573 / 0.5103690 = 1.0626767;
    # then 2 e / ē = 1.8438029. Total 2.9064796 s.
    assert reaching_time_bound(1.0, 0.0, BETA, POWER, K, AMP) == pytest.approx(2.9064796, rel=1e-6)
    assert reaching_time_bound(1.0, 0.0, BETA, POWER, K, K) == math.inf
    assert convergence_time_bound(1.0, 0.0, BETA, POWER, K, AMP) == pytest.approx(
        2.9064796 + 2.1332738, rel=1e-6
    )


@pytest.mark.parametrize(("e0", "de0"), [(1.0, 0.0), (-0.5, 2.0), (2.0, 1.0), (0.3, -3.0)])
def test_convergence_within_the_bounds(e0: float, de0: float) -> None:
    h = 1e-5
    run = double_integrator(e0, de0, BETA, POWER, K, LAM, h, 8.0)
    t, e, _, s = run.T
    # Reaching: the first time s changes sign (the sign law then holds it there).
    crossing = int(np.argmax(np.sign(s) != np.sign(s[0])))
    assert crossing > 0
    t_reach = t[crossing]
    assert t_reach <= reaching_time_bound(e0, de0, BETA, POWER, K, AMP)
    # On the surface for good, within the discretisation's O(h) chatter.
    assert np.abs(s[crossing:]).max() < 1e-3
    # Sliding: ė = −(|e|/β)^(1/r) sign(e) reaches e = 0 in exactly sliding_time_bound(e(t_r)).
    # Measured from e(t_r) down to |e| = 1e-3, compared with the formula's time for the same.
    late = np.abs(e) > 1e-3
    t_small = t[np.nonzero(late)[0][-1] + 1]
    exact = sliding_time_bound(e[crossing], BETA, POWER) - sliding_time_bound(1e-3, BETA, POWER)
    assert t_small - t_reach == pytest.approx(exact, rel=0.02, abs=5e-3)
    assert t_small <= convergence_time_bound(e0, de0, BETA, POWER, K, AMP)
    assert np.abs(e[t > t_small]).max() <= 1e-3  # and stays


@pytest.fixture
def paper() -> qt.QuadrotorParams:
    return qt.QuadrotorParams.preset("paper")


def test_ntsmc_by_hand(paper: qt.QuadrotorParams) -> None:
    # Defaults: β = 0.05, r = 1.2, k = 20, λ = 110, Φ = 0.05 (roll); attitude mode.
    # φ = 0.1, at rest: e = 0.1, ė = 0, s = 0.1, sat = 1; ë = −20 − 11 = −31,
    # U2 = −31 Ix/l = −31 · 0.0075/0.23 = −1.0108696 N; U1 = m g / cos 0.1 = 2.2653172 N.
    x = np.zeros(12)
    x[0] = 0.1
    u, rate = command(NTSMC(position_control=False), paper, x)
    assert u[1] == pytest.approx(-1.0108696, abs=1e-7)
    assert u[0] == pytest.approx(2.2653172, abs=1e-7)
    assert u[2] == 0.0 and u[3] == 0.0 and rate == (0.0,) * 12
    # φ = 0, φ̇ = 0.5: s = 0.05 · 0.5^1.2 = 0.0217638, ë = −0.5^0.8/(0.05 · 1.2) − 20 s/Φ − 110 s
    # = −9.5724834 − 8.7055056 − 2.3940140 = −20.6720060; plus the drag term K1 l/Ix · φ̇
    # = 0.3066667 · 0.5: v = −20.5186726, U2 = v Ix/l = −0.6690872 N.
    x = np.zeros(12)
    x[1] = 0.5
    u, _ = command(NTSMC(position_control=False), paper, x)
    assert u[1] == pytest.approx(-0.6690872, abs=1e-7)


def test_gains_validated() -> None:
    with pytest.raises(ParameterError, match=r"NTSMCGains\.power must be in \(1, 2\)"):
        NTSMCGains(power=2.0)
    with pytest.raises(ParameterError, match=r"NTSMCGains\.power must be in \(1, 2\)"):
        NTSMCGains(power=1.0)
    with pytest.raises(ParameterError, match=r"NTSMCGains\.beta_z must be > 0"):
        NTSMCGains(beta_z=-1.0)
    with pytest.raises(ConfigurationError, match="switching must be one of sat, sign"):
        NTSMCGains(switching="tanh")


def test_compiled_equals_python_and_batch_equals_single(paper: qt.QuadrotorParams) -> None:
    x0 = np.zeros(12)
    x0[[0, 2, 4, 6, 8]] = (0.3, -0.2, 0.5, 0.5, -0.5)
    assert_compiled_equals_python(NTSMC(), paper, x0)
    assert_compiled_equals_python(NTSMC(), paper, x0, variant="paper-literal")
    assert_batch_equals_single(NTSMC(), paper)


def test_default_gains_complete_scenarios_one_to_three() -> None:
    for name in ("I", "II", "III"):
        r = scenarios.load(name).run("ntsmc")
        assert r.statuses() == [qt.Status.COMPLETED], name
        final = r.reference[-1, [4, 5, 3, 2], 0]
        np.testing.assert_allclose(r.state[-1, [8, 10, 6, 4]], final, atol=2e-3, err_msg=name)
