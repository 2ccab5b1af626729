"""Gain tuning: the search beats the defaults, and a killed study resumes without loss."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest

from quadtrack import scenarios, tuning
from quadtrack.errors import ConfigurationError


def test_tpe_finds_smc_bs_gains_better_than_the_defaults_on_scenario_i(tmp_path: Path) -> None:
    found = tuning.tune(scenarios.load("I"), "smc-bs", tmp_path, trials=30, seed=0)
    assert found.trials == 30
    assert found.best_value < found.default_value
    assert found.first_better_trial is not None and found.first_better_trial < 30
    snippet = (tmp_path / "best_gains.toml").read_text()
    assert snippet.startswith("[gains.smc-bs]") and (tmp_path / "history.png").is_file()


def test_objective_counts_an_unsettled_signal_as_the_whole_duration() -> None:
    scenario = scenarios.load("I")
    result = scenario.run("smc-bs")
    value, metrics = tuning.objective_value(result, scenario, "settling", ())
    assert value == pytest.approx(sum(m["settling_time_s"] for m in metrics.values()))
    assert set(metrics) == {"roll", "pitch", "yaw", "x", "y", "z"}


def test_bad_tuning_arguments_are_refused(tmp_path: Path) -> None:
    scenario = scenarios.load("I")
    with pytest.raises(ConfigurationError, match="unknown objective 'fast'"):
        tuning.tune(scenario, "smc-bs", tmp_path, objective="fast")
    with pytest.raises(ConfigurationError, match="unknown controller 'mpc'"):
        tuning.tune(scenario, "mpc", tmp_path)


SHORT = """
name = "short"
duration = 1.0
record_every = 10
controllers = ["pd"]
position_control = false
[initial]
phi = 0.3
z = -0.5
"""


@pytest.mark.slow
def test_sigkill_midway_then_rerun_keeps_every_finished_trial(tmp_path: Path) -> None:
    path = tmp_path / "short.toml"
    path.write_text(SHORT, encoding="utf-8")
    out = tmp_path / "study"
    args = [sys.executable, "-m", "quadtrack.cli", "tune", str(path), "--controller", "pd",
            "--trials", "300", "--out", str(out), "--json"]  # fmt: skip
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"sqlite:///{out / 'study.db'}"
    complete = optuna.trial.TrialState.COMPLETE

    def finished() -> list[optuna.trial.FrozenTrial]:
        try:
            study = optuna.load_study(study_name=None, storage=url)
        except Exception:  # not created yet
            return []
        return study.get_trials(states=(complete,))

    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(finished()) < 20:
        time.sleep(0.2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    before = {t.number: (t.params, t.value) for t in finished()}
    assert 20 <= len(before) < 300, "the kill must land midway"
    done = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    after = {t.number: (t.params, t.value) for t in finished()}
    assert len(after) >= 300
    assert all(after[n] == v for n, v in before.items())
