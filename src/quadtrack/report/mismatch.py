"""The report's model-mismatch section: each controller again on the rigid body, with motor
lag and a delayed, sampled measurement; the runs, their metrics, the verdict's floor, the
section's numbers and its tables."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Collection, Mapping
from concurrent.futures import Executor
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from quadtrack import scenarios
from quadtrack.engine.result import SimResult, Status
from quadtrack.metrics import (
    chattering_index,
    regulation_metrics,
    tracking_metrics,
)
from quadtrack.references import Trajectory
from quadtrack.report.events import EVENT_WORDS, _last_settling
from quadtrack.report.formatting import _fmt, _label, _list, _markdown_table, _ms, _signed
from quadtrack.report.mismatch_ranking import (
    Floor,
    Ranking,
    _names,
    overall_ranking,
    relative_increase,
    row_change,
    row_score,
    scenario_ranking,
)
from quadtrack.report.paper_runs import PAPER_CONTROLLERS
from quadtrack.scenarios import Scenario

MISMATCH_SCENARIOS = ("I", "helix", "figure8", "figure8-fast", "waypoints")


MISMATCH_CONTROLLERS = PAPER_CONTROLLERS


MISMATCH_PLANT = "rigid-body"


MOTOR_LAG_S = 0.02  # tau_m of the mismatched vehicle [s]


DELAY_S = 0.002  # measurement delay asked for [s]


CONTROL_PERIOD_S = 0.001  # control period asked for [s]; the delay needs sampled control


# Per kind of scenario: the main metric (ranked by the verdict) and a second one, each as
# (key, words, unit).
MISMATCH_METRICS = {
    "regulation": (
        ("settled_by_s", "last settling time", "s"),
        ("largest_overshoot_pct", "largest overshoot", "%"),
    ),
    "tracking": (
        ("rms_position_error_m", "RMS position error", "m"),
        ("max_position_error_m", "max position error", "m"),
    ),
}


STATUS_WORDS = {
    Status.COMPLETED: "completed",
    Status.DIVERGED: "diverged",
    Status.LEFT_ENVELOPE: "left the envelope",
    Status.UNSTABLE: "unstable",
    Status.CRASHED: "crashed into the ground",
    Status.CONTROLLER_NAN: "controller returned NaN",
}


@dataclass(frozen=True)
class MismatchSetting:
    """What the mismatched runs change: plant, motor lag, control period and delay."""

    dt: float  # the scenario's integration step [s]
    plant: str = MISMATCH_PLANT
    tau_m: float = MOTOR_LAG_S  # motor time constant [s]
    control_period: float = CONTROL_PERIOD_S  # [s], a whole multiple of dt
    delay: int = 2  # measurement delay [control periods]
    adjusted: bool = False  # control period or delay differ from the ones asked for
    asked_period: float = CONTROL_PERIOD_S  # the control period asked for [s]
    asked_delay: float = DELAY_S  # the measurement delay asked for [s]

    @property
    def delay_s(self) -> float:
        """The measurement delay [s]."""
        return self.delay * self.control_period


def mismatch_setting(
    dt: float,
    control_period: float = CONTROL_PERIOD_S,
    delay_s: float = DELAY_S,
    tau_m: float = MOTOR_LAG_S,
) -> MismatchSetting:
    """The mismatch for a scenario integrated with step ``dt`` [s].

    The control period is the smallest whole multiple of ``dt`` at or above ``control_period``;
    the delay the whole number of those periods nearest ``delay_s`` (at least one).
    """
    steps = max(1, math.ceil(control_period / dt - 1e-9))
    period = steps * dt
    delay = max(1, round(delay_s / period))
    adjusted = not (math.isclose(period, control_period) and math.isclose(delay * period, delay_s))
    return MismatchSetting(
        dt, MISMATCH_PLANT, tau_m, period, delay, adjusted, control_period, delay_s
    )


def setting_text(
    scenario: Scenario, setting: MismatchSetting, euler_period: float | None = None
) -> str:
    """What the rigid-body runs of ``scenario`` change, in words, from the values used;
    ``euler_period``: the Euler runs' control period [s] where it is not the scenario's own."""
    period = scenario.control_period if euler_period is None else euler_period
    euler = (
        "continuous control (the law at every integrator stage)"
        if period is None
        else f"the law sampled every {_ms(period)} on the current measurement"
    )
    text = (
        f"plant {setting.plant!r} with tau_m = {_ms(setting.tau_m)} instead of the Euler plant "
        f"with instant rotors; the law sampled every {_ms(setting.control_period)} (held in "
        f"between) on the measurement {setting.delay} control period"
        f"{'s' if setting.delay != 1 else ''} ({_ms(setting.delay_s)}) old, instead of {euler}"
    )
    if setting.adjusted:
        text += (
            f" (asked for: {_ms(setting.asked_period)} and {_ms(setting.asked_delay)}; with "
            f"dt = {_ms(setting.dt)} the control period is the smallest multiple of dt at or "
            f"above {_ms(setting.asked_period)}, the delay the nearest whole number of periods, "
            "at least one)"
        )
    return text


def short_setting_text(setting: MismatchSetting) -> str:
    """The mismatch in a few words, for a table's caption."""
    text = (
        f"{setting.plant}, tau_m = {_ms(setting.tau_m)}, law sampled every "
        f"{_ms(setting.control_period)}, measurement delay {setting.delay} period"
        f"{'s' if setting.delay != 1 else ''} ({_ms(setting.delay_s)})"
    )
    if setting.adjusted:
        text += (
            f" — not the {_ms(setting.asked_period)} and {_ms(setting.asked_delay)} asked for: "
            f"the control period is the smallest multiple of dt = {_ms(setting.dt)} at or above "
            f"{_ms(setting.asked_period)}, the delay the nearest whole number of periods to "
            f"{_ms(setting.asked_delay)}, at least one"
        )
    return text


def run_mismatched(scenario: Scenario, name: str, setting: MismatchSetting) -> SimResult:
    """Controller ``name`` in ``scenario``'s first case, on the mismatched plant.

    Everything else (vehicle, gains, initial state, reference, integrator, step, duration,
    recording) is the scenario's; the controller is still designed for the vehicle without lag.
    """
    sampled = dataclasses.replace(
        scenario,
        plant=setting.plant,
        control_period=setting.control_period,
        measurement_delay=setting.delay,
    )
    return sampled.run(name, vehicle=dataclasses.replace(scenario.params, tau_m=setting.tau_m))


def _mismatch_task(scenario: Scenario, name: str, mismatched: bool) -> SimResult:
    """One run of the section: controller ``name`` on the mismatched plant, or on the Euler
    plant as the other sections run it."""
    if mismatched:
        return run_mismatched(scenario, name, mismatch_setting(scenario.dt))
    return scenario.run(name)


def run_summary(result: SimResult) -> str:
    """How a run ended, in a few words: status, when, where, and the events it met."""
    status = result.statuses()[0]
    text = STATUS_WORDS[status]
    if status is not Status.COMPLETED:
        x = np.atleast_1d(result.final_state)
        text += (
            f" at t = {_fmt(float(result.t_end))} s (φ = {_fmt(float(x[0]))}, θ = "
            f"{_fmt(float(x[2]))} rad, z = {_fmt(float(x[6]))} m)"
        )
    met = result.run_events()
    if met:
        text += "; " + ", ".join(
            f"{EVENT_WORDS.get(e.label, e.label)} from {_fmt(t)} s" for e, t in met
        )
    return text


NOT_FLOWN = "not flown: its Euler run did not complete"


def mismatch_metrics(scenario: Scenario, result: SimResult | None) -> dict[str, Any]:
    """The section's metrics of one run, its status, and what it ran into.

    A run that did not complete has no metrics (``None``): it is reported by its status. A run
    that was not flown (``result`` None) is reported as such.
    """
    if result is None:
        return {"status": "not_flown", "completed": False, "t_end_s": 0.0,
                "summary": NOT_FLOWN, "message": NOT_FLOWN, "events": [],
                "chattering_per_s": None, "metrics": None}  # fmt: skip
    status = result.statuses()[0]
    completed = status is Status.COMPLETED
    values: dict[str, Any] = {}
    if completed and scenario.is_tracking:
        settings = scenario.tracking
        values = tracking_metrics(result, settings.transient, settings.tolerance)
    elif completed:
        reg = regulation_metrics(result, scenario.initial_state)
        moved = {s: m for s, m in reg.items() if m.get("moved", True)}
        worst = max(moved, key=lambda s: float(moved[s]["overshoot_pct"]))
        values = {
            "settled_by_s": _last_settling(reg),
            "largest_overshoot_pct": float(moved[worst]["overshoot_pct"]),
            "largest_overshoot_signal": worst,
            "signals": reg,
        }
    return {
        "status": status.name.lower(),
        "completed": completed,
        "t_end_s": float(result.t_end),
        "summary": run_summary(result),
        "message": result.message(),
        "events": [{"event": e.label, "first_s": t} for e, t in result.run_events()],
        "chattering_per_s": chattering_index(result.t, result.inputs[:, :4])
        if result.t.size > 1
        else None,
        "metrics": values if completed else None,
    }


def path_speed_rms(path: Trajectory, times: np.ndarray) -> float:
    """RMS speed [m/s] of ``path`` over the sample ``times`` [s], from its own velocity."""
    velocity = path.position(times)[:, 1]
    return float(np.sqrt(np.mean(np.sum(velocity**2, axis=1))))


def verdict_floor(scenario: Scenario, setting: MismatchSetting) -> Floor:
    """The verdict's floor for ``scenario`` flown with the mismatch ``setting``.

    Tracking: measurement delay × the path's RMS speed over the tracking metrics' window (the
    recorded sample times from the end of the transient), the position error a vehicle that
    follows the measured position perfectly has from the stale measurement alone. Regulation
    (settling time): measurement delay + motor time constant, the dead time the mismatch adds
    to the loop (a first-order lag acts as a delay of its time constant at low frequency), and
    at least the time between recorded samples, which the settling time is read to.
    """
    sample = scenario.dt * scenario.record_every
    if isinstance(scenario.reference, Trajectory):
        times = np.arange(round(scenario.duration / sample) + 1) * sample
        speed = path_speed_rms(scenario.reference, times[times >= scenario.tracking.transient])
        return Floor(
            setting.delay_s * speed,
            "m",
            f"the {_ms(setting.delay_s)} measurement delay × the path's {_fmt(speed)} m/s RMS "
            f"speed after the {_fmt(scenario.tracking.transient)} s transient, the error the "
            "stale measurement alone explains",
        )
    lag = setting.delay_s + setting.tau_m
    return Floor(
        max(lag, sample),
        "s",
        f"the {_ms(setting.delay_s)} measurement delay + the {_ms(setting.tau_m)} motor time "
        "constant, the dead time the mismatch alone adds to the loop, and at least the "
        f"{_ms(sample)} between recorded samples, the settling time's resolution",
    )


def _laws_setting(scenario: Scenario) -> MismatchSetting:
    return mismatch_setting(scenario.dt)


def _pct(score: float) -> str:
    return "fails" if math.isinf(score) else f"{_signed(100.0 * score)} %"


def model_mismatch(
    chosen: Mapping[str, Scenario],
    controllers: Mapping[str, tuple[str, ...]],
    euler: Mapping[tuple[str, str], SimResult],
    mismatched: Mapping[tuple[str, str], SimResult | None],
    setting_for: Callable[[Scenario], MismatchSetting] | None = None,
    euler_sampled: bool = False,
) -> dict[str, Any]:
    """The section's numbers (results.json's ``model_mismatch``) from the runs.

    Parameters
    ----------
    chosen : mapping of scenario name to Scenario
    controllers : mapping of scenario name to the controllers flown in it
    euler, mismatched : mapping of (scenario, controller) to SimResult
        The runs on the Euler plant and on the mismatched rigid body (None: not flown).
    setting_for : callable, optional
        The mismatch a scenario's rigid-body runs were flown with (default: the laws',
        :func:`mismatch_setting` at the scenario's step).
    euler_sampled : bool, optional
        Whether the Euler runs were sampled at the rigid-body runs' control period (on the
        current measurement) instead of controlled as the scenario says.
    """
    out: dict[str, Any] = {"scenarios": {}}
    verdicts: dict[str, tuple[dict[str, float | None], Ranking]] = {}
    for name, scenario in chosen.items():
        kind = "tracking" if scenario.is_tracking else "regulation"
        (key, words, unit), (key2, _, _) = MISMATCH_METRICS[kind]
        setting = (setting_for or _laws_setting)(scenario)
        rows = []
        for c in controllers[name]:
            e = mismatch_metrics(scenario, euler[name, c])
            r = mismatch_metrics(scenario, mismatched[name, c])
            row: dict[str, Any] = {"controller": c, "euler": e, "rigid_body": r}
            for k, tag in ((key, "main"), (key2, "second")):
                a = None if e["metrics"] is None else e["metrics"].get(k)
                b = None if r["metrics"] is None else r["metrics"].get(k)
                row[f"{tag}_change"] = None if a is None or b is None else float(b) - float(a)
            score = relative_increase(e, r, key)
            row["ranked"] = score is not None
            row["rigid_fails"] = score is not None and math.isinf(score)
            row["relative_increase"] = None if row["rigid_fails"] else score
            rows.append(row)
        changes = {row["controller"]: row_change(row) for row in rows}
        flown = {row["controller"]: float(row["rigid_body"]["t_end_s"]) for row in rows}
        floor = verdict_floor(scenario, setting)
        ranking = scenario_ranking(changes, f"{words} [{unit}]", floor, flown)
        verdicts[name] = changes, ranking
        out["scenarios"][name] = {
            "title": scenario.title,
            "kind": kind,
            "main_metric": key,
            "ranked_by": f"{words} [{unit}]",
            "second_metric": key2,
            "setting": asdict(setting),
            "changed": setting_text(
                scenario, setting, setting.control_period if euler_sampled else None
            ),
            "short": short_setting_text(setting),
            "duration_s": scenario.duration,
            "rows": rows,
            "floor": asdict(floor),
            "degrades_most": ranking.worst,
            "degrades_least": ranking.least,
            "verdict": ranking.text,
        }
    overall = overall_ranking(verdicts)
    out["overall"] = {
        "degrades_most": overall.worst,
        "degrades_least": overall.least,
        "verdict": overall.text,
    }
    return out


def _cell(run: Mapping[str, Any], key: str) -> Any:
    """A metric cell: the value, or how the run ended where it did not complete."""
    if run["status"] == "not_flown":
        return "not flown"
    if run["metrics"] is None:
        return STATUS_WORDS[Status[run["status"].upper()]]
    value = run["metrics"].get(key)
    return None if value is None else float(value)


def mismatch_rows(section: Mapping[str, Any]) -> list[dict[str, Any]]:
    """One table row per controller of one scenario of the section."""
    (key, words, unit), (key2, words2, unit2) = MISMATCH_METRICS[section["kind"]]
    rows = []
    for row in section["rows"]:
        e, r = row["euler"], row["rigid_body"]
        score = row_score(row)
        rows.append(
            {
                "controller": _label(row["controller"]),
                f"Euler: {words} ({unit})": _cell(e, key),
                f"rigid body: {words} ({unit})": _cell(r, key),
                "change": "—" if row["main_change"] is None else _signed(row["main_change"]),
                "relative": "—" if score is None else _pct(score),
                f"Euler: {words2} ({unit2})": _cell(e, key2),
                f"rigid body: {words2} ({unit2})": _cell(r, key2),
                f"change, {words2}": "—"
                if row["second_change"] is None
                else _signed(row["second_change"]),
                "rigid-body run": r["summary"],
            }
        )
    return rows


def _mismatch_blocks(
    mismatch: Mapping[str, Any], reused: list[tuple[str, str]]
) -> list[tuple[str, str]]:
    """The report's "Model mismatch" section; ``reused``: the (scenario, controller) Euler
    runs taken from the other sections."""
    blocks: list[tuple[str, str]] = [("h", "Model mismatch")]
    by_scenario: dict[str, list[str]] = {}
    for n, c in reused:
        by_scenario.setdefault(n, []).append(c)
    taken = [f"Scenario {n} with {_names(cs)}" for n, cs in by_scenario.items()]
    first = next(iter(mismatch["scenarios"].values()))
    blocks.append(
        (
            "p",
            "Every controller, with its default gains, flown a second time on a plant it was not "
            f"designed on: {first['changed']}. The rigid body is Newton–Euler with a unit "
            "quaternion, body rates and the rotors' gyroscopic torque; the controllers see its "
            "12 Euler-angle states as before. Everything else is each scenario's own (vehicle, "
            "gains, initial state, reference, integrator, step, duration); the controllers are "
            "still designed for the vehicle without motor lag. Euler runs reused from the "
            f"sections above: {_list(taken)}; the others are run here the same way. A run that "
            "does not complete has no metric: its cell says how it ended.",
        )
    )
    for name, sc in mismatch["scenarios"].items():
        rows = mismatch_rows(sc)
        blocks += [
            ("h", f"Model mismatch — {sc['title']}"),
            (
                "p",
                f"Scenario {name}, {_fmt(float(sc['duration_s']))} s at dt = "
                f"{_ms(float(sc['setting']['dt']))}; rigid-body runs: {sc['short']}. Change: "
                "rigid body − Euler; relative: change / Euler value of the first metric (not "
                "what the verdict ranks: an Euler value near zero makes any change look large); "
                "“fails”: the rigid-body run does not complete, or never settles.",
            ),
            ("table", _markdown_table(rows, list(rows[0]))),
            ("p", f"**Verdict, Scenario {name}.** {sc['verdict']}"),
        ]
    blocks.append(("p", f"**Verdict, model mismatch.** {mismatch['overall']['verdict']}"))
    return blocks


def _start_mismatch(
    pool: Executor | None, reused: Collection[tuple[str, str]]
) -> dict[tuple[str, str, bool], Any]:
    """The section's runs, keyed (scenario, controller, mismatched): every mismatched run, and
    the Euler runs not in ``reused`` (those another section runs anyway).

    With a pool they are futures run in its processes, beside the other sections (compiling
    the rigid-body kernels takes most of their time, on a core the other sections leave
    idle); the mismatched runs go first, so that the Euler kernels the other sections compile
    meanwhile are in the cache when the Euler runs here start. Without a pool they run here.
    """
    loaded = {name: scenarios.load(name) for name in MISMATCH_SCENARIOS}
    jobs = [
        (name, c, mismatched)
        for mismatched in (True, False)
        for name in MISMATCH_SCENARIOS
        for c in MISMATCH_CONTROLLERS
        if mismatched or (name, c) not in reused
    ]
    if pool is None:
        return {job: _mismatch_task(loaded[job[0]], job[1], job[2]) for job in jobs}
    return {job: pool.submit(_mismatch_task, loaded[job[0]], job[1], job[2]) for job in jobs}
