"""Trajectory tracking: metrics by hand, feed-forward on the helix, every controller on every
tracking scenario, and the scenario file's [path] and [tracking] tables."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from quadtrack import controllers, scenarios, simulate
from quadtrack.cli import main
from quadtrack.engine.result import SimResult
from quadtrack.errors import ParameterError
from quadtrack.metrics import attitude_error, tracking_metrics
from quadtrack.references import Helix, Trajectory
from quadtrack.scenarios import ScenarioError
from quadtrack.scenarios.builtins import BUILTIN, PAPER

TRACKING = tuple(name for name in BUILTIN if name not in PAPER)


def _circle_result(offset: np.ndarray, yaw_offset: float = 0.0) -> SimResult:
    """A 10 s hover run whose state is replaced by a circle plus ``offset(t)`` (n, 3)."""
    helix = Trajectory(Helix(1.0, 2 * math.pi / 5.0, center=(0.0, 0.0, 1.0)))
    run = simulate(controllers.make("pd"), duration=10.0, dt=0.01, reference=helix)
    state = np.zeros_like(run.state)
    ref = run.reference
    state[:, [8, 10, 6]] = ref[:, [4, 5, 3], 0] + offset
    state[:, [0, 2, 4]] = ref[:, [0, 1, 2], 0]
    state[:, 4] += yaw_offset
    return dataclasses.replace(run, state=state)


def test_tracking_metrics_of_a_known_offset() -> None:
    """z off by A sin(ωt) over whole periods after the transient: RMS A/√2, max A, and the
    time within a tolerance (2/π) asin(tol/A); a constant yaw offset is the attitude error."""
    t = np.arange(1001) * 0.01
    amplitude, omega = 0.2, 2 * math.pi  # 1 s period: 7 whole periods after 3 s
    offset = np.zeros((t.size, 3))
    offset[:, 2] = amplitude * np.sin(omega * t)
    m = tracking_metrics(_circle_result(offset, yaw_offset=0.05), 3.0, 0.1)
    assert m["rms_position_error_m"] == pytest.approx(amplitude / math.sqrt(2), rel=2e-3)
    assert m["rms_axis_error_m"]["z"] == pytest.approx(m["rms_position_error_m"], rel=1e-12)
    assert m["rms_axis_error_m"]["x"] < 1e-12 and m["rms_axis_error_m"]["y"] < 1e-12
    assert m["max_position_error_m"] == pytest.approx(amplitude, rel=1e-9)
    expected_within = 2 / math.pi * math.asin(0.1 / amplitude)
    assert m["time_within_tolerance"] == pytest.approx(expected_within, abs=0.01)
    assert m["rms_attitude_error_rad"] == pytest.approx(0.05, rel=1e-9)
    assert m["transient_s"] == 3.0 and m["tolerance_m"] == 0.1


def test_a_constant_offset_and_the_transient_window() -> None:
    offset = np.zeros((1001, 3))
    offset[:, 0] = 0.03
    offset[:300, 1] = 5.0  # a large error before t = 3 s only
    m = tracking_metrics(_circle_result(offset), 3.0, 0.05)
    assert m["rms_position_error_m"] == pytest.approx(0.03, rel=1e-9)
    assert m["max_position_error_m"] == pytest.approx(0.03, rel=1e-9)
    assert m["time_within_tolerance"] == 1.0
    assert tracking_metrics(_circle_result(offset), 0.0, 0.05)["max_position_error_m"] > 5.0


def test_attitude_error_is_the_rotation_angle() -> None:
    state = np.zeros(12)
    state[0], state[2], state[4] = 0.3, -0.2, 1.0
    ref = np.zeros((6, 3))
    ref[2, 0] = 1.0  # same yaw, level

    # Independent: the angle of R_ref^T R from its trace.
    def rot(a: float, b: float, c: float) -> np.ndarray:
        cx, sx, cy, sy, cz, sz = (
            math.cos(a),
            math.sin(a),
            math.cos(b),
            math.sin(b),
            math.cos(c),
            math.sin(c),
        )
        rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
        return rz @ ry @ rx

    relative = rot(0, 0, 1.0).T @ rot(0.3, -0.2, 1.0)
    expected = math.acos((np.trace(relative) - 1) / 2)
    assert float(attitude_error(state, ref)) == pytest.approx(expected, rel=1e-12)
    state[0] = state[2] = 0.0
    state[4] = 1.0 + 1e-7  # small angles keep their precision
    assert float(attitude_error(state, ref)) == pytest.approx(1e-7, rel=1e-6)


def test_tracking_metrics_refuse_bad_settings() -> None:
    run = _circle_result(np.zeros((1001, 3)))
    with pytest.raises(ParameterError, match="transient_s must be in"):
        tracking_metrics(run, 10.0)
    with pytest.raises(ParameterError, match="tolerance_m must be > 0"):
        tracking_metrics(run, 1.0, 0.0)


def test_smc_bs_with_feedforward_tracks_the_helix_within_a_centimetre() -> None:
    helix = scenarios.load("helix")
    on = tracking_metrics(helix.run("smc-bs"), 3.0)
    off_scenario = dataclasses.replace(helix, feedforward=False)
    off = tracking_metrics(off_scenario.run("smc-bs"), 3.0)
    assert on["rms_position_error_m"] <= 0.01
    # Without the nominal attitude rates the attitude lags: measurably (here 40x) worse.
    assert off["rms_position_error_m"] > 5 * on["rms_position_error_m"]


# The controllers that do not complete a tracking scenario, how their run ends, and why; every
# other controller of the scenario's list must complete it.
NOT_COMPLETING = {
    # Its attitude gains ask for more than rotors limited to 200 rad/s give: they sit at 0 or
    # 200 rad/s from t = 0 and the attitude swings up into a tumble, θ → −90° at 1.19 s. With
    # unlimited rotors, or on the rigid body with the same limit, it completes.
    ("figure8-fast", "geometric"): "LEFT_ENVELOPE",
    # The hover LQR is linearised at ψ = 0: facing the velocity on the second leg (ψ = 90° from
    # t = 8 s) its x, y feedback tilts about the wrong axes, and φ reaches 90° at 10.8 s.
    ("waypoints", "lqr"): "LEFT_ENVELOPE",
}


@pytest.mark.parametrize("name", TRACKING)
def test_every_controller_completes_every_tracking_scenario_or_says_why(name: str) -> None:
    s = scenarios.load(name)
    assert s.is_tracking
    for controller in s.controllers:
        r = s.run(controller)
        status = r.statuses()[0].name
        expected = NOT_COMPLETING.get((name, controller), "COMPLETED")
        assert status == expected, f"{controller} on {name}: {r.message()}"
        if status == "COMPLETED":
            # Completing is not enough: a loop can run off kilometres within the runaway bound.
            # The largest RMS error of a completing run is PID's 0.14 m on figure8-fast.
            m = tracking_metrics(r, s.tracking.transient, s.tracking.tolerance)
            assert all(math.isfinite(v) for v in m.values() if isinstance(v, float))
            assert m["rms_position_error_m"] < 2 * s.tracking.tolerance, controller
        else:
            assert math.isfinite(float(r.t_end)) and "after t =" in r.message()
    assert {n for n, _ in NOT_COMPLETING} <= set(TRACKING)


def test_run_json_reports_tracking_per_controller(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "helix", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report) == {f"{c} | nominal" for c in scenarios.load("helix").controllers}
    for entry in report.values():
        assert set(entry["tracking"]) >= {
            "rms_position_error_m", "max_position_error_m", "rms_attitude_error_rad",
            "time_within_tolerance", "transient_s",
        }  # fmt: skip
        assert "metrics" not in entry  # step metrics of a moving reference would mislead


def test_the_paper_scenarios_are_not_tracking() -> None:
    assert not any(scenarios.load(name).is_tracking for name in PAPER)


BASE = 'name = "p"\nduration = 5.0\n'
BAD_PATHS = [
    ('[path]\ntype = "spiral"', "path.type: got 'spiral'; allowed: helix, circle, lemniscate"),
    ('[path]\ntype = "helix"\nangular_rate = 1.0', "path.radius: missing"),
    (
        '[path]\ntype = "circle"\nradius = 1.0\nangular_rate = 1.0\nclimb_rate = 1.0',
        "path.climb_rate: unknown key",
    ),
    (
        '[path]\ntype = "helix"\nradius = 1.0\nangular_rate = 1.0\ncenter = [0, 0]',
        "path.center: expected an array of 3 finite numbers",
    ),
    (
        '[path]\ntype = "waypoints"\npoints = [[0, 0, 0], [1, 0, 0]]',
        "path: give exactly one of times and max_speed",
    ),
    (
        '[path]\ntype = "waypoints"\npoints = [[0, 0, 0], [0, 0, 0]]\nmax_speed = 1.0',
        "path: Waypoints.points[1] repeats points[0]",
    ),
    (
        '[path]\ntype = "waypoints"\npoints = [[0, 0, 0], [1, "a", 0]]\nmax_speed = 1.0',
        "path.points[1]: expected an array of 3 finite numbers",
    ),
    (
        '[path]\ntype = "lemniscate"\nlength = 1.0\nwidth = 1.0\nperiod = 0.0',
        "path.period: must be > 0",
    ),
    (
        '[path]\ntype = "helix"\nradius = 1.0\nangular_rate = 1.0\nyaw = { mode = "north" }',
        "path.yaw.mode: got 'north'; allowed: constant, rate, velocity",
    ),
    (
        '[path]\ntype = "helix"\nradius = 1.0\nangular_rate = 1.0\ntakeoff = { start = [0, 0, 0] }',
        "path.takeoff.duration: missing",
    ),
    (
        '[path]\ntype = "helix"\nradius = 1.0\nangular_rate = 1.0\n[[reference]]\nchannel = "z"',
        "path: a scenario has either [path] or [[reference]] entries, not both",
    ),
    ("[tracking]\ntransient = 5.0", "tracking.transient: must be shorter than the duration"),
    ("[tracking]\ntolerance = -1.0", "tracking.tolerance: must be > 0"),
    ("[tracking]\nwindow = 1.0", "tracking.window: unknown key"),
    ("feedforward = 1", "feedforward: expected true or false"),
]


@pytest.mark.parametrize(("text", "message"), BAD_PATHS)
def test_bad_path_tables_are_refused(text: str, message: str) -> None:
    import tomllib

    from quadtrack.scenarios.schema import parse

    with pytest.raises(ScenarioError) as error:
        parse(tomllib.loads(BASE + text), "p.toml")
    assert message in str(error.value)


def test_feedforward_false_reaches_every_controller_that_has_it() -> None:
    s = dataclasses.replace(scenarios.load("helix"), feedforward=False)
    for name in ("smc-bs", "lqr", "backstepping", "pid"):
        assert s.controller(name).feedforward is False  # type: ignore[attr-defined]
    assert not hasattr(s.controller("pd"), "feedforward")


def test_a_campaign_on_a_path_reports_tracking_per_run(tmp_path: Path) -> None:
    from quadtrack import montecarlo

    helix = dataclasses.replace(scenarios.load("helix"), duration=6.0, controllers=("smc-bs",))
    campaign = montecarlo.run_campaign(helix, tmp_path / "mc", n=12, chunk=6)
    rows = montecarlo.read_rows(tmp_path / "mc").to_pydict()
    summary = campaign.summary["smc-bs | nominal"]
    worst = np.array(rows["tracking_max_position_error_m"], dtype=float)
    rms = np.array(rows["tracking_rms_position_error_m"], dtype=float)
    assert np.all((rms > 0) & (rms <= worst))
    # Success on a path: completed and never further off it than the tolerance.
    expected = np.mean(
        [s == "completed" and w <= 0.05 for s, w in zip(rows["status"], worst, strict=True)]
    )
    assert summary["success_rate"] == expected
    assert "within 0.05 m of the path" in summary["success"]
    assert summary["metrics"]["tracking_max_position_error_m"]["max"] == worst.max()
    assert not summary["systematic"]  # no step metrics on a path
    # Run 0 replayed alone gives the campaign's row (one implementation of the metrics).
    result, row = montecarlo.replay(helix, "smc-bs", 0, seed=helix.seed)
    assert row["tracking_max_position_error_m"] == pytest.approx(worst[0], rel=1e-12)
    alone = tracking_metrics(result, helix.tracking.transient, helix.tracking.tolerance)
    assert alone["max_position_error_m"] == pytest.approx(worst[0], rel=1e-12)


def test_tune_on_a_path_minimises_the_tracking_error(tmp_path: Path) -> None:
    from quadtrack import tuning

    helix = dataclasses.replace(scenarios.load("helix"), duration=8.0)
    found = tuning.tune(helix, "smc-bs", tmp_path / "t", trials=3, seed=1)
    assert found.objective == "tracking"
    defaults = tracking_metrics(helix.run("smc-bs"), 3.0)["rms_position_error_m"]
    assert found.default_value == pytest.approx(defaults, rel=1e-12)  # trial 0: the defaults
    assert found.best_value <= found.default_value
