"""quadtrack export: a saved run's time series as CSV, one file per run, SI units in the header."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import quadtrack as qt
from conftest import open_loop_law
from quadtrack import scenarios
from quadtrack.cli import main
from quadtrack.controllers import PD
from quadtrack.dynamics import unmix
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
    "dz [m/s],x [m],dx [m/s],y [m],dy [m/s],U1_model [N],U2_model [N],U3_model [N],"
    "U4_model [N m],U1_rotors [N],U2_rotors [N],U3_rotors [N],U4_rotors [N m],Omega1 [rad/s],"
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
        vehicle = run.vehicle()
        assert vehicle is not None
        np.testing.assert_array_equal(table[:, 17:21], unmix(run.rotor_speeds, vehicle))
        # Where every rotor turns, the rotor speeds give back what the model integrated.
        turning = np.all(run.rotor_speeds > 0.0, axis=1)
        assert turning.sum() > len(turning) // 2
        np.testing.assert_allclose(
            table[turning, 17:21], run.inputs[turning], rtol=1e-9, atol=1e-12
        )
        np.testing.assert_array_equal(table[:, 21:25], run.rotor_speeds)
        np.testing.assert_array_equal(table[:, 25:], run.reference[:, :, 0])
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
    assert header[13:19] == [
        "U1_model [N]", "U2_model [N]", "U3_model [N]", "U4_model [N m]", "u_x [-]", "u_y [-]",
    ]  # fmt: skip


def test_rotor_columns_show_what_rotors_cannot_realise(
    tmp_path: Path, params: qt.QuadrotorParams
) -> None:
    # A roll input far beyond what the thrust allows: rotor 2's square goes negative, the
    # unlimited model applies the command as given, and the rotors' columns show the gap.
    gains = np.array([params.m * params.g, 40.0, 0.0, 0.0])
    run = qt.simulate(open_loop_law, gains=gains, params=params, duration=0.5, record_every=10)
    (written,) = export_csv({"open loop": run}, tmp_path)
    header = written.read_text(encoding="utf-8").splitlines()[0].split(",")
    table = np.loadtxt(written, delimiter=",", skiprows=1)
    model = table[:, header.index("U2_model [N]")]
    rotors = table[:, header.index("U2_rotors [N]")]
    np.testing.assert_array_equal(model, run.inputs[:, 1])
    w = run.rotor_speeds**2
    np.testing.assert_allclose(rotors, params.b * (w[:, 3] - w[:, 1]), rtol=1e-12)
    assert np.max(np.abs(model - rotors)) > 1.0  # the gap is in the file, not hidden
    assert np.min(run.rotor_speeds) == 0.0


def test_runs_without_a_recorded_vehicle_have_no_rotor_columns(tmp_path: Path) -> None:
    run = qt.simulate(PD(), duration=0.01)
    run.metadata.pop("params")
    (written,) = export_csv({"pd": run}, tmp_path)
    header = written.read_text(encoding="utf-8").splitlines()[0]
    assert "U1_model [N]" in header and "_rotors" not in header


def test_names_that_clash_as_files_stay_apart(tmp_path: Path) -> None:
    run = qt.simulate(PD(), duration=0.01)
    written = export_csv({"pd | a": run, "pd  a": run, "pd/a": run}, tmp_path)
    assert [p.name for p in written] == ["pd_a.csv", "pd_a_2.csv", "pd_a_3.csv"]
