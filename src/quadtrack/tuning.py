"""Automatic gain tuning with Optuna: TPE (default) or CMA-ES over a controller's gains.

The search space is every numeric gain of the controller's gains dataclass that shapes the
response (guards such as tilt limits and thrust floors are left alone), log-uniform within
``[default / 4, default * 4]`` unless the scenario's ``[tune.<controller>]`` table gives
``gain = [low, high]``; an option that is off at 0 and marked searchable (bounds from 0,
such as SMC-BS's ``integral_z``) is searched uniform, 0 included. A gain that is a tuple of
weights (LQR's diagonal ``q`` and ``r``) is tuned entry by entry, as ``q[0]`` … ``q[11]``,
log-uniform within ``[default / 16, default * 16]``: the LQR gain grows about as the square
root of a weight ratio, so a factor 16 on a weight moves the closed loop about as far as a
factor 4 on a scalar gain. A weight that only the other
model variant reads (``r_literal`` in the coupled model) is left alone. Integer fields (an order,
a count) are not searched. A gains dataclass can say more per field with
``dataclasses.field(metadata={"tune": ...})``: ``False`` leaves the field alone (a guard or a
mode), ``(low, high)`` gives its bounds (an exponent bounded by its theory, say), which a
scenario's ``[tune.<controller>]`` table still overrides. Every controller of
:data:`quadtrack.controllers.REGISTRY` is searched this way, the ones added later included;
:func:`describe_spaces` lists what each exposes (``quadtrack tune --help``). The defaults are
enqueued as the first trial, so the study starts from the known-good point and its best is never
worse than the defaults; the report says at which trial the search first beat them.

An objective value is computed from the metrics of a simulation of the scenario's first case,
reduced as the leaderboard reduces them (:func:`quadtrack.metrics.worst_signal`: the worst
signal that moves, each measured per step of its reference): ``settling`` is the longest
settling time (the whole duration if a step never settles); ``settling+overshoot`` adds 0.1 s
per percent of the largest overshoot; ``settling+effort`` adds 1e-3 times the control effort.
A run that does not complete costs ten durations. A scenario that flies a path is tuned on
``tracking``, its RMS position error after the transient [m]
(:func:`quadtrack.metrics.tracking_metrics`; a run that does not complete costs
:data:`FAILED_TRACKING`), and the step objectives are refused for it (and ``tracking`` for a
step scenario). Constraints add a penalty of 100 (``zero-overshoot``: x, y and z overshoot
above 0.05 %, step scenarios only; ``rotor-limits``: a rotor-limit event).

Trials are asked for in batches and simulated concurrently on the engine's threads (the
compiled loop releases the GIL). The study lives in Optuna storage, SQLite by default, so a
killed ``tune`` resumes: finished trials are kept and only the missing ones are run. Any
SQLAlchemy URL (PostgreSQL) lets several machines work on one study.

Needs the ``tune`` extra (optuna).
"""

from __future__ import annotations

import dataclasses
import math
import textwrap
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from quadtrack import controllers
from quadtrack._extras import require
from quadtrack.engine.result import Event, SimResult, Status
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.io import write_json, write_text
from quadtrack.metrics import tracking_metrics, worst_signal
from quadtrack.objectives import CONSTRAINTS, OBJECTIVES, SAMPLERS, STEP_OBJECTIVES

if TYPE_CHECKING:
    from quadtrack.scenarios import Scenario

# Fields that are guards or modes, not tuning knobs: limits on what a law may command (tilt,
# thrust floor, integral clamps), the rate filter's bandwidth and the switching function.
# Every field of every gains dataclass is a tuned gain, one of these, or marked in its
# metadata (the tests check it).
GUARDS = frozenset({
    "switching", "max_tilt_deg", "min_tilt_cos", "min_thrust", "derivative_filter",
    "i_limit_att", "i_limit_z", "i_limit_xy",
})  # fmt: skip
FAILED_TRACKING = 1e3  # [m]: the tracking objective of a run that did not complete
PENALTY = 100.0
ZERO_OVERSHOOT_PCT = 0.05
GAIN_FACTOR = 4.0  # a scalar gain is searched within [default / 4, default * 4]
WEIGHT_FACTOR = 16.0  # a weight (an entry of a tuple gain) within [default / 16, default * 16]
# Weights read only in one model variant (the LQR's u_x, u_y weights: paper-literal model).
VARIANT_ONLY = {"r_literal": "paper-literal"}


def _number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def gain_space(
    controller: str | controllers.Entry,
    gains: dict[str, Any] | None = None,
    variant: str = "coupled",
) -> dict[str, tuple[float, float]]:
    """Default bounds of every tuned gain of ``controller``, before a scenario's ``[tune]``.

    Parameters
    ----------
    controller : str or Entry
        A name of :data:`quadtrack.controllers.REGISTRY`, or a controller's entry.
    gains : dict, optional
        Gain overrides (a scenario's ``[gains.<controller>]``); the bounds are centred on them.
    variant : str
        Model variant; a weight only the other variant reads is left out.

    Returns
    -------
    dict
        ``gain`` or ``weight[i]`` -> ``(low, high)``, searched log-uniform; empty if the
        controller has nothing to tune.
    """
    entry = controllers.resolve(controller) if isinstance(controller, str) else controller
    gains_cls = entry.gains
    if gains_cls is None:
        return {}
    defaults = gains_cls(**(gains or {}))
    space: dict[str, tuple[float, float]] = {}
    for f in dataclasses.fields(gains_cls):
        value = getattr(defaults, f.name)
        declared = f.metadata.get("tune", True)
        if (
            declared is False
            or f.name in GUARDS
            or VARIANT_ONLY.get(f.name, variant) != variant
            or f.type in ("int", int)  # an order or a count, not a scale
        ):
            continue
        if isinstance(declared, tuple):
            space[f.name] = (float(declared[0]), float(declared[1]))
        elif _number(value) and value > 0:
            space[f.name] = (value / GAIN_FACTOR, value * GAIN_FACTOR)
        elif isinstance(value, tuple) and all(_number(v) and v > 0 for v in value):
            for i, v in enumerate(value):
                space[f"{f.name}[{i}]"] = (v / WEIGHT_FACTOR, v * WEIGHT_FACTOR)
    return space


def _gains_of(scenario: Scenario, controller: str) -> Any:
    """The gains ``scenario`` flies ``controller`` with (its defaults with the file's)."""
    gains_cls = scenario.entry(controller).gains
    assert gains_cls is not None  # search_space refused a controller without gains
    return gains_cls(**scenario.gains.get(controller, {}))


def search_space(scenario: Scenario, controller: str) -> dict[str, tuple[float, float]]:
    """Bounds of every tuned gain of ``controller`` [gain or ``weight[i]`` -> (low, high)]:
    :func:`gain_space` about the scenario's gains, with its ``[tune.<controller>]`` bounds."""
    entry = scenario.entry(controller)
    space = gain_space(entry, scenario.gains.get(controller), scenario.variant)
    space.update(scenario.bounds.get(controller, {}))
    if not space:
        raise ConfigurationError(f"{controller} has no scalar gains to tune")
    return space


def describe_spaces(variant: str = "coupled", width: int = 88) -> str:
    """What every registered controller exposes to the search (the text of ``quadtrack tune
    --help``), generated from the gains dataclasses.

    Parameters
    ----------
    variant : str
        Model variant whose weights are listed.
    width : int
        Line width the text is wrapped to.

    Returns
    -------
    str
        One paragraph per controller: its scalar gains (searched within default /4 .. x4),
        its weight vectors as ``q[0..11]`` (within default /16 .. x16) and any gain with
        bounds of its own.
    """
    paragraphs = []
    for name, entry in controllers.REGISTRY.items():
        if entry.gains is None:
            continue
        defaults = entry.gains()
        scalars: list[str] = []
        vectors: dict[str, int] = {}  # weight vector -> entries
        bounded: list[str] = []
        for key, (low, high) in gain_space(name, None, variant).items():
            base, _, index = key.partition("[")
            if index:
                vectors[base] = vectors.get(base, 0) + 1
            elif math.isclose(low * GAIN_FACTOR, getattr(defaults, key)) and math.isclose(
                high / GAIN_FACTOR, getattr(defaults, key)
            ):
                scalars.append(key)
            else:
                uniform = " (uniform; 0 = off)" if low == 0.0 else ""
                bounded.append(f"{key} in [{low:g}, {high:g}]{uniform}")
        parts = []
        if scalars:
            parts.append(
                f"{', '.join(scalars)} (each default /{GAIN_FACTOR:g} .. x{GAIN_FACTOR:g})"
            )
        if vectors:
            names = ", ".join(f"{base}[0..{n - 1}]" for base, n in vectors.items())
            parts.append(f"weights {names} (each default /{WEIGHT_FACTOR:g} .. x{WEIGHT_FACTOR:g})")
        parts += bounded
        text = f"{name}: " + ("; ".join(parts) if parts else "nothing to tune")
        paragraphs.append(textwrap.fill(text, width, initial_indent="  ", subsequent_indent="    "))
    return "\n".join(paragraphs)


def gains_from_trial(
    scenario: Scenario, controller: str, values: dict[str, float]
) -> dict[str, Any]:
    """Gain overrides of ``controller`` from a trial's values (``q[3]`` entries into ``q``).

    Entries of a tuple gain that the trial does not set keep the scenario's (or the default)
    value.
    """
    defaults = _gains_of(scenario, controller)
    out: dict[str, Any] = {}
    vectors: dict[str, list[float]] = {}
    for key, value in values.items():
        name, _, index = key.partition("[")
        if not index:
            out[key] = value
            continue
        entries = vectors.setdefault(name, [float(v) for v in getattr(defaults, name)])
        entries[int(index.rstrip("]"))] = value
    out.update({name: tuple(entries) for name, entries in vectors.items()})
    return out


def trial_values(gains: object, space: dict[str, tuple[float, float]]) -> dict[str, float]:
    """The values of the searched keys in a gains dataclass (the inverse of
    :func:`gains_from_trial`)."""
    out = {}
    for key in space:
        name, _, index = key.partition("[")
        value = getattr(gains, name)
        out[key] = float(value[int(index.rstrip("]"))] if index else value)
    return out


def objective_value(
    result: SimResult,
    scenario: Scenario,
    controller: str,
    objective: str,
    constraints: tuple[str, ...],
) -> tuple[float, dict[str, Any]]:
    """The objective of one simulated candidate of ``controller``, and the metrics behind it."""
    if objective == "tracking":
        if result.statuses()[0] is not Status.COMPLETED:
            return FAILED_TRACKING, {"status": result.message()}
        settings = scenario.tracking
        metrics = tracking_metrics(result, settings.transient, settings.tolerance)
        total = metrics["rms_position_error_m"]
        if "rotor-limits" in constraints and int(result.events) & Event.ROTOR_LIMIT:
            total += PENALTY
        return total, metrics
    duration = scenario.duration
    if result.statuses()[0] is not Status.COMPLETED:
        return 10.0 * duration, {"status": result.message()}
    signals = scenario.step_metrics(result, controller)
    metrics = {
        signal: {"settling_time_s": m["settling_time_s"], "overshoot_pct": m["overshoot_pct"]}
        for signal, m in signals.items()
        if m["moved"]
    }
    # The leaderboard's reduction: the worst signal and step (quadtrack.metrics.worst_signal).
    worst = worst_signal(signals)
    if worst is None:
        total = 0.0
    else:
        total = worst["settling_time_s"] if worst["settled"] else duration
        if objective == "settling+overshoot":
            total += 0.1 * worst["overshoot_pct"]
    if objective == "settling+effort":
        u = result.inputs[:, :4]
        total += 1e-3 * float(np.trapezoid((u**2).sum(axis=1), result.t))
    if "zero-overshoot" in constraints and any(
        (metrics.get(s, {}).get("overshoot_pct") or 0.0) > ZERO_OVERSHOOT_PCT
        for s in ("x", "y", "z")
    ):
        total += PENALTY
    if "rotor-limits" in constraints and int(result.events) & Event.ROTOR_LIMIT:
        total += PENALTY
    return total, metrics


@dataclass
class Tuning:
    """What ``tune`` found and wrote."""

    directory: Path
    best_gains: dict[str, Any]  # gain -> value (a tuple for weight vectors such as LQR's q)
    best_value: float
    default_value: float
    first_better_trial: int | None  # trial number that first beat the defaults
    trials: int
    objective: str  # what was minimised (OBJECTIVES)
    files: list[Path] = field(default_factory=list)


def _evaluate(
    scenario: Scenario, controller: str, gains: dict[str, float], objective: str,
    constraints: tuple[str, ...],
) -> tuple[float, dict[str, Any]]:  # fmt: skip
    merged = {**scenario.gains.get(controller, {}), **gains_from_trial(scenario, controller, gains)}
    candidate = dataclasses.replace(scenario, gains={**scenario.gains, controller: merged})
    try:
        result = candidate.run(controller)
    except ParameterError as error:  # gains outside what the controller accepts
        return math.inf, {"error": str(error)}
    return objective_value(result, scenario, controller, objective, constraints)


# The samplers' random generators take 32-bit seeds.
MAX_SEED = 2**32 - 1


def check_seed(seed: object) -> None:
    """Refuse a sampler seed outside ``[0, MAX_SEED]`` (Optuna's samplers take 32 bits)."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise ParameterError(f"seed: the samplers take an integer in [0, {MAX_SEED}], got {seed!r}")


def _check_study(
    scenario: Scenario, objective: str, constraints: tuple[str, ...], sampler: str, trials: int,
    batch: int,
) -> None:  # fmt: skip
    """Refuse an objective or constraint that does not fit the scenario's references, an
    unknown objective, sampler or constraint, and a count below 1, before a study is opened."""
    if objective in STEP_OBJECTIVES and scenario.is_tracking:
        raise ConfigurationError(
            f"scenario {scenario.name!r} flies a path: tune it on the tracking objective "
            f"(--objective tracking), not {objective!r}"
        )
    if objective == "tracking" and not scenario.is_tracking:
        raise ConfigurationError(
            f"objective 'tracking' needs a scenario with a [path]; {scenario.name!r} has step "
            f"references (allowed: {', '.join(STEP_OBJECTIVES)})"
        )
    if "zero-overshoot" in constraints and scenario.is_tracking:
        raise ConfigurationError("constraint 'zero-overshoot' is for step references, not a path")
    for name, value, allowed in (
        ("objective", objective, OBJECTIVES), ("sampler", sampler, SAMPLERS),
    ):  # fmt: skip
        if value not in allowed:
            raise ConfigurationError(f"unknown {name} {value!r}; allowed: {', '.join(allowed)}")
    for c in constraints:
        if c not in CONSTRAINTS:
            raise ConfigurationError(f"unknown constraint {c!r}; allowed: {', '.join(CONSTRAINTS)}")
    for label, count in (("trials", trials), ("batch", batch)):
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise ParameterError(f"{label} must be an integer >= 1, got {count!r}")


def _open_study(optuna: Any, name: str, url: str, sampler: str, seed: int) -> Any:
    """The study ``name`` in the storage at ``url``: created, or loaded to resume."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    chosen_sampler = (
        optuna.samplers.TPESampler(seed=seed)
        if sampler == "tpe"
        else optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    )
    try:
        return optuna.create_study(
            study_name=name, storage=url, sampler=chosen_sampler, load_if_exists=True
        )
    except Exception as error:  # a bad URL or an unreachable database
        raise ConfigurationError(f"--storage {url}: cannot open the study ({error})") from None


def tune(
    scenario: Scenario,
    controller: str,
    directory: str | Path,
    *,
    trials: int = 100,
    objective: str | None = None,
    constraints: tuple[str, ...] = (),
    sampler: str = "tpe",
    storage: str | None = None,
    seed: int = 0,
    batch: int = 2,
    progress: Callable[[int, int], None] | None = None,
) -> Tuning:
    """Run (or resume) a tuning study and write its report; see the module docstring.

    ``objective`` defaults to ``"tracking"`` for a scenario that flies a path and to
    ``"settling+overshoot"`` otherwise.
    """
    optuna = require("optuna", "tune")
    if objective is None:
        objective = "tracking" if scenario.is_tracking else "settling+overshoot"
    _check_study(scenario, objective, constraints, sampler, trials, batch)
    check_seed(seed)
    space = search_space(scenario, controller)
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    url = storage or f"sqlite:///{out / 'study.db'}"
    name = f"{scenario.name}-{controller}-{objective}-{'+'.join(constraints) or 'free'}"
    study = _open_study(optuna, name, url, sampler, seed)
    complete = optuna.trial.TrialState.COMPLETE
    if not study.get_trials(deepcopy=False):
        defaults = _gains_of(scenario, controller)
        study.enqueue_trial(trial_values(defaults, space))
    # Log-uniform, except an option that is off at 0 (bounds from 0): uniform, 0 included.
    distributions = {
        k: optuna.distributions.FloatDistribution(lo, hi, log=lo > 0.0)
        for k, (lo, hi) in space.items()
    }
    done = len(study.get_trials(deepcopy=False, states=(complete,)))
    if progress is not None:
        progress(min(done, trials), trials)
    with ThreadPoolExecutor(max_workers=batch) as pool:
        while done < trials:
            asked = [study.ask(distributions) for _ in range(min(batch, trials - done))]
            values = pool.map(
                lambda t: _evaluate(scenario, controller, t.params, objective, constraints),
                asked,
            )
            for trial, (score, metrics) in zip(asked, values, strict=True):
                trial.set_user_attr("metrics", metrics)
                study.tell(trial, score)
            done += len(asked)
            if progress is not None:
                progress(done, trials)
    return _report(study, scenario, controller, objective, constraints, out)


def _report(
    study: Any, scenario: Scenario, controller: str, objective: str,
    constraints: tuple[str, ...], out: Path,
) -> Tuning:  # fmt: skip
    from quadtrack.report.figures import plot_history

    finished = [t for t in study.trials if t.value is not None]
    first = finished[0]  # the enqueued defaults
    best = min(finished, key=lambda t: (t.value, t.number))
    better = next((t.number for t in finished if t.value < first.value), None)
    best_gains = gains_from_trial(scenario, controller, best.params)
    lines = [f"[gains.{controller}]"] + [
        f"{k} = {toml_value(v)}" for k, v in sorted(best_gains.items())
    ]
    snippet = "\n".join(lines) + "\n"
    files = [write_text(out / "best_gains.toml", snippet)]
    values = np.array([t.value for t in finished])
    finite = np.where(np.isfinite(values), values, np.nan)

    # Why a trial's value is not a plain measurement: its run failed (the objective's failure
    # value), or a constraint added PENALTY (zero-overshoot read from the trial's metrics; a
    # rotor limit, which they do not record, from the penalty left in the value).
    def note(trial: Any) -> str:
        metrics = trial.user_attrs.get("metrics") or {}
        if "status" in metrics:
            return "failed"
        overshoot = "zero-overshoot" in constraints and any(
            ((metrics.get(s) or {}).get("overshoot_pct") or 0.0) > ZERO_OVERSHOOT_PCT
            for s in ("x", "y", "z")
        )
        rotors = "rotor-limits" in constraints and trial.value >= PENALTY * (1 + overshoot)
        return "penalised" if overshoot or rotors else ""

    notes = [note(t) for t in finished]
    files += plot_history(
        finite, out / "history", ylabel=f"objective: {objective}", notes=notes,
        title=f"tune {controller} on {scenario.title or scenario.name}"
        + (f"\nconstraints: {', '.join(constraints)} (+{PENALTY:g} each broken)"
           if constraints else ""),
    )  # fmt: skip
    comparison = {
        "objective": objective,
        "constraints": list(constraints),
        "trials": len(finished),
        "default": {"value": first.value, "metrics": first.user_attrs.get("metrics")},
        "best": {
            "trial": best.number,
            "value": best.value,
            "gains": best_gains,
            "metrics": best.user_attrs.get("metrics"),
        },
        "first_trial_better_than_defaults": better,
    }
    files.append(write_json(out / "comparison.json", comparison))
    return Tuning(out, best_gains, float(best.value), float(first.value), better,
                  len(finished), objective, files)  # fmt: skip


def toml_value(value: float | tuple[float, ...]) -> str:
    """A gain as TOML: a number, or an array of numbers, six significant figures."""
    if isinstance(value, tuple):
        return "[" + ", ".join(f"{v:.6g}" for v in value) + "]"
    return f"{value:.6g}"
