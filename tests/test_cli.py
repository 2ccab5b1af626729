"""The command line: help, version, the demo job, and errors as one line with exit code 2."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import quadtrack
from quadtrack import scenarios
from quadtrack.cli import main
from quadtrack.controllers import PD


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
    results = quadtrack.load_results(saved)
    assert set(results) == {"smc-bs | nominal", "pid | nominal"}
    fresh = scenarios.load(scenario).run("smc-bs")
    np.testing.assert_array_equal(results["smc-bs | nominal"].state, fresh.state)
    copy = quadtrack.save_results(tmp_path / "copy.npz", results)
    for name, result in quadtrack.load_results(copy).items():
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
    assert main(["plot", str(scenario)]) == 2  # a scenario file, not results: no numpy text
    assert capsys.readouterr().err == (
        f"quadtrack: error: {scenario}: not a quadtrack results file (not an .npz archive; "
        "'quadtrack run --save FILE' writes one)\n"
    )
    np.savez(tmp_path / "other.npz", a=np.zeros(3))
    assert main(["plot", str(tmp_path / "other.npz")]) == 2
    assert "without quadtrack's metadata" in capsys.readouterr().err


SHORT_MC = (
    'name = "short"\nduration = 0.5\nrecord_every = 10\ncontrollers = ["pd"]\n'
    'position_control = false\n[[cases]]\nname = "calm"\n[[cases]]\nname = "gusty"\n'
    "disturbance = { bias = { z = 0.5 } }\n"
)


def test_one_run_label_in_json_mc_run_and_load(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = tmp_path / "short.toml"
    scenario.write_text(SHORT_MC, encoding="utf-8")
    labels = {"pd | calm", "pd | gusty"}
    assert main(["run", str(scenario), "--json", "--save", str(tmp_path / "a.npz")]) == 0
    assert set(json.loads(capsys.readouterr().out)) == labels
    assert set(quadtrack.load_results(tmp_path / "a.npz")) == labels
    replay = ["run", str(scenario), "--mc-run", "2", "--save", str(tmp_path / "b.npz")]
    assert main([*replay, "--json"]) == 0
    assert set(json.loads(capsys.readouterr().out)) == labels
    assert set(quadtrack.load_results(tmp_path / "b.npz")) == labels
    assert main(replay) == 0
    printed = capsys.readouterr().out
    assert all(f"{label}, run 2 (seed 0): completed" in printed for label in labels)


@pytest.mark.parametrize("umask", [0o022, 0o002, 0o077])
def test_output_files_honour_the_umask(
    umask: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scenario = tmp_path / "short.toml"
    scenario.write_text(SHORT_MC, encoding="utf-8")
    previous = os.umask(umask)
    try:
        assert main(["run", str(scenario), "--save", str(tmp_path / "runs.npz")]) == 0
        assert main(["export", str(tmp_path / "runs.npz"), "--csv", str(tmp_path / "csv")]) == 0
    finally:
        os.umask(previous)
    for path in [tmp_path / "runs.npz", *(tmp_path / "csv").iterdir()]:
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask, path


def _no_work(*args: object, **kwargs: object) -> None:
    raise AssertionError("the command started its work before checking its output folder")


NOT_A_DIRECTORY = "Not a directory"
A_FILE = "FILE is a file, not a folder"


@pytest.mark.parametrize(
    ("argv", "work", "argument", "reason"),
    [
        (["demo", "--out", "FILE/out"], "quadtrack.demo.run_demo", "--out FILE/out",
         NOT_A_DIRECTORY),
        (["reproduce", "--out", "FILE/out"], "quadtrack.report.reproduce.reproduce",
         "--out FILE/out", NOT_A_DIRECTORY),
        (["montecarlo", "I", "--out", "FILE"], "quadtrack.montecarlo.run_campaign", "--out FILE",
         A_FILE),
        (["tune", "I", "--controller", "pd", "--out", "FILE/t"], "quadtrack.tuning.tune",
         "--out FILE/t", NOT_A_DIRECTORY),
        (["compare", "--scenarios", "I", "--out", "FILE/c"], "quadtrack.compare.compare",
         "--out FILE/c", NOT_A_DIRECTORY),
        (["run", "I", "--save", "FILE/runs.npz"], "quadtrack.scenarios.Scenario.run",
         "--save FILE/runs.npz", A_FILE),
        (["run", "I", "--mc-run", "0", "--save", "FILE/r.npz"], "quadtrack.montecarlo.replay",
         "--save FILE/r.npz", A_FILE),
        (["plot", "RUNS", "--out", "FILE/p"], "quadtrack.report.figures.plot_responses",
         "--out FILE/p", A_FILE),
        (["export", "RUNS", "--csv", "FILE/csv"], "quadtrack.storage.export_csv",
         "--csv FILE/csv", NOT_A_DIRECTORY),
        (["animate", "RUNS", "--out", "FILE/f.gif"], "quadtrack.report.animation.animate",
         "--out FILE/f.gif", A_FILE),
    ],
)  # fmt: skip
def test_every_command_that_writes_checks_its_output_first(  # type: ignore[no-untyped-def]
    argv: list[str], work: str, argument: str, reason: str, tmp_path: Path, capsys, monkeypatch
) -> None:
    # A regular file where a folder should be: no user, root included, can write below it.
    blocker = tmp_path / "blocker"
    blocker.write_text("a file\n", encoding="utf-8")
    runs = quadtrack.save_results(tmp_path / "runs.npz", {"pd | nominal": quadtrack.simulate(PD())})
    capsys.readouterr()  # the setup's own output (a first compile says so on stderr)
    monkeypatch.setattr(work, _no_work)
    assert main([a.replace("FILE", str(blocker)).replace("RUNS", str(runs)) for a in argv]) == 2
    expected = f"{argument}: cannot write there ({reason})".replace("FILE", str(blocker))
    assert capsys.readouterr().err == f"quadtrack: error: {expected}\n"


def test_a_noisy_scenario_reruns_bit_identically(tmp_path: Path) -> None:
    # Scenario IV has measurement noise and a disturbance: two runs, same seed, same bits.
    for name in ("a", "b"):
        assert main(["run", "IV", "--json", "--save", str(tmp_path / f"{name}.npz")]) == 0
    a, b = quadtrack.load_results(tmp_path / "a.npz"), quadtrack.load_results(tmp_path / "b.npz")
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


def test_run_on_the_rigid_body(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scenario = tmp_path / "short.toml"
    scenario.write_text(
        'name = "short"\nduration = 1.0\nrecord_every = 10\ncontrollers = ["pid"]\n'
        "[initial]\nz = 0.5\nphi = 0.2\n"
    )
    saved = tmp_path / "runs.npz"
    assert (
        main(["run", str(scenario), "--plant", "rigid-body", "--json", "--save", str(saved)]) == 0
    )
    report = json.loads(capsys.readouterr().out)
    assert report["pid | nominal"]["status"].startswith("completed")
    result = quadtrack.load_results(saved)["pid | nominal"]
    assert result.metadata["plant"] == "rigid-body"
    assert result.plant_state is not None and result.plant_state.shape == (101, 18)
    euler = scenarios.load(scenario).run("pid")
    assert euler.plant_state is None
    # The same controller on the two plants: close (small angles), not identical.
    gap = np.abs(result.state - euler.state).max()
    assert 0.0 < gap < 0.05


@pytest.mark.parametrize("extra", [[], ["--mc-run", "5"]])
def test_run_controllers_are_checked_before_any_run(
    extra: list[str], monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def no_work(*args: object, **kwargs: object) -> None:
        raise AssertionError("a run started before the names were checked")

    monkeypatch.setattr(scenarios.Scenario, "run", no_work)
    monkeypatch.setattr("quadtrack.montecarlo.replay", no_work)
    assert main(["run", "helix", *extra, "--controllers", "smc-bs,nosuch"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown controller 'nosuch'; allowed: smc-bs, lqr" in err[0]


def test_run_controllers_runs_only_those_named(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "I", "--controllers", "lqr", "--json"]) == 0
    assert list(json.loads(capsys.readouterr().out)) == ["lqr | nominal"]
