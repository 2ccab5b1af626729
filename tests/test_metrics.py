"""Metrics against python-control's step_info and closed forms."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from quadtrack.errors import ParameterError
from quadtrack.metrics import chattering_index, control_effort, integral_errors, step_info


@pytest.mark.parametrize(
    "system",
    [control.tf([1], [1, 0.8, 1]), control.tf([2], [1, 3, 2]), control.tf([1, 1], [1, 2, 5]),
     control.tf([-1, 1], [1, 2, 1])],  # overshooting, overdamped, zero, non-minimum phase
)  # fmt: skip
def test_agrees_with_python_control(system: control.TransferFunction) -> None:
    t = np.linspace(0, 40, 8001)
    r = control.step_response(system, t)
    ref = control.step_info(r.outputs, r.time)
    ours = step_info(r.time, r.outputs)
    assert ours.settling_time_s == pytest.approx(ref["SettlingTime"])
    assert ours.rise_time_s == pytest.approx(ref["RiseTime"])
    assert ours.overshoot_pct == pytest.approx(ref["Overshoot"])
    assert ours.undershoot_pct == pytest.approx(ref["Undershoot"])
    assert ours.peak == pytest.approx(ref["Peak"]) and ours.peak_time_s == pytest.approx(
        ref["PeakTime"]
    )


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.5, 0.7])
def test_second_order_overshoot_closed_form(zeta: float) -> None:
    wn = 2.0
    t = np.linspace(0, 60, 60001)
    wd = wn * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) * (
        np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t)
    )
    info = step_info(t, y, y_final=1.0)
    assert info.overshoot_pct == pytest.approx(
        100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), rel=1e-6
    )
    assert info.peak_time_s == pytest.approx(math.pi / wd, abs=2e-3)


def test_regulation_to_zero_uses_the_initial_deviation() -> None:
    t = np.linspace(0, 10, 10001)
    y = -np.exp(-t) * (1 + t)  # from -1 to 0, critically damped: no overshoot
    info = step_info(t, y, y_final=0.0)
    assert info.overshoot_pct == 0.0 and info.settled
    # |y| < 0.02 from t = 5.83 s: (1 + t) e^-t = 0.02.
    assert info.settling_time_s == pytest.approx(5.834, abs=2e-3)
    crossing = -np.exp(-t) * np.cos(2 * t)  # from -1 to 0 crossing zero: overshoot on the far side
    info = step_info(t, crossing, y_final=0.0)
    assert info.overshoot_pct == pytest.approx(
        100 * np.max(-crossing[t < 3] * -1).clip(0), rel=1e-3
    )


def test_never_settled_and_bad_input() -> None:
    t = np.linspace(0, 1, 101)
    info = step_info(t, np.sin(20 * t) * 0.5 + t, y_initial=0.0, y_final=1.0)
    assert info.settled is False and info.settling_time_s is None
    with pytest.raises(ParameterError, match="must be finite"):
        step_info(t, np.full(101, np.nan), y_final=1.0)
    with pytest.raises(ParameterError, match="too small for step metrics"):
        step_info(t, np.zeros(101), y_final=0.0)
    # A subnormal change (found by the property tests): no metrics, rather than an overflow.
    with pytest.raises(ParameterError, match="too small for step metrics"):
        step_info(t, np.zeros(101), y_initial=-2.2250738585072014e-308, y_final=0.0)


def test_integral_metrics_closed_forms() -> None:
    t = np.linspace(0, 2, 20001)
    e = np.ones_like(t) * 0.5
    m = integral_errors(t, e)
    assert m["iae"] == pytest.approx(1.0) and m["ise"] == pytest.approx(0.5)
    assert (
        m["itae"] == pytest.approx(1.0) and m["rms"] == pytest.approx(0.5) and m["max_abs"] == 0.5
    )
    u = np.column_stack([np.sin(2 * np.pi * t), np.ones_like(t)])
    assert control_effort(t, u) == pytest.approx([1.0, 2.0], rel=1e-6)
    # Total variation of sin over two periods is 8; per second: 4.
    assert chattering_index(t, u) == pytest.approx([4.0, 0.0], rel=1e-6)
