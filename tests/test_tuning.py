"""Gain tuning: the search beats the defaults, and a killed study resumes without loss."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import optuna
import pytest

from quadtrack import controllers, scenarios, tuning
from quadtrack.controllers import LQRGains
from quadtrack.errors import ConfigurationError


def test_tpe_finds_smc_bs_gains_better_than_the_defaults_on_scenario_i(tmp_path: Path) -> None:
    found = tuning.tune(scenarios.load("I"), "smc-bs", tmp_path, trials=30, seed=0)
    assert found.trials == 30
    assert found.best_value < found.default_value
    assert found.first_better_trial is not None and found.first_better_trial < 30
    snippet = (tmp_path / "best_gains.toml").read_text()
    assert snippet.startswith("[gains.smc-bs]") and (tmp_path / "history.png").is_file()


def test_objective_is_the_worst_signal_an_unsettled_one_counting_the_whole_duration() -> None:
    # Cut to 1 s, LQR has settled z only: the worst signal is an unsettled one, 1 s.
    scenario = dataclasses.replace(scenarios.load("I"), duration=1.0)
    result = scenario.run("lqr")
    value, metrics = tuning.objective_value(result, scenario, "lqr", "settling", ())
    unsettled = [s for s, m in metrics.items() if m["settling_time_s"] is None]
    settled = [m["settling_time_s"] for m in metrics.values() if m["settling_time_s"] is not None]
    assert unsettled and settled, "the cut must leave both settled and unsettled signals"
    assert value == scenario.duration
    assert set(metrics) == {"roll", "pitch", "yaw", "x", "y", "z"}
    # At full length every signal settles: the objective is the slowest one, plus 0.1 s per
    # percent of the largest overshoot for settling+overshoot (the leaderboard's reduction).
    full = scenarios.load("I")
    result = full.run("lqr")
    value, metrics = tuning.objective_value(result, full, "lqr", "settling+overshoot", ())
    slowest = max(m["settling_time_s"] for m in metrics.values())
    largest = max(m["overshoot_pct"] for m in metrics.values())
    assert value == pytest.approx(slowest + 0.1 * largest, rel=1e-12)
    assert slowest < full.duration and largest > 0.0


def test_lqr_is_tuned_by_its_diagonal_weights_on_a_log_scale(tmp_path: Path) -> None:
    scenario = scenarios.load("I")
    space = tuning.search_space(scenario, "lqr")
    defaults = LQRGains()
    assert set(space) == {f"q[{i}]" for i in range(12)} | {f"r[{i}]" for i in range(4)}
    for i, weight in enumerate(defaults.q):
        assert space[f"q[{i}]"] == pytest.approx((weight / 16.0, weight * 16.0))
    values = tuning.trial_values(defaults, space)
    values["q[8]"] = 7.0
    rebuilt = tuning.gains_from_trial(scenario, "lqr", values)
    assert rebuilt["q"] == (*defaults.q[:8], 7.0, *defaults.q[9:]) and rebuilt["r"] == defaults.r
    literal = dataclasses.replace(scenario, variant="paper-literal")
    assert "r_literal[1]" in tuning.search_space(literal, "lqr")
    found = tuning.tune(scenario, "lqr", tmp_path, trials=4, seed=0)
    assert found.best_value <= found.default_value
    snippet = tomllib.loads((tmp_path / "best_gains.toml").read_text())["gains"]["lqr"]
    assert controllers.make("lqr", snippet).gains == LQRGains(**found.best_gains)


def test_bad_tuning_arguments_are_refused(tmp_path: Path) -> None:
    scenario = scenarios.load("I")
    with pytest.raises(ConfigurationError, match="unknown objective 'fast'"):
        tuning.tune(scenario, "smc-bs", tmp_path, objective="fast")
    with pytest.raises(ConfigurationError, match="unknown controller 'mpd'"):
        tuning.tune(scenario, "mpd", tmp_path)


SHORT = """
name = "short"
duration = 1.0
record_every = 10
controllers = ["pd"]
position_control = false
[ground]
enabled = false  # it starts below z = 0
[initial]
phi = 0.3
z = -0.5
"""


@pytest.mark.slow
def test_sigkill_midway_then_rerun_keeps_every_finished_trial(tmp_path: Path) -> None:
    path = tmp_path / "short.toml"
    path.write_text(SHORT, encoding="utf-8")
    # The study's loops compiled here first, without a deadline: on a cold cache, with other
    # test workers compiling beside it, the child's first trial can wait minutes for them, and
    # this test is about the kill, not the compile.
    tuning.tune(scenarios.load(path), "pd", tmp_path / "warm", trials=2, seed=0)
    out = tmp_path / "study"
    args = [sys.executable, "-m", "quadtrack.cli", "tune", str(path), "--controller", "pd",
            "--trials", "100", "--out", str(out), "--json"]  # fmt: skip
    log = tmp_path / "stderr.txt"
    with log.open("w") as stderr:
        proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=stderr)
    url = f"sqlite:///{out / 'study.db'}"
    complete = optuna.trial.TrialState.COMPLETE

    def finished() -> list[optuna.trial.FrozenTrial]:
        try:
            study = optuna.load_study(study_name=None, storage=url)
        except Exception:  # not created yet
            return []
        return study.get_trials(states=(complete,))

    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(finished()) < 20 and proc.poll() is None:
        time.sleep(0.2)
    proc.kill()  # SIGKILL; nothing if it has already exited
    proc.wait()
    before = {t.number: (t.params, t.value) for t in finished()}
    assert 20 <= len(before) < 100, f"the kill must land midway; the child said:\n{log.read_text()}"
    done = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    after = {t.number: (t.params, t.value) for t in finished()}
    assert len(after) >= 100
    assert all(after[n] == v for n, v in before.items())
