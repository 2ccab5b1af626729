"""The command line: help, version, the demo job, and errors as one line with exit code 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import quadtrack
from quadtrack import scenarios
from quadtrack.cli import main


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.strip() == f"quadtrack {quadtrack.__version__}"


def test_help_lists_the_commands(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "demo" in capsys.readouterr().out


def test_no_command_prints_help_and_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    assert "usage: quadtrack" in capsys.readouterr().out


def test_demo_writes_its_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert str(tmp_path.resolve()) in out
    for name in ("demo_responses.png", "demo_responses.svg", "demo_inputs.png", "demo.json"):
        assert (tmp_path / name).stat().st_size > 0
    summary = json.loads((tmp_path / "demo.json").read_text())
    assert summary["pd"]["status"] == "completed"
    assert summary["pd"]["final_state"]["z"] == pytest.approx(1.0, abs=1e-3)
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave no temporaries


def test_console_script_is_installed() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "quadtrack.cli", "--version"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0 and "quadtrack" in done.stdout


def test_run_save_load_and_plot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scenario = tmp_path / "short.toml"
    scenario.write_text(
        'name = "short"\nduration = 1.0\nrecord_every = 10\ncontrollers = ["smc-bs", "pid"]\n'
        '[[reference]]\nchannel = "z"\nsegments = [{ start = 0.0, target = 1.0 }]\n'
    )
    saved = tmp_path / "runs.npz"
    assert main(["run", str(scenario), "--save", str(saved)]) == 0
    results = quadtrack.load(saved)
    assert set(results) == {"smc-bs", "pid"}
    fresh = scenarios.load(scenario).run("smc-bs")
    np.testing.assert_array_equal(results["smc-bs"].state, fresh.state)
    copy = quadtrack.save(tmp_path / "copy.npz", results)
    for name, result in quadtrack.load(copy).items():
        np.testing.assert_array_equal(result.state, results[name].state)
        assert (
            result.metadata == results[name].metadata
            and result.message() == results[name].message()
        )
    capsys.readouterr()
    assert main(["plot", str(saved)]) == 0
    assert (tmp_path / "runs_responses.png").stat().st_size > 10_000
    assert main(["plot", str(tmp_path / "missing.npz")]) == 2
    assert "no such results file" in capsys.readouterr().err


def test_a_noisy_scenario_reruns_bit_identically(tmp_path: Path) -> None:
    # Scenario IV has measurement noise and a disturbance: two runs, same seed, same bits.
    for name in ("a", "b"):
        assert main(["run", "IV", "--json", "--save", str(tmp_path / f"{name}.npz")]) == 0
    a, b = quadtrack.load(tmp_path / "a.npz"), quadtrack.load(tmp_path / "b.npz")
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key].state, b[key].state)


def test_debug_shows_the_traceback_of_a_user_error() -> None:
    with pytest.raises(quadtrack.errors.QuadtrackError, match="no such scenario file"):
        main(["--debug", "run", "missing.toml"])


def test_an_internal_error_exits_1_with_a_hint(monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    def broken(name: str) -> None:
        raise RuntimeError("boom")

    monkeypatch.setattr(scenarios, "load", broken)
    assert main(["run", "I"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err and "please report it" in err
