"""quadtrack export: a saved run's time series as CSV, one file per run, SI units in the header."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import quadtrack as qt
from quadtrack import scenarios
from quadtrack.cli import main
from quadtrack.controllers import PD
from quadtrack.storage import export_csv

SCENARIO = """\
name = "two cases"
duration = 0.3
record_every = 10
controllers = ["smc-bs", "pid"]
[[reference]]
channel = "z"
segments = [{ start = 0.0, target = 1.0, duration = 0.2, shape = "ramp" }]
[[cases]]
name = "calm"
[[cases]]
name = "gusty"
disturbance = { sinusoids = [{ channel = "x", amplitude = 0.5, omega = 3.0 }] }
"""

HEADER = (
    "t [s],phi [rad],dphi [rad/s],theta [rad],dtheta [rad/s],psi [rad],dpsi [rad/s],z [m],"
    "dz [m/s],x [m],dx [m/s],y [m],dy [m/s],U1 [N],U2 [N],U3 [N],U4 [N m],Omega1 [rad/s],"
    "Omega2 [rad/s],Omega3 [rad/s],Omega4 [rad/s],phi_ref [rad],theta_ref [rad],psi_ref [rad],"
    "z_ref [m],x_ref [m],y_ref [m]"
)


def test_export_writes_one_csv_per_case_with_units(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "two.toml"
    path.write_text(SCENARIO, encoding="utf-8")
    assert main(["run", str(path), "--save", str(tmp_path / "runs.npz")]) == 0
    out = tmp_path / "csv"
    assert main(["export", str(tmp_path / "runs.npz"), "--csv", str(out)]) == 0
    printed = capsys.readouterr().out.split()
    names = ["smc-bs_calm.csv", "pid_calm.csv", "smc-bs_gusty.csv", "pid_gusty.csv"]
    assert printed[-4:] == [str((out / n).resolve()) for n in names]
    assert sorted(p.name for p in out.iterdir()) == sorted(names)  # no temporaries left
    saved = qt.load_results(tmp_path / "runs.npz")
    for name, label in zip(names, saved, strict=True):
        text = (out / name).read_text(encoding="utf-8")
        assert text.splitlines()[0] == HEADER
        table = np.loadtxt(out / name, delimiter=",", skiprows=1)
        run = saved[label]
        # Full precision: the values read back are the saved values, bit for bit.
        np.testing.assert_array_equal(table[:, 0], run.t)
        np.testing.assert_array_equal(table[:, 1:13], run.state)
        np.testing.assert_array_equal(table[:, 13:17], run.inputs)
        np.testing.assert_array_equal(table[:, 17:21], run.rotor_speeds)
        np.testing.assert_array_equal(table[:, 21:], run.reference[:, :, 0])
    fresh = scenarios.load(path).run("pid", scenarios.load(path).cases[1])
    gusty = np.loadtxt(out / "pid_gusty.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(gusty[:, 1:13], fresh.state)


def test_a_batch_gets_one_file_per_run_and_literal_inputs_their_columns(tmp_path: Path) -> None:
    x0 = np.zeros((3, 12))
    x0[:, 0] = [0.1, 0.2, 0.3]
    batch = qt.simulate(PD(), initial_state=x0, duration=0.05)
    literal = qt.simulate(PD(), duration=0.05, variant="paper-literal")
    written = export_csv({"pd | tilted": batch, "pd | literal": literal}, tmp_path)
    assert [p.name for p in written] == [
        "pd_tilted.run0.csv", "pd_tilted.run1.csv", "pd_tilted.run2.csv", "pd_literal.csv",
    ]  # fmt: skip
    for k in range(3):
        table = np.loadtxt(written[k], delimiter=",", skiprows=1)
        np.testing.assert_array_equal(table[:, 1:13], batch.state[k])
    header = written[3].read_text(encoding="utf-8").splitlines()[0].split(",")
    assert header[13:19] == ["U1 [N]", "U2 [N]", "U3 [N]", "U4 [N m]", "u_x [-]", "u_y [-]"]


def test_names_that_clash_as_files_stay_apart(tmp_path: Path) -> None:
    run = qt.simulate(PD(), duration=0.01)
    written = export_csv({"pd | a": run, "pd  a": run, "pd/a": run}, tmp_path)
    assert [p.name for p in written] == ["pd_a.csv", "pd_a_2.csv", "pd_a_3.csv"]
