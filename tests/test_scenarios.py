"""Scenario files: the built-ins load and run, bad files are refused with one-line messages."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from quadtrack import scenarios
from quadtrack.cli import main
from quadtrack.scenarios import ScenarioError
from quadtrack.scenarios.builtins import PAPER


@pytest.mark.parametrize("name", PAPER)
def test_builtin_scenarios_load_and_run(name: str) -> None:
    s = scenarios.load(name)
    for case in s.cases:
        for controller in s.controllers:
            r = s.run(controller, case)
            assert r.statuses()[0].name == "COMPLETED", (name, controller, r.message())
            assert np.all(np.isfinite(r.state))


def test_scenario_I_is_the_papers() -> None:
    s = scenarios.load("I")
    np.testing.assert_array_equal(s.initial_state[[0, 2, 4, 6, 8, 10]], [-1, -1, -1, 1, 1, 1])
    assert s.params.m == 0.23 and s.controllers == ("smc-bs", "lqr")
    ref = scenarios.load("II").reference.evaluate([0.0, 5.0, 10.0])[:, :, 0]
    np.testing.assert_array_equal(ref[:, [4, 5, 3, 2]], [[2, 2, 2, 2], [1, 1, 2, 2], [2, 2, 0, 0]])


BAD = [
    ("durration = 1.0", "unknown key (did you mean 'duration'?); allowed: cases"),
    ("duration = -1.0", "duration: must be > 0"),
    ('duration = "ten"', "duration: expected a number, got str"),
    ("duration = nan", "duration: expected a finite number"),
    ("dt = 0.0", "dt: must be > 0"),
    ('integrator = "rk45"', "allowed: euler, rk2, rk4"),
    ('variant = "exact"', "allowed: coupled, paper-literal"),
    ('controllers = ["mpd"]', "unknown controller 'mpd'"),
    ("[vehicle]\nmass = 1.0", "vehicle.mass: unknown key; allowed: Ix, Iy"),
    ("[vehicle]\npreset = \"paper\"\nm = -1.0", "bad.toml: vehicle.m: must be > 0, got -1.0"),
    ('[vehicle]\npreset = "crazyflie"', "allowed: crazyflie-2.1, hummingbird, os4, paper"),
    ("[initial]\nroll = 1.0", "initial.roll: unknown key"),
    ("[gains.smc-bs]\nk13 = 1.0", "gains.smc-bs.k13: unknown key"),
    ("[gains.smc-bs]\nk2 = -3.0", "bad.toml: gains.smc-bs.k2: must be > 0, got -3.0"),
    ("[gains.lqr]\nq = 5", "bad.toml: gains.lqr.q: must be a list of 12 numbers, got int 5"),
    ("[options]\nsmc-bs = 3", "bad.toml: options.smc-bs: expected a table of option = value"),
    (
        '[[cases]]\nname = "c"\nnoise = { sample_period = 0.0015, variance = {} }',
        "bad.toml: cases[0].noise.sample_period: must be a whole multiple of dt = 0.001 s",
    ),
    ('[[reference]]\nchannel = "yaw"', "allowed: phi, theta, psi, z, x, y"),
    (
        '[[reference]]\nchannel = "z"\nsegments = [{ start = 2.0, target = 1.0, duration = 3.0, '
        'shape = "ramp" }, { start = 3.0, target = 0.0 }]',
        "before the previous transition ends",
    ),
    ("[noise]\nsample_period = 0.001\nvariance = { phi = -1.0 }", "must be >= 0"),
    ("duration = 1e9", "more than 5e7"),
]  # fmt: skip


@pytest.mark.parametrize(("line", "message"), BAD)
def test_bad_files_are_refused_naming_the_key(tmp_path: Path, line: str, message: str) -> None:
    base = (
        'name = "t"\nduration = 1.0\n'
        if not line.startswith(("duration", "durration"))
        else 'name = "t"\n'
    )
    if line.startswith("durration"):
        base += "duration = 1.0\n"
    path = tmp_path / "bad.toml"
    # Top-level keys must come before tables in TOML.
    top = (
        [ln for ln in line.splitlines() if not ln.startswith("[")]
        if not line.startswith("[")
        else []
    )
    path.write_text(base + ("\n".join(top) if top else line) + "\n")
    with pytest.raises(ScenarioError, match=re.escape(message)):
        scenarios.load(path)
    done = subprocess.run([sys.executable, "-m", "quadtrack.cli", "run", str(path)],
                          capture_output=True, text=True, check=False)  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
    assert str(path) in done.stderr


def test_toml_syntax_error(tmp_path: Path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text("name = \n")
    with pytest.raises(ScenarioError, match="TOML syntax error"):
        scenarios.load(path)


def test_list_show_and_run(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["list"]) == 0
    listing = capsys.readouterr().out
    assert all(name in listing for name in scenarios.BUILTIN)
    assert main(["show", "III"]) == 0
    text = capsys.readouterr().out
    copy = tmp_path / "mine.toml"
    copy.write_text(text.replace("duration = 10.0", "duration = 3.0"))
    assert main(["run", str(copy), "--json"]) == 0
    assert '"smc-bs | nominal"' in capsys.readouterr().out
    for command in ("show", "run"):  # one message for a name that is no built-in and no file
        assert main([command, "V"]) == 2
        assert capsys.readouterr().err == (
            "quadtrack: error: unknown built-in scenario 'V'; allowed: I, II, III, IV, helix, "
            "figure8, figure8-fast, waypoints\n"
        )


def test_a_file_without_suffix_is_still_a_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    Path("hover").write_text('name = "hover"\nduration = 0.1\n', encoding="utf-8")
    assert scenarios.load("hover").name == "hover"


def test_run_label_is_controller_and_case() -> None:
    assert scenarios.run_label("smc-bs", "nominal") == "smc-bs | nominal"


def test_options_reach_the_controller() -> None:
    text = 'name = "t"\nduration = 0.1\n[options.smc-bs]\nlaw = "paper"\nposition_control = false\n'
    controller = scenarios.parse(tomllib.loads(text), "t").controller("smc-bs")
    assert controller.law == "paper" and controller.position_control is False  # type: ignore[attr-defined]
