"""The model-mismatch section's MPC part: the MPC and the LQR at the MPC's rate, on both plants."""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

import pytest

from quadtrack import scenarios
from quadtrack.cli import main
from quadtrack.engine.result import Status
from quadtrack.report import mismatch_mpc as mm
from quadtrack.report import reproduce as rp
from quadtrack.report.mismatch import MOTOR_LAG_S, NOT_FLOWN, mismatch_rows
from test_reproduce import _check_mismatch_verdict, _check_overall_mismatch_verdict

pytest.importorskip("osqp")


def test_the_setting_is_the_laws_mismatch_at_the_mpcs_own_period() -> None:
    helix = scenarios.load("helix")
    setting = mm.mpc_setting(helix)
    laws = rp.mismatch_setting(helix.dt)
    assert (setting.plant, setting.tau_m, setting.asked_delay) == (
        laws.plant,
        laws.tau_m,
        laws.asked_delay,
    )
    # 50 Hz: 20 steps of 1 ms; 2 ms of delay rounds to no period, and one is the least.
    assert setting.control_period == pytest.approx(0.02) and setting.delay == 1
    assert setting.adjusted and setting.asked_period == pytest.approx(0.02)
    text = rp.short_setting_text(setting)
    assert "every 20 ms" in text and "1 period (20 ms)" in text and "the 20 ms and 2 ms" in text
    odd = dataclasses.replace(helix, dt=3e-4)  # 20 ms is 66.7 steps of 0.3 ms
    with pytest.raises(ValueError, match=r"not a whole multiple of dt = 0\.3 ms"):
        mm.mpc_setting(odd)


def test_the_part_flies_the_mpc_and_the_lqr_in_one_setting_and_ranks_them() -> None:
    chosen = {
        "I": dataclasses.replace(scenarios.load("I"), duration=3.0),
        "helix": dataclasses.replace(scenarios.load("helix"), duration=5.0),
    }
    done = mm.start(None, chosen)
    assert set(done) == {(n, c) for n in chosen for c in mm.MPC_CONTROLLERS}
    for euler, rigid in done.values():
        assert rigid is not None  # both complete on the nominal plant here
        for run, plant, delay in ((euler, "euler", 0), (rigid, "rigid-body", 1)):
            assert run.metadata["plant"] == plant
            assert run.metadata["control_period"] == pytest.approx(0.02)
            assert run.metadata["measurement_delay"] == delay
        vehicle = rigid.vehicle()
        assert vehicle is not None and vehicle.tau_m == pytest.approx(MOTOR_LAG_S)
    numbers = mm.section(done, chosen)
    json.dumps(numbers, allow_nan=False)
    for name, sc in numbers["scenarios"].items():
        assert [r["controller"] for r in sc["rows"]] == list(mm.MPC_CONTROLLERS)
        mpc, lqr = sc["rows"]
        calls = round(chosen[name].duration * 50) + 1
        for plant in ("euler", "rigid_body"):
            assert mpc[plant]["compute"]["calls"] == calls
            assert mpc[plant]["compute"]["period_s"] == pytest.approx(0.02)
            assert lqr[plant]["compute"] is None  # compiled: no call of its own to time
        assert sc["setting"]["delay"] == 1
        _check_mismatch_verdict(sc)
    _check_overall_mismatch_verdict(numbers)
    blocks = mm.blocks(numbers)
    md = "\n".join(text for _, text in blocks)
    assert "Model mismatch — model predictive control" in md
    assert "sampled every 20 ms on the current measurement" in md  # the Euler runs' setting
    assert numbers["overall"]["verdict"] in md
    assert sum(kind == "table" for kind, _ in blocks) == len(chosen)
    assert " of 20 ms" in md and "compiled in the loop" in md


def test_a_pair_that_fails_on_the_nominal_plant_is_not_flown_on_the_rigid_body() -> None:
    # The waypoints turn the yaw to face the velocity, half a turn from the hover the LQR is
    # linearised about: sampled at 50 Hz it leaves the envelope after 11.6 s.
    waypoints = dataclasses.replace(scenarios.load("waypoints"), duration=13.0)
    euler, rigid = mm.run_both(waypoints, "lqr")
    assert euler.statuses()[0] is Status.LEFT_ENVELOPE and rigid is None
    numbers = mm.model_mismatch(
        {"waypoints": waypoints},
        {"waypoints": ("lqr",)},
        {("waypoints", "lqr"): euler},
        {("waypoints", "lqr"): rigid},
        setting_for=mm.mpc_setting,
        euler_sampled=True,
    )
    sc = numbers["scenarios"]["waypoints"]
    row = sc["rows"][0]
    assert row["rigid_body"]["status"] == "not_flown" and not row["ranked"]
    table = mismatch_rows(sc)[0]
    assert table["rigid body: RMS position error (m)"] == "not flown"
    assert table["Euler: RMS position error (m)"] == "left the envelope"
    assert table["rigid-body run"] == NOT_FLOWN
    assert sc["verdict"].startswith("No controller can be ranked")


def test_without_osqp_the_part_says_what_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "osqp", None)  # find_spec then finds no osqp
    assert mm.missing() == mm.MISSING_SOLVER
    assert mm.start(None) == {}
    numbers = mm.section({})
    assert numbers == {"skipped": f"not run: {mm.MISSING_SOLVER}"}
    md = "\n".join(text for _, text in mm.blocks(numbers))
    assert "pip install 'quadtrack[mpc]'" in md


def test_with_nmpc_the_part_flies_the_nonlinear_mpc_as_well() -> None:
    pytest.importorskip("casadi")
    chosen = {"helix": dataclasses.replace(scenarios.load("helix"), duration=4.0)}
    numbers = mm.section(mm.start(None, chosen, mm.WITH_NMPC), chosen, mm.WITH_NMPC)
    rows = numbers["scenarios"]["helix"]["rows"]
    assert [r["controller"] for r in rows] == ["mpc", "nmpc", "lqr"]
    assert rows[1]["rigid_body"]["compute"]["calls"] == 201
    md = "\n".join(text for _, text in mm.blocks(numbers))
    assert "so MPC and NMPC are not ranked with the laws" in md


def test_reproduce_nmpc_without_casadi_is_refused_before_any_run(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "casadi", None)
    assert main(["reproduce", "--nmpc", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "--nmpc: nmpc needs CasADi: pip install 'quadtrack[nmpc]'" in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out" / "results.json").exists()
