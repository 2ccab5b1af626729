"""``quadtrack reproduce``: every verdict rule goes either way, and the report follows the rules."""

from __future__ import annotations

import copy
import csv
import dataclasses
import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from quadtrack import scenarios
from quadtrack.cli import main
from quadtrack.disturbances import Disturbance, Sinusoid
from quadtrack.report import reproduce as rp

SIGNALS = ("roll", "pitch", "yaw", "x", "y", "z")


def _regulation(ts: float | None, overshoot: float = 0.0) -> dict[str, dict[str, Any]]:
    return {s: {"settling_time_s": ts, "overshoot_pct": overshoot} for s in SIGNALS}


def test_faster_than_lqr_needs_every_one_of_the_six_signals() -> None:
    smc, lqr = _regulation(2.0), _regulation(3.0)
    assert rp.faster_than_lqr(smc, lqr).holds
    smc["z"]["settling_time_s"] = 3.0  # a tie is not faster
    judged = rp.faster_than_lqr(smc, lqr)
    assert not judged.holds and "5 of 6" in judged.evidence and "z 3 vs 3 s" in judged.evidence
    smc["z"]["settling_time_s"] = None  # never settles: slower than anything
    assert not rp.faster_than_lqr(smc, lqr).holds
    lqr = _regulation(None)
    smc["z"]["settling_time_s"] = 9.0
    assert rp.faster_than_lqr(smc, lqr).holds


def test_zero_overshoot_is_judged_at_the_papers_printed_precision() -> None:
    smc = _regulation(2.0, overshoot=0.049)  # prints as 0.0 %
    assert rp.zero_overshoot(smc).holds
    smc["pitch"]["overshoot_pct"] = 0.05  # prints as 0.1 %
    judged = rp.zero_overshoot(smc)
    assert not judged.holds and "(pitch)" in judged.evidence


def test_zero_overshoot_within_table2_also_needs_every_settling_time() -> None:
    smc = _regulation(2.9)
    assert rp.zero_overshoot(smc, table2_settling=True).holds
    smc["y"]["settling_time_s"] = 3.01  # Table 2: y settles in 3.0 s
    judged = rp.zero_overshoot(smc, table2_settling=True)
    assert not judged.holds and "y 3.01 > 3.0 s" in judged.evidence
    assert rp.zero_overshoot(smc).holds


def _tracking(rms: float) -> dict[str, Any]:
    return {s: {"tracking": {"rms": rms}} for s in ("x", "y", "z")}


def test_tracks_better_compares_the_sum_of_the_rms_errors() -> None:
    assert rp.tracks_better(_tracking(0.5), _tracking(0.6)).holds
    assert not rp.tracks_better(_tracking(0.6), _tracking(0.5)).holds
    assert not rp.tracks_better(_tracking(0.5), _tracking(0.5)).holds


def test_half_time_of_pid_needs_the_ratio_and_zero_overshoot() -> None:
    smc = {"settling_time_s": 1.0, "overshoot_pct": 0.0}
    pid = {"settling_time_s": 2.0, "overshoot_pct": 5.0}
    assert rp.half_time_of_pid(smc, pid).holds
    assert not rp.half_time_of_pid({**smc, "settling_time_s": 1.01}, pid).holds
    assert not rp.half_time_of_pid({**smc, "overshoot_pct": 0.05}, pid).holds
    assert not rp.half_time_of_pid({**smc, "settling_time_s": None}, pid).holds
    assert rp.half_time_of_pid(smc, {**pid, "settling_time_s": None}).holds


def test_disturbance_rule_uses_each_signals_own_band_and_unit() -> None:
    effect = {
        "roll": {"after_s": 0.5, "max_difference": 0.009, "band": 0.0105, "unit": "rad"},
        "z": {"after_s": 1.2, "max_difference": 0.035, "band": 0.04, "unit": "m"},
    }
    judged = rp.disturbance_invisible(effect)
    assert judged.holds and "0.035 m against 0.04 m" in judged.evidence
    # 0.035 is visible against a 0.0105 rad band, though not against z's 0.04 m.
    louder = copy.deepcopy(effect)
    louder["roll"]["max_difference"] = 0.035
    judged = rp.disturbance_invisible(louder)
    assert not judged.holds and "visible (not below the band): roll." in judged.evidence
    unsettled = copy.deepcopy(effect)
    unsettled["z"]["max_difference"] = None
    assert not rp.disturbance_invisible(unsettled).holds


def test_disturbance_effect_is_measured_after_the_undisturbed_transient() -> None:
    four = scenarios.load("IV")
    clean = four.run("smc-bs", four.cases[0])
    shifted = dataclasses.replace(clean, state=clean.state.copy())
    late = clean.t >= 5.0
    shifted.state[late, 6] += 0.03  # z: 0.03 m, inside 2 % of the 2 m step
    shifted.state[:, 0] += np.where(clean.t < 0.1, 0.2, 0.0)  # roll: only in the transient
    effect = rp.disturbance_effect(clean, shifted, four.initial_state)
    assert set(effect) == {"roll", "pitch", "yaw", "z"}
    assert effect["z"]["band"] == pytest.approx(0.04) and effect["z"]["unit"] == "m"
    assert effect["z"]["max_difference"] == pytest.approx(0.03)
    assert effect["roll"]["band"] == pytest.approx(0.02 * 0.524)
    assert effect["roll"]["max_difference"] == 0.0
    assert rp.disturbance_invisible(effect).holds
    shifted.state[late, 6] += 0.02
    assert not rp.disturbance_invisible(
        rp.disturbance_effect(clean, shifted, four.initial_state)
    ).holds


@pytest.mark.parametrize(
    ("default", "tuned", "expected", "way"),
    [
        (True, True, "reproduced", "holds with the default and"),
        (False, False, "refuted", "fails with the default and"),
        (True, False, "depends on tuning", "holds with the default gains, fails with the tuned"),
        (False, True, "depends on tuning", "fails with the default gains, holds with the tuned"),
    ],
)
def test_verdict_combines_the_two_gain_sets(
    default: bool, tuned: bool, expected: str, way: str
) -> None:
    v, how = rp.verdict(rp.Judgement(default, ""), rp.Judgement(tuned, ""))
    assert v == expected and v in rp.VERDICTS and how.startswith(way)


def test_the_impossibility_check_can_fail() -> None:
    one = scenarios.load("I")
    target = np.zeros(12)
    assert rp.blocked_positions(one.initial_state, target, "coupled") == ["y"]
    assert rp.blocked_positions(one.initial_state, target, "paper-literal") == []
    mirrored = one.initial_state.copy()
    mirrored[10] = -1.0  # y starts on the side u_y >= 0 moves it towards: nothing blocks it
    assert rp.blocked_positions(mirrored, target, "coupled") == []
    moving = one.initial_state.copy()
    moving[11] = -0.5  # already moving towards the target: the sign argument does not hold
    assert rp.blocked_positions(moving, target, "coupled") == []
    crossing = one.initial_state.copy()
    crossing[0] = 0.5  # roll starts on the other side: u_y's terms no longer share a sign
    assert rp.blocked_positions(crossing, target, "coupled") == []
    assert "impossible" in rp._proof(["y"], one.initial_state)
    assert "not ruled out" in rp._proof([], mirrored)


def test_scenario_iv_noise_and_disturbance_are_read_from_the_scenario() -> None:
    four = scenarios.load("IV")
    _, disturbed = rp._iv_cases(four)
    text = rp.noise_and_disturbance(disturbed)
    assert "φ 0.0079 rad²" in text and "ψ 0.00899 rad²" in text and "1 ms (1000 Hz)" in text
    assert "1 sin(2 t) m/s² on the z acceleration" in text
    other = dataclasses.replace(
        disturbed, disturbance=Disturbance(sinusoids=(Sinusoid("z", 3.0, 5.0),))
    )
    assert "3 sin(5 t) m/s²" in rp.noise_and_disturbance(other)


def test_numbers_print_to_three_significant_figures_and_tiny_ones_as_a_bound() -> None:
    assert rp._fmt(7.169e-42) == "< 1e-06" and rp._fmt(7.6e-08) == "< 1e-06"
    assert rp._fmt(2.1634) == "2.16" and rp._fmt(0.0) == "0" and rp._fmt(None) == "not settled"
    assert rp._signed(-3.7366) == "-3.74" and rp._signed(7e-42) == "+< 1e-06"


def test_events_are_timed_and_commands_recomputed_from_the_recording() -> None:
    one = scenarios.load("I")
    result = one.run("lqr")
    command = rp.commands(one, "lqr", result, "coupled")
    np.testing.assert_array_equal(command[:, :4], result.inputs)  # the engine's own commands
    masks = rp.event_masks(one, "lqr", result, "coupled", command, None)
    rows = {r["event"]: r for r in rp.event_rows(result, masks)}
    assert command[0, 0] < 0.0 and rows["negative_thrust_demanded"]["first_s"] == 0.0
    assert rows["rotor_limit"]["first_s"] == 0.0 and 0.0 < rows["rotor_limit"]["duration_s"] < 1.0
    sentence = rp.event_sentence("lqr", list(rows.values()), 2.4)
    assert sentence.startswith("LQR: rotor saturation for") and "before its last" in sentence
    assert "after its last" in rp.event_sentence("lqr", list(rows.values()), 0.01)
    assert (
        rp.event_sentence("lqr", [], 2.4) == "LQR meets no limit: its response is its law's alone."
    )
    smc = one.run("smc-bs")
    smc_command = rp.commands(one, "smc-bs", smc, "coupled")
    attitude = rp.commanded_attitude(one, "smc-bs", smc_command, smc, "coupled")
    assert attitude is not None and attitude["clamped"][0]
    assert np.abs(attitude["phi"]).max() <= np.radians(60.0) + 1e-12
    assert rp.commanded_attitude(one, "lqr", command, result, "coupled") is None


def test_tuned_gains_are_shipped_for_every_paper_controller() -> None:
    shipped = rp.tuned_gains()
    assert set(shipped["gains"]) == set(rp.PAPER_CONTROLLERS)
    for name in rp.PAPER_CONTROLLERS:
        assert shipped["objective"][name]["tuned"] <= shipped["objective"][name]["default"]
        rp.with_gains(scenarios.load("I"), {name: shipped["gains"][name]}).controller(name)


@pytest.mark.slow
def test_reproduce_writes_the_report_and_follows_its_rules(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["reproduce", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert str((tmp_path / "report.html").resolve()) in out
    for stem in ("fig2_coupled", "fig2_literal", "fig2_coupled_tuned", "fig3_positions",
                 "fig4_angles", "fig5_altitude", "fig6_angles", "fig7_altitude", "sliding_IV",
                 "inputs_IV"):  # fmt: skip
        assert (tmp_path / f"{stem}.png").stat().st_size > 10_000
    results = json.loads((tmp_path / "results.json").read_text())
    sets = results["gain_sets"]
    # Each verdict is what the rules give on the metrics written beside it.
    judged = {
        "Scenario II": lambda g: rp.tracks_better(g["II"]["smc-bs"], g["II"]["backstepping"]),
        "Scenario III": lambda g: rp.half_time_of_pid(
            g["III"]["smc-bs"]["z"], g["III"]["pid"]["z"]
        ),
    }
    for claim in results["claims"]:
        assert claim["verdict"] in rp.VERDICTS
        if claim["where"] in judged:
            rule = judged[claim["where"]]
            d, t = (rule(sets[k]["scenarios"]) for k in rp.GAIN_SETS)
            assert (claim["verdict"], claim["how"]) == rp.verdict(d, t)
            assert claim["default"] == d.evidence and claim["tuned"] == t.evidence
    four = results["gain_sets"]["default"]["scenario_IV_disturbance_effect"]
    assert {e["unit"] for e in four.values()} == {"rad", "m"}
    with (tmp_path / "table2_coupled.csv").open() as fh:
        assert len(list(csv.DictReader(fh))) == 6 * 2 * 3
    md = (tmp_path / "report.md").read_text()
    assert "paper → ours (ours − paper)" in md
    assert not re.search(r"\d\.\d{3,}e|\de-(0[7-9]|[1-9]\d)", md)  # 3 figures; tiny as "< 1e-06"
    assert "rotor saturation" in md and "from t = 0 s" in md
    # Model mismatch: a row per (scenario, controller), each verdict the rule's on its rows.
    mismatch = results["model_mismatch"]
    assert list(mismatch["scenarios"]) == list(rp.MISMATCH_SCENARIOS)
    assert "## Model mismatch" in md and mismatch["overall"]["verdict"] in md
    for name, sc in mismatch["scenarios"].items():
        assert [r["controller"] for r in sc["rows"]] == list(rp.MISMATCH_CONTROLLERS)
        scenario, setting = scenarios.load(name), sc["setting"]
        delay = setting["delay"] * setting["control_period"]
        if sc["kind"] == "tracking":  # delay × RMS path speed, here on a 100 times finer grid
            fine = np.linspace(scenario.tracking.transient, scenario.duration, 100_001)
            speed = np.linalg.norm(scenario.reference.position(fine)[:, 1], axis=1)
            floor = delay * np.sqrt(np.mean(speed**2))
        else:  # delay + motor lag, at least the recording interval
            floor = max(delay + setting["tau_m"], scenario.dt * scenario.record_every)
        assert sc["floor"]["value"] == pytest.approx(floor, rel=2e-3)
        for row in sc["rows"]:
            run = row["rigid_body"]
            assert run["completed"] == (run["metrics"] is not None)
            assert run["completed"] or row["rigid_fails"] or not row["ranked"]
        _check_mismatch_verdict(sc)
        assert f"**Verdict, Scenario {name}.** {sc['verdict']}" in md
    _check_overall_mismatch_verdict(mismatch)
    # Its MPC part: the MPC and the LQR at the MPC's rate, ranked with each other only.
    mpc = mismatch["mpc"]
    assert list(mpc["scenarios"]) == list(rp.MISMATCH_SCENARIOS)
    assert "## Model mismatch — model predictive control" in md
    for name, sc in mpc["scenarios"].items():
        assert [r["controller"] for r in sc["rows"]] == ["mpc", "lqr"]
        assert sc["setting"]["control_period"] == pytest.approx(0.02)
        _check_mismatch_verdict(sc)
        assert f"**Verdict, MPC part, Scenario {name}.** {sc['verdict']}" in md
    _check_overall_mismatch_verdict(mpc)
    assert f"**Verdict, MPC part.** {mpc['overall']['verdict']}" in md
    reused = results["model_mismatch"]["scenarios"]["I"]["rows"][0]["euler"]
    assert reused["metrics"]["signals"] == sets["default"]["scenarios"]["I"]["smc-bs"]
    html = (tmp_path / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 10
    assert "<h2>Model mismatch</h2>" in html
    assert not list(tmp_path.glob(".*.tmp"))


def test_mismatch_control_period_is_the_smallest_multiple_of_dt_from_one_ms() -> None:
    exact = rp.mismatch_setting(1e-3)
    assert (exact.control_period, exact.delay, exact.adjusted) == (1e-3, 2, False)
    assert exact.delay_s == pytest.approx(2e-3) and exact.tau_m == 0.02
    assert "adjusted" not in rp.short_setting_text(exact) and "asked for" not in (
        rp.short_setting_text(exact)
    )
    odd = rp.mismatch_setting(3e-4)  # 1 ms is not a multiple of 0.3 ms: 4 steps, 1.2 ms
    assert odd.control_period == pytest.approx(1.2e-3) and odd.delay == 2 and odd.adjusted
    assert "1.2 ms" in rp.short_setting_text(odd) and "asked for" in rp.short_setting_text(odd)
    coarse = rp.mismatch_setting(2e-3)  # one step of 2 ms; 2 ms of delay is one period
    assert (coarse.control_period, coarse.delay, coarse.adjusted) == (2e-3, 1, True)


def _run(metric: float | None, status: str = "completed") -> dict[str, Any]:
    completed = status == "completed"
    return {
        "status": status,
        "completed": completed,
        "metrics": {"m": metric} if completed else None,
    }


def test_relative_increase_is_unbounded_for_a_failed_run_and_unranked_without_a_baseline() -> None:
    assert rp.relative_increase(_run(2.0), _run(3.0), "m") == pytest.approx(0.5)
    assert rp.relative_increase(_run(2.0), _run(1.0), "m") == pytest.approx(-0.5)
    assert rp.relative_increase(_run(2.0), _run(None, "left_envelope"), "m") == np.inf
    assert rp.relative_increase(_run(2.0), _run(None), "m") == np.inf  # never settles
    assert rp.relative_increase(_run(None, "diverged"), _run(3.0), "m") is None
    assert rp.relative_increase(_run(None), _run(3.0), "m") is None


def _changes_from_rows(sc: dict[str, Any]) -> dict[str, float | None]:
    """Each controller's change of the main metric, rigid body − Euler, from the raw metrics:
    ``None`` without an Euler value, ``inf`` where the rigid-body run fails or never settles."""
    key, out = sc["main_metric"], {}
    for row in sc["rows"]:
        e, r = row["euler"]["metrics"], row["rigid_body"]["metrics"]
        base = None if e is None else e.get(key)
        value = None if r is None else r.get(key)
        out[row["controller"]] = (
            None if base is None else np.inf if value is None else float(value) - float(base)
        )
    return out


def _expected_verdict(
    changes: dict[str, float | None], floor: float, flown: dict[str, float]
) -> tuple[list[str], list[str]]:
    """(degrades most, degrades least) by the rule the report states, worked out here.

    Changes within ``floor`` of each other are equal. A failed run is worse than any change,
    the first to end worst of all; the least degraded are then the completed runs within the
    floor of the smallest change. Otherwise no one is named unless the largest and smallest
    changes are more than the floor apart; then the most degraded are within the floor of the
    largest and more than it above the smallest, the least degraded the other way round.
    """
    done = {c: v for c, v in changes.items() if v is not None and np.isfinite(v)}
    failed = [c for c, v in changes.items() if v is not None and not np.isfinite(v)]
    low = min(done.values(), default=np.inf)
    if failed:
        first = min(flown[c] for c in failed)
        return [c for c in failed if flown[c] == first], [
            c for c, v in done.items() if v - low <= floor
        ]
    high = max(done.values(), default=-np.inf)
    if high - low <= floor:
        return [], []
    worst = [c for c, v in done.items() if high - v <= floor and v - low > floor]
    least = [c for c, v in done.items() if v - low <= floor and high - v > floor]
    return worst, least


def _check_mismatch_verdict(sc: dict[str, Any]) -> None:
    """A scenario's stored verdict names whom :func:`_expected_verdict` names, and says why."""
    flown = {r["controller"]: r["rigid_body"]["t_end_s"] for r in sc["rows"]}
    floor = sc["floor"]["value"]
    changes = _changes_from_rows(sc)
    worst, least = _expected_verdict(changes, floor, flown)
    assert (sc["degrades_most"], sc["degrades_least"]) == (worst, least)
    text = sc["verdict"]
    assert f"floor of {rp._fmt(floor)} {sc['floor']['unit']}" in text
    assert sc["floor"]["basis"] in text
    if worst:
        named = text.split("degrades most): ", 1)[1].split("; degrades least", 1)[0]
        assert all(rp.LABELS[c] in named for c in worst)
    elif all(change is None for change in changes.values()):
        assert text.startswith("No controller can be ranked")
    else:
        assert text.startswith("No controller differs")


def _check_overall_mismatch_verdict(mismatch: dict[str, Any]) -> None:
    """The overall verdict names whom the rule it states names, counted here from the rows:
    most failures, then most scenarios naming it degrading most less those naming it least."""
    count: dict[str, list[int]] = {}
    for sc in mismatch["scenarios"].values():
        flown = {r["controller"]: r["rigid_body"]["t_end_s"] for r in sc["rows"]}
        changes = _changes_from_rows(sc)
        worst, least = _expected_verdict(changes, sc["floor"]["value"], flown)
        for c, v in changes.items():
            if v is not None:
                tally = count.setdefault(c, [0, 0])
                tally[0] += int(np.isinf(v))
                tally[1] += int(c in worst) - int(c in least)
    top, bottom = max(count.values()), min(count.values())
    expected = (
        ([], [])
        if top == bottom
        else (
            [c for c, k in count.items() if k == top],
            [c for c, k in count.items() if k == bottom],
        )
    )
    overall = mismatch["overall"]
    assert (overall["degrades_most"], overall["degrades_least"]) == expected


def test_mismatch_floor_is_the_delay_times_the_path_speed_or_the_added_dead_time() -> None:
    setting = rp.mismatch_setting(1e-3)
    helix = rp.verdict_floor(scenarios.load("helix"), setting)
    # The helix's speed is constant: 1 m × 0.5 rad/s round the circle, 0.1 m/s up.
    assert helix.value == pytest.approx(2e-3 * np.hypot(0.5, 0.1), rel=1e-12)
    assert helix.unit == "m" and "0.51 m/s" in helix.basis
    steps = rp.verdict_floor(scenarios.load("I"), setting)  # 2 ms delay + 20 ms motor lag
    assert (steps.value, steps.unit) == (pytest.approx(0.022), "s")
    sparse = dataclasses.replace(scenarios.load("I"), record_every=50)  # samples 50 ms apart
    assert rp.verdict_floor(sparse, setting).value == pytest.approx(0.05)


def test_mismatch_verdict_names_a_difference_beyond_the_floor_and_no_one_within_it() -> None:
    floor = rp.Floor(0.001, "m", "a stated reason")
    # Waypoint-like changes: SMC-BS degrades 5 mm more than the others.
    changes: dict[str, float | None] = {"smc-bs": 0.0058, "lqr": 0.0009, "pid": 0.0007}
    ranked = rp.scenario_ranking(changes, "RMS error [m]", floor)
    assert ranked.worst == ["smc-bs"] and ranked.least == ["lqr", "pid"]
    assert "Degrades most" in ranked.text and "): SMC-BS (+0.0058 m)" in ranked.text
    assert "degrades least: LQR (+0.0009 m) and PID (+0.0007 m)" in ranked.text
    assert "floor of 0.001 m apart (a stated reason)" in ranked.text
    changes["smc-bs"] = 0.0017  # exactly one floor above PID: equal
    ranked = rp.scenario_ranking(changes, "RMS error [m]", floor)
    assert (ranked.worst, ranked.least) == ([], [])
    assert ranked.text.startswith("No controller differs")
    assert "from PID (+0.0007 m) to SMC-BS (+0.0017 m)" in ranked.text
    changes["smc-bs"] = 0.00171  # just beyond it; LQR is within the floor of both ends
    ranked = rp.scenario_ranking(changes, "RMS error [m]", floor)
    assert ranked.worst == ["smc-bs"] and ranked.least == ["pid"]
    changes["pid"] = -0.004  # an improvement beyond the floor is the least degradation
    ranked = rp.scenario_ranking(changes, "RMS error [m]", floor)
    assert ranked.worst == ["smc-bs", "lqr"] and ranked.least == ["pid"]
    changes["pid"] = None  # no Euler value: not ranked, and said so
    ranked = rp.scenario_ranking(changes, "RMS error [m]", floor)
    assert "pid" not in ranked.worst + ranked.least and "not ranked" in ranked.text


def test_mismatch_verdict_counts_a_failed_run_as_worse_than_any_change() -> None:
    floor = rp.Floor(0.02, "s", "why")
    failing: dict[str, float | None] = {"lqr": np.inf, "pid": np.inf, "smc-bs": 9.0}
    assert rp.scenario_ranking(failing, "m", floor, {"lqr": 3.0, "pid": 1.0}).worst == ["pid"]
    ranked = rp.scenario_ranking(failing, "m", floor, {"lqr": 0.5, "pid": 1.0})
    assert ranked.worst == ["lqr"] and ranked.least == ["smc-bs"]
    assert "failing too: PID" in ranked.text and "ends first, after 0.5 s" in ranked.text
    everyone = rp.scenario_ranking({"lqr": np.inf, "pid": np.inf}, "m", floor)
    assert everyone.worst == ["lqr", "pid"] and everyone.least == []


def test_overall_mismatch_verdict_counts_failures_then_the_scenario_verdicts() -> None:
    floor = rp.Floor(0.1, "m", "why")

    def scenario(changes: dict[str, float | None]) -> tuple[dict[str, float | None], rp.Ranking]:
        return changes, rp.scenario_ranking(changes, "m", floor, {c: 1.0 for c in changes})

    table = {
        "a": scenario({"lqr": 0.2, "pid": 3.0, "smc-bs": np.inf}),
        "b": scenario({"lqr": 0.4, "pid": 1.0, "smc-bs": 0.1}),
    }
    ranked = rp.overall_ranking(table)
    assert ranked.worst == ["smc-bs"] and ranked.least == ["lqr"]
    assert "SMC-BS (fails in 1 of 2 ranked scenarios" in ranked.text
    table["a"] = scenario({"lqr": 0.2, "pid": 3.0, "smc-bs": 0.0})  # PID worst in both
    ranked = rp.overall_ranking(table)
    assert ranked.worst == ["pid"] and ranked.least == ["smc-bs"]
    assert "PID (fails in 0 of 2 ranked scenarios; named degrading most in 2, least in 0)" in (
        ranked.text
    )
    even = {"a": scenario({"lqr": 0.2, "pid": 0.25}), "b": scenario({"lqr": 0.3, "pid": 0.3})}
    ranked = rp.overall_ranking(even)
    assert (ranked.worst, ranked.least) == ([], []) and "no controller differs" in ranked.text


def test_helix_mismatch_names_no_controller_when_the_delay_alone_explains_every_change() -> None:
    helix = scenarios.load("helix")
    names = rp.MISMATCH_CONTROLLERS
    euler = {("helix", c): helix.run(c) for c in names}
    rigid = {
        ("helix", c): rp.run_mismatched(helix, c, rp.mismatch_setting(helix.dt)) for c in names
    }
    sc = rp.model_mismatch({"helix": helix}, {"helix": names}, euler, rigid)["scenarios"]["helix"]
    rows = {r["controller"]: r for r in sc["rows"]}
    floor = 2e-3 * np.hypot(0.5, 0.1)  # delay × path speed: 1.02 mm
    for c in ("smc-bs", "lqr", "backstepping"):
        # On the rigid body these three end where the stale measurement puts them, from
        # Euler-plant errors 10-30 times smaller: relative increases of +1000 to +2800 %.
        assert rows[c]["rigid_body"]["metrics"]["rms_position_error_m"] == pytest.approx(
            floor, rel=0.01
        )
        assert rp.row_score(rows[c]) > 9.0
    _check_mismatch_verdict(sc)
    assert (sc["degrades_most"], sc["degrades_least"]) == ([], [])
    assert sc["verdict"].startswith("No controller differs") and "0.00102 m" in sc["verdict"]


def test_model_mismatch_section_has_a_row_per_scenario_and_controller() -> None:
    chosen = {
        "I": dataclasses.replace(scenarios.load("I"), duration=3.0),
        "helix": dataclasses.replace(scenarios.load("helix"), duration=5.0),
    }
    names = ("lqr", "pid")
    controllers = {n: names for n in chosen}
    euler = {(n, c): s.run(c) for n, s in chosen.items() for c in names}
    rigid = {
        (n, c): rp.run_mismatched(s, c, rp.mismatch_setting(s.dt))
        for n, s in chosen.items()
        for c in names
    }
    section = rp.model_mismatch(chosen, controllers, euler, rigid)
    json.dumps(section, allow_nan=False)  # results.json refuses NaN and infinity
    blocks = rp._mismatch_blocks(section, [("I", "lqr")])
    md = "\n".join(text for _, text in blocks)
    assert "tau_m = 20 ms" in md and "every 1 ms" in md and "2 periods (2 ms)" in md
    assert "Scenario I with LQR" in md
    tables = [text for kind, text in blocks if kind == "table"]
    assert len(tables) == len(chosen)
    for (name, sc), table in zip(section["scenarios"].items(), tables, strict=True):
        assert [r["controller"] for r in sc["rows"]] == list(names)
        assert {ln.split("|")[1].strip() for ln in table.splitlines()[2:]} == {"LQR", "PID"}
        for row in sc["rows"]:
            run = row["rigid_body"]
            assert run["status"] in {"completed", "diverged", "left_envelope", "unstable"}
            if run["completed"]:
                values = [v for v in run["metrics"].values() if isinstance(v, float)]
                assert values and all(np.isfinite(values))
            else:  # a failed run is reported by its status, never as a NaN metric
                assert run["metrics"] is None and row["rigid_fails"]
                assert run["summary"].split(" at t")[0] in md
        _check_mismatch_verdict(sc)
        assert f"**Verdict, Scenario {name}.** {sc['verdict']}" in md
    _check_overall_mismatch_verdict(section)
    assert section["overall"]["verdict"] in md
