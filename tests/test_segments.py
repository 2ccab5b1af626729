"""Multi-step references are measured step by step, by one function every command shares.

Each check is against numbers derived here from the samples (first-order responses with known
settling times), not against the function under test.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import quadtrack.dynamics
from quadtrack import cli, metrics, scenarios
from quadtrack.references import Reference, Segment, Trajectory

T = np.linspace(0.0, 10.0, 1001)  # 0.01 s samples


def _two_steps(tau1: float, tau2: float) -> tuple[np.ndarray, np.ndarray]:
    """A reference 0 -> 2 at t = 0 and 2 -> 0 at t = 5, and a first-order response to it."""
    ref = np.where(T < 5.0, 2.0, 0.0)
    y = np.where(T < 5.0, 2.0 * (1 - np.exp(-T / tau1)), 0.0)
    late = T >= 5.0
    y_at_5 = 2.0 * (1 - np.exp(-5.0 / tau1))
    y[late] = y_at_5 * np.exp(-(T[late] - 5.0) / tau2)
    return ref, y


def _settling(t: np.ndarray, y: np.ndarray, y0: float, target: float) -> float:
    """First sample after which |y - target| stays below 2 % of the step, by brute force."""
    band = 0.02 * abs(target - y0)
    for k in range(t.size):
        if np.all(np.abs(y[k:] - target) < band):
            return float(t[k] - t[0])
    raise AssertionError("never settles")


def test_each_step_of_a_reference_is_measured_from_its_own_start() -> None:
    ref, y = _two_steps(0.5, 0.3)
    segments = metrics.signal_segments(T, y, ref, 0.0)
    assert [s["from_s"] for s in segments] == [0.0, 5.0]
    assert [s["target"] for s in segments] == [2.0, 0.0]
    first, second = T < 5.0, T >= 5.0
    expect1 = _settling(T[first], y[first], 0.0, 2.0)
    expect2 = _settling(T[second], y[second], float(y[first][-1]), 0.0)
    # 4 time constants (ln 50 = 3.91) to the sample grid: 1.96 s and 1.18 s.
    assert segments[0]["settling_time_s"] == pytest.approx(expect1, abs=1e-12)
    assert segments[1]["settling_time_s"] == pytest.approx(expect2, abs=1e-12)
    assert expect1 == pytest.approx(0.5 * math.log(50), abs=0.01)
    assert expect2 == pytest.approx(0.3 * math.log(50 * (1 - math.exp(-10))), abs=0.01)
    worst = metrics.worst_of(segments)
    assert worst["settling_time_s"] == max(expect1, expect2)
    assert worst["settled"]


def test_a_step_that_does_not_settle_before_the_next_one_is_not_settled() -> None:
    ref, y = _two_steps(2.0, 0.3)  # 4 tau = 7.8 s > the 5 s the first step has
    segments = metrics.signal_segments(T, y, ref, 0.0)
    assert segments[0]["settling_time_s"] is None and not segments[0]["settled"]
    assert segments[1]["settled"]
    worst = metrics.worst_of(segments)
    assert worst["settling_time_s"] is None and not worst["settled"]


def test_a_ramp_is_one_transition_and_a_constant_reference_one_segment() -> None:
    ramp = np.clip(T - 2.0, 0.0, 3.0)  # 0 until 2 s, ramps to 3 by 5 s
    assert metrics.reference_segments(ramp) == [(0, 201), (201, 1001)]
    assert metrics.reference_segments(np.zeros(11)) == [(0, 11)]
    steps = np.repeat([0.0, 1.0, 1.0, -1.0], [3, 2, 2, 4])
    assert metrics.reference_segments(steps) == [(0, 3), (3, 7), (7, 11)]


def test_batch_segments_equal_the_single_run_metrics_run_by_run() -> None:
    rng = np.random.default_rng(3)
    runs = []
    for tau1, tau2 in rng.uniform(0.2, 1.5, size=(5, 2)):
        ref, y = _two_steps(float(tau1), float(tau2))
        runs.append(y)
    y = np.stack(runs)
    got = metrics.batch_segments(T, y, ref, np.zeros(5))
    for k in range(5):
        worst = metrics.worst_of(metrics.signal_segments(T, y[k], ref, 0.0))
        assert got["settled"][k] == worst["settled"]
        if worst["settled"]:
            assert got["settling_time_s"][k] == pytest.approx(worst["settling_time_s"], abs=1e-12)
        assert got["overshoot_pct"][k] == pytest.approx(worst["overshoot_pct"], abs=1e-12)
        error = np.abs(y[k] - ref)
        assert got["iae"][k] == pytest.approx(np.trapezoid(error, T), rel=1e-12)
        assert got["max_abs_error"][k] == error.max()
    assert got["moved"].all()


def test_commanded_signals_follow_the_reference_not_a_run() -> None:
    x0 = np.zeros(12)
    x0[0] = -1.0  # roll starts at -1 rad
    steps = Reference(segments={"z": [Segment(0.0, 2.0), Segment(5.0, 0.0)]})
    assert metrics.commanded_signals(steps, x0) == {"roll", "z"}
    back = Reference(initial={"z": 1.0})  # x0's z = 0: held at 1 m is a step too
    assert metrics.commanded_signals(back, x0) == {"roll", "z"}
    assert metrics.commanded_signals(Reference(), np.zeros(12)) == frozenset()
    assert metrics.commanded_signals(object.__new__(Trajectory), x0) == {"x", "y", "z", "yaw"}


def test_with_a_position_loop_roll_and_pitch_are_measured_until_the_next_position_step() -> None:
    reference = np.zeros((1001, 6, 3))
    reference[:, 4, 0] = np.where(T < 5.0, 2.0, 1.0)  # x: 2 m, then 1 m at t = 5 s
    assert metrics.measured_until(reference, "roll", position_loop=True) == 500
    assert metrics.measured_until(reference, "x", position_loop=True) == 1001
    assert metrics.measured_until(reference, "roll", position_loop=False) == 1001


def test_run_json_measures_scenario_ii_per_step_as_reproduce_does(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from quadtrack.report import reproduce

    assert cli.main(["run", "II", "--json", "--controllers", "smc-bs"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert list(printed) == ["smc-bs | nominal"]  # --controllers without --mc-run
    signals = printed["smc-bs | nominal"]["metrics"]
    scenario = scenarios.load("II")
    result = scenario.run("smc-bs")
    expected = reproduce.segment_metrics(result)
    for name in ("z", "yaw"):
        steps = signals[name]["segments"]
        assert [s["from_s"] for s in steps] == [0.0, 10.0]
        assert steps == expected[name]["segments"]
        i = metrics.SIGNAL_INDEX[name]
        after = result.t >= 10.0
        y0 = float(result.state[np.flatnonzero(after)[0] - 1, i])
        by_hand = _settling(result.t[after], result.state[after, i], y0, 0.0)
        assert steps[1]["settling_time_s"] == pytest.approx(by_hand, abs=1e-12)
        assert signals[name]["settling_time_s"] == max(s["settling_time_s"] for s in steps)
    # x's last step is at t = 10 s: it settles within the 5 s it has, not at 11.6-12.9 s.
    assert [s["from_s"] for s in signals["x"]["segments"]] == [0.0, 5.0, 10.0]
    assert signals["x"]["settling_time_s"] < 5.0


UP_AND_DOWN = """
name = "up-and-down"
title = "z 0 -> 1 m, back to 0 at 2 s"
duration = 4.0
record_every = 10
controllers = ["pd"]
position_control = false
[[reference]]
channel = "z"
segments = [{ start = 0.0, target = 1.0 }, { start = 2.0, target = 0.0 }]
"""


def test_a_campaign_row_measures_each_step_as_a_single_run_does(tmp_path: Path) -> None:
    from quadtrack import montecarlo

    path = tmp_path / "up.toml"
    path.write_text(UP_AND_DOWN, encoding="utf-8")
    scenario = scenarios.load(path)
    for run in (0, 3):
        result, row = montecarlo.replay(scenario, "pd", run)
        x0 = np.array([row[f"x0_{name}"] for name in quadtrack.dynamics.STATE_NAMES])
        single = metrics.regulation_metrics(result, x0)["z"]
        assert [s["from_s"] for s in single["segments"]] == [0.0, 2.0]
        if single["settled"]:
            assert row["z_settling_time_s"] == pytest.approx(single["settling_time_s"], abs=1e-12)
        else:
            assert row["z_settling_time_s"] is None
        assert row["z_overshoot_pct"] == pytest.approx(single["overshoot_pct"], abs=1e-9)
