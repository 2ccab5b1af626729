"""SMC-BS's integral option (conditional-integrator surfaces on z, x, y): no steady error under
a mass error or a constant push, where the plain law leaves the offset its boundary layer
predicts; the law by hand; compiled == Python, batch == single."""

from __future__ import annotations

import numpy as np
import pytest

import quadtrack as qt
from law_checks import assert_batch_equals_single, assert_compiled_equals_python, command
from quadtrack import scenarios
from quadtrack.controllers import SMCBS, SMCBSGains
from quadtrack.errors import ParameterError
from quadtrack.metrics import step_info

INTEGRAL = SMCBSGains(integral_z=2.0, integral_xy=1.0)


@pytest.fixture
def paper() -> qt.QuadrotorParams:
    return qt.QuadrotorParams.preset("paper")


@pytest.mark.parametrize("mass_factor", [1.1, 0.9])
def test_no_steady_z_error_under_a_ten_percent_mass_error(
    paper: qt.QuadrotorParams, mass_factor: float
) -> None:
    # Plant mass m (1 ± 10 %) times the law's. At rest the plant needs z̈ = 0, i.e. the law's
    # acc_z = g m_true/m_nom; the plain derived law gives acc_z = g − (k7/Φ + k8) s_z with
    # s_z = −α z_e, so z_e = (m_true/m_nom − 1) g / ((k7/Φ + k8) α) = ±0.98 / (6.5 · 4)
    # = ±0.0376923 m below (heavier) or above the reference.
    plant = qt.QuadrotorParams.preset("paper", m=mass_factor * paper.m)
    ref = qt.Reference.constant(z=1.0)
    kw = {"params": plant, "nominal": paper, "reference": ref, "duration": 15.0}
    plain = qt.simulate(SMCBS(), **kw)
    offset = (mass_factor - 1.0) * paper.g / (6.5 * 4.0)
    assert 1.0 - plain.state[-1, 6] == pytest.approx(offset, abs=1e-6)
    with_integral = qt.simulate(SMCBS(INTEGRAL), **kw)
    assert with_integral.statuses() == [qt.Status.COMPLETED]
    assert abs(with_integral.state[-1, 6] - 1.0) <= 1e-6
    # ... and the integral state holds what the offset was: k0 σ = s at equilibrium.
    assert abs(with_integral.state[-1, 7]) < 1e-6


def test_no_steady_position_error_under_a_constant_push(paper: qt.QuadrotorParams) -> None:
    # A constant 0.2 m/s² acceleration on x (a steady wind): the plain law settles at
    # s_x = 0.2/(k9/Φ + k10) = 0.2/5.3, x_e = s_x/α5 = 0.0150943 m downwind; the integral
    # surface brings it back.
    push = qt.Disturbance(bias={"x": 0.2})
    kw = {"params": paper, "disturbance": push, "duration": 20.0}
    plain = qt.simulate(SMCBS(), **kw)
    assert plain.state[-1, 8] == pytest.approx(0.2 / 5.3 / 2.5, abs=1e-6)
    with_integral = qt.simulate(SMCBS(INTEGRAL), **kw)
    assert abs(with_integral.state[-1, 8]) <= 1e-6


def test_the_transient_is_nearly_unchanged(paper: qt.QuadrotorParams) -> None:
    # |σ̇ + k0 σ| <= Φ keeps |σ| <= Φ/k0 for good (σ(0) = 0): the integral can add at most Φ
    # to s, a bounded push rather than a wound-up one. Measured on Scenario I, not a derived
    # bound: z, x, y overshoot 3.0, 3.2, 2.5 % (plain: 0) and settle in 1.72, 2.68, 2.62 s
    # (plain: 1.26, 2.18, 2.18 s). The test guards that regression at 5 % and +1 s.
    scenario = scenarios.load("I")
    x0 = scenario.initial_state
    runs = {}
    for name, gains in (("plain", SMCBSGains()), ("integral", INTEGRAL)):
        r = qt.simulate(SMCBS(gains), params=paper, initial_state=x0, duration=10.0)
        assert r.statuses() == [qt.Status.COMPLETED]
        runs[name] = {i: step_info(r.t, r.state[:, i], y_initial=x0[i], y_final=0.0)
                      for i in (6, 8, 10)}  # fmt: skip
    for i in (6, 8, 10):
        plain, integral = runs["plain"][i], runs["integral"][i]
        assert plain.settling_time_s is not None and integral.settling_time_s is not None
        assert integral.settling_time_s < plain.settling_time_s + 1.0
        assert integral.overshoot_pct < 5.0


def test_integral_surface_by_hand(paper: qt.QuadrotorParams) -> None:
    # z = 0.2 m above a 0 reference, level, at rest, σ_z = 0.1 in memory, k0 = 2 (α4 = 4,
    # k7 = 0.5, k8 = 6, Φ = 1): s0 = 0 − 0 − 4 (−0.2) = 0.8; s = 0.8 + 2 · 0.1 = 1.0;
    # σ̇ = −2 · 0.1 + sat(1.0) = 0.8; acc_z = g + (−α s0) − α² z_e − k0 σ̇ − k7 sat(s) − k8 s
    # = 9.8 − 3.2 + 3.2 − 1.6 − 0.5 − 6 = 1.7; U1 = m acc_z = 0.23 · 1.7 = 0.391 N.
    x = np.zeros(12)
    x[6] = 0.2
    memory = np.zeros(12)
    memory[0] = 0.1
    u, rate = command(SMCBS(INTEGRAL, position_control=False), paper, x, memory=memory)
    assert u[0] == pytest.approx(0.391, abs=1e-12)
    assert rate[0] == pytest.approx(0.8, abs=1e-15)
    assert rate[1:] == (0.0,) * 11
    # Without integral action the same state gives the plain law (σ plays no part):
    # acc_z = 9.8 − 3.2 + 3.2 − 0.5 · 0.8 − 6 · 0.8 = 4.6, U1 = 1.058 N.
    u, _ = command(SMCBS(position_control=False), paper, x, memory=memory)
    assert u[0] == pytest.approx(1.058, abs=1e-12)


def test_memory_only_with_integral_action(paper: qt.QuadrotorParams) -> None:
    assert SMCBS().bind(paper, "coupled").memory_size == 0
    assert SMCBS(SMCBSGains(integral_xy=0.5)).bind(paper, "coupled").memory_size == 3
    with pytest.raises(ParameterError, match=r"SMCBSGains\.integral_z must be >= 0"):
        SMCBSGains(integral_z=-1.0)


def test_compiled_equals_python_and_batch_equals_single(paper: qt.QuadrotorParams) -> None:
    x0 = np.zeros(12)
    x0[[0, 2, 4, 6, 8]] = (0.3, -0.2, 0.5, 0.5, -0.5)
    assert_compiled_equals_python(SMCBS(INTEGRAL), paper, x0)
    assert_compiled_equals_python(SMCBS(INTEGRAL), paper, x0, variant="paper-literal")
    assert_batch_equals_single(SMCBS(INTEGRAL), paper)
