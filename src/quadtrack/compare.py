"""Every controller on every scenario: the cells of a leaderboard, computed once and kept.

A comparison runs each controller of :data:`quadtrack.controllers.REGISTRY` (or a chosen few)
that can do a scenario's task (:func:`applicability`: the others are listed, not run) on each
case of each chosen scenario (by default every built-in scenario ``quadtrack list`` shows), at
its default gains and, with ``tuned``, again with its gains tuned by one search shared by all:
the same sampler, seed, objective and trials per searched gain on the scenario's first case
(:func:`quadtrack.tuning.tune`, starting from the defaults), so that no controller is compared
at gains tuned harder than another's. With ``montecarlo = N`` each cell also runs an
N-run robustness campaign (:func:`quadtrack.montecarlo.run_campaign`) with the same gains.

One cell is one controller, one gain set (``default`` or ``tuned``), one case of one scenario.
Its numbers are those ``quadtrack run`` prints for the same case (the per-signal metrics of
:meth:`quadtrack.scenarios.Scenario.step_metrics`, or for a scenario that tracks a path
:func:`quadtrack.metrics.tracking_metrics` with the scenario's transient and tolerance), reduced
to one value per metric as :data:`METRICS` says; a run that does not complete has a status and
no metrics. Each finished
cell is written as one JSON file, atomically, under ``DIR/cells/``, together with what it was
computed from (quadtrack's version, the scenario file's hash, the gains, the campaign size);
running the same comparison again reads the cells whose inputs are unchanged and computes the
others, so a killed comparison resumes where it stopped. Tuning studies live in
``DIR/tuning/`` (Optuna's SQLite: a killed study resumes too), campaigns in
``DIR/montecarlo/``.

:mod:`quadtrack.report.leaderboard` turns the cells into the leaderboard files; the
command-line ``quadtrack compare`` is both.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import quadtrack
from quadtrack import controllers, metrics
from quadtrack._extras import require
from quadtrack.engine.result import SimResult, Status
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.io import write_json
from quadtrack.objectives import OBJECTIVES, SAMPLERS

if TYPE_CHECKING:
    from quadtrack.scenarios import Scenario

FORMAT = "quadtrack-compare-1"
KINDS = ("default", "tuned")
NOT_APPLICABLE = "not_applicable"  # the status of a cell that is listed, never run
PATH_OBJECTIVE = "tracking"  # what a path scenario is tuned on, where tuning offers it


@dataclass(frozen=True)
class Metric:
    """One ranked column of the leaderboard; lower is better unless ``higher_is_better``."""

    key: str
    label: str
    unit: str
    definition: str
    higher_is_better: bool = False
    resolution: float = 1e-6  # [unit]: smaller values count as 0, closer ones as equal


# The per-cell numbers and how they are reduced from a run's per-signal metrics. Reductions are
# the worst signal and segment (quadtrack.metrics.worst_signal: not a sum, and never a weighted
# score), the one the tuning objectives minimise: a cell is as good as its slowest, most
# overshooting step. Inputs keep their own columns: U1 is a force, U4 a torque. A resolution
# is one unit's threshold: smaller values print and rank as 0, values closer than it as equal.
METRICS: tuple[Metric, ...] = (
    Metric("settling_s", "settling", "s",
           "the longest 2 % settling time of the signals that move, each step of a reference "
           "measured from its own start; 'not settled' when one never does", resolution=1e-3),
    Metric("overshoot_pct", "overshoot", "%",
           "the largest overshoot of the signals that move, in % of the step", resolution=1e-3),
    Metric("steady_state_error_pct", "steady-state error", "%",
           "the largest error at the end of a step (before the next one, or at the end of the "
           "run) of the signals that move, in % of the step", resolution=1e-3),
    Metric("tracking_rms_m", "tracking RMS", "m",
           "RMS position error after the transient (tracking scenarios only: "
           "quadtrack.metrics.tracking_metrics)", resolution=1e-5),
    Metric("tracking_max_m", "tracking max", "m",
           "largest position error after the transient (tracking scenarios only)",
           resolution=1e-5),
    Metric("tracking_within_pct", "on the path", "%",
           "share of the time after the transient with the position error within the scenario's "
           "tolerance (tracking scenarios only)", higher_is_better=True, resolution=1e-2),
    Metric("effort_u1", "effort U1-mg", "N^2 s",
           "integral of (U1 - m g)^2 over the run: thrust beyond what hovering needs"),
    Metric("effort_u2", "effort U2", "N^2 s", "integral of U2^2 over the run"),
    Metric("effort_u3", "effort U3", "N^2 s", "integral of U3^2 over the run"),
    Metric("effort_u4", "effort U4", "N^2 m^2 s", "integral of U4^2 over the run",
           resolution=1e-9),
    Metric("chattering_u1", "chattering U1", "N/s",
           "total variation of U1 per second of run (quadtrack.metrics.chattering_index)"),
    Metric("chattering_u2", "chattering U2", "N/s", "total variation of U2 per second"),
    Metric("chattering_u3", "chattering U3", "N/s", "total variation of U3 per second"),
    Metric("chattering_u4", "chattering U4", "N m/s", "total variation of U4 per second",
           resolution=1e-8),
    Metric("mc_success_pct", "MC success", "%",
           "Monte Carlo: runs that completed with every signal that moves settled, in % (on a "
           "path: that stayed within the tolerance after the transient)",
           higher_is_better=True, resolution=1e-2),
    Metric("mc_settling_p95_s", "MC settling p95", "s",
           "Monte Carlo: 95th percentile over the runs of the cell's settling time (a run that "
           "fails or does not settle counts as not settled; regulation scenarios only)",
           resolution=1e-3),
    Metric("mc_tracking_p95_m", "MC tracking RMS p95", "m",
           "Monte Carlo: 95th percentile over the runs of the RMS position error after the "
           "transient (tracking scenarios only; a run that fails counts as infinite)",
           resolution=1e-5),
)  # fmt: skip
METRIC_KEYS = tuple(m.key for m in METRICS)


# Trials of a tuned comparison per searched gain: 19 gains (SMC-BS) get 57 trials, 8
# (geometric) 24, so each controller's search samples its space about as densely.
TRIALS_PER_DIMENSION = 3


@dataclass(frozen=True)
class Budget:
    """The one search every controller is tuned by (``tuned`` comparisons): the same
    sampler, seed and objective, and trials in proportion to the gains searched."""

    trials_per_dimension: int = TRIALS_PER_DIMENSION
    objective: str = "settling+overshoot"
    sampler: str = "tpe"
    seed: int = 0

    def trials(self, dimensions: int) -> int:
        """Trials of a search over ``dimensions`` gains."""
        return self.trials_per_dimension * dimensions

    def objective_for(self, scenario: Scenario) -> str:
        """The objective a scenario is tuned on: ``objective`` for steps; for a path, the
        ``tracking`` objective where this quadtrack has one (steps' settling times mean
        nothing on a path)."""
        if scenario.is_tracking and PATH_OBJECTIVE in OBJECTIVES:
            return PATH_OBJECTIVE
        return self.objective

    def as_dict(self) -> dict[str, Any]:
        """Plain dictionary, with the parts of the search that are fixed."""
        path = PATH_OBJECTIVE if PATH_OBJECTIVE in OBJECTIVES else self.objective
        return {**dataclasses.asdict(self), "path_objective": path, "constraints": [],
                "case": "first case",
                "start": "the controller's defaults (enqueued as trial 0)"}  # fmt: skip

    @property
    def slug(self) -> str:
        """Folder name of the studies run with this budget."""
        return _slug(
            f"{self.objective}-{self.sampler}-{self.trials_per_dimension}perdim-seed{self.seed}"
        )


@dataclass
class Comparison:
    """What :func:`compare` computed and where it is."""

    directory: Path
    scenarios: list[dict[str, Any]]  # name, title, cases, tracking (in the order asked)
    controllers: tuple[str, ...]
    kinds: tuple[str, ...]
    budget: Budget | None
    montecarlo: int | None
    cells: list[dict[str, Any]]  # one per scenario case x controller x kind (cell files)
    tuning: dict[str, dict[str, Any]] = field(default_factory=dict)  # "SCENARIO | CTRL" -> ...
    cells_run: int = 0
    cells_reused: int = 0
    seconds: float = 0.0


def _slug(text: str) -> str:
    """A file name for ``text`` (letters, digits, ``-``, ``_``, ``+`` and ``.`` kept)."""
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", text)


def cell_metrics(result: SimResult, scenario: Scenario, controller: str) -> dict[str, Any]:
    """The numbers of one completed run: per-signal metrics (as ``quadtrack run`` prints
    them), the cell's value of each metric of :data:`METRICS` (``None`` where it does not
    apply; ``inf`` settling: not settled), the tracking metrics where they apply, and whether
    the run did the task (``success``, ``failure``: :func:`task_outcome`)."""
    tracking = scenario.is_tracking
    # A path has tracking metrics; step metrics of a moving reference would mislead (what
    # quadtrack run prints, too).
    signals = None if tracking else scenario.step_metrics(result, controller)
    worst = None if signals is None else metrics.worst_signal(signals)
    values: dict[str, Any] = dict.fromkeys(METRIC_KEYS)
    if worst is not None:
        values["settling_s"] = worst["settling_time_s"]
        values["overshoot_pct"] = worst["overshoot_pct"]
        values["steady_state_error_pct"] = worst["steady_state_error_pct"]
    out: dict[str, Any] = {"signals": signals, "tracking": None}
    if tracking:
        settings = scenario.tracking
        found = metrics.tracking_metrics(result, settings.transient, settings.tolerance)
        out["tracking"] = found
        values["tracking_rms_m"] = float(found["rms_position_error_m"])
        values["tracking_max_m"] = float(found["max_position_error_m"])
        values["tracking_within_pct"] = 100.0 * float(found["time_within_tolerance"])
    u = np.array(result.inputs[:, :4], dtype=float)
    u[:, 0] -= scenario.params.m * scenario.params.g  # what hovering needs costs nothing
    for k, v in enumerate(metrics.control_effort(result.t, u)):
        values[f"effort_u{k + 1}"] = v
    # Chattering of U1 is that of U1 - m g: the offset has no variation.
    for k, v in enumerate(metrics.chattering_index(result.t, u)):
        values[f"chattering_u{k + 1}"] = v
    out["values"] = values
    out["failure"] = task_outcome(signals, out["tracking"])
    out["success"] = out["failure"] is None
    return out


def task_outcome(
    signals: dict[str, dict[str, Any]] | None, tracking: dict[str, Any] | None
) -> str | None:
    """Why a completed run did not do its task, or None if it did.

    The task of a step scenario: every signal that moves settles in its band, in every
    segment of its reference. Of a path: the position stays within the scenario's tolerance
    after the transient (as a Monte Carlo campaign counts success).
    """
    if tracking is not None:
        worst, tolerance = tracking["max_position_error_m"], tracking["tolerance_m"]
        if worst <= tolerance:
            return None
        return f"off the path: {worst:.3g} m from it, tolerance {tolerance:g} m"
    missed = [name for name, m in (signals or {}).items() if m["moved"] and not m["settled"]]
    return f"not settled: {', '.join(missed)}" if missed else None


def applicability(scenario: Scenario, controller: str) -> str | None:
    """Why ``controller`` cannot do ``scenario``'s task, or None if it can: the signals the
    scenario commands (:func:`quadtrack.metrics.commanded_signals`) that the controller does
    not drive (:func:`quadtrack.controllers.controlled_signals`)."""
    commanded = metrics.commanded_signals(scenario.reference, scenario.initial_state)
    driven = controllers.controlled_signals(scenario.controller(controller))
    missing = [s for s in metrics.SIGNAL_INDEX if s in commanded - driven]
    if not missing:
        return None
    return (
        f"{controller} does not control {', '.join(missing)}, which the scenario commands "
        f"(it drives {', '.join(s for s in metrics.SIGNAL_INDEX if s in driven)})"
    )


def _gains(controller: str, overrides: dict[str, Any] | None) -> dict[str, Any]:
    """Every gain of ``controller`` with ``overrides`` applied (JSON-ready)."""
    resolved = dataclasses.asdict(controllers.REGISTRY[controller][1](**(overrides or {})))
    return {k: list(v) if isinstance(v, tuple) else v for k, v in resolved.items()}


def code_fingerprint() -> str:
    """A hash of quadtrack's Python sources: a cell computed by other code is computed again
    (the version alone does not change while a checkout is edited)."""
    digest = hashlib.sha256()
    package = Path(quadtrack.__file__).parent
    for file in sorted(package.rglob("*.py")):
        digest.update(file.relative_to(package).as_posix().encode())
        digest.update(file.read_bytes())
    return digest.hexdigest()[:16]


def _digest(data: Any) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def _check(chosen: tuple[str, ...], montecarlo: int | None, budget: Budget | None) -> None:
    if not chosen:
        raise ConfigurationError("--controllers: give at least one controller name")
    allowed = tuple(controllers.REGISTRY)
    for name in chosen:
        if name not in allowed:
            raise ConfigurationError(f"unknown controller {name!r}; allowed: {', '.join(allowed)}")
    if montecarlo is not None and (
        isinstance(montecarlo, bool) or not isinstance(montecarlo, int) or montecarlo < 1
    ):
        raise ParameterError(f"montecarlo must be an integer >= 1, got {montecarlo!r}")
    if budget is not None:
        from quadtrack.tuning import check_seed

        check_seed(budget.seed)
        per = budget.trials_per_dimension
        if isinstance(per, bool) or not isinstance(per, int) or per < 1:
            raise ParameterError(f"trials_per_dimension must be an integer >= 1, got {per!r}")
        for name, value, known in (("objective", budget.objective, OBJECTIVES),
                                   ("sampler", budget.sampler, SAMPLERS)):  # fmt: skip
            if value not in known:
                raise ConfigurationError(f"unknown {name} {value!r}; allowed: {', '.join(known)}")


class _Tuner:
    """Tunes each (scenario, controller) once per comparison with the shared budget; the
    outcome is kept in the study folder so that a rerun does not repeat even the report."""

    def __init__(self, directory: Path, budget: Budget) -> None:
        self.root = directory / "tuning" / budget.slug
        self.budget = budget
        self.found: dict[str, dict[str, Any]] = {}

    def gains(self, scenario: Scenario, scenario_hash: str, controller: str) -> dict[str, Any]:
        key = f"{scenario.name} | {controller}"
        if key in self.found:
            return dict(self.found[key]["gains"])
        folder = self.root / _slug(scenario.name) / _slug(controller)
        identity = {
            "scenario_sha256": scenario_hash,
            "controller": controller,
            "budget": self.budget.as_dict(),
            "quadtrack": quadtrack.__version__,
            "code": code_fingerprint(),
        }
        kept = _read(folder / "tuned.json")
        from quadtrack import tuning

        try:
            dimensions = len(tuning.search_space(scenario, controller))
        except ConfigurationError:  # nothing to tune: its tuned cells run its defaults
            kept = {"identity": identity, "dimensions": 0, "trials": 0, "objective": None,
                    "default_value": None, "best_value": None, "first_better_trial": None,
                    "seconds": 0.0, "gains": dict(scenario.gains.get(controller, {})),
                    "note": "nothing to tune: the defaults"}  # fmt: skip
        if kept is None or kept.get("identity") != identity:
            started = time.perf_counter()
            outcome = tuning.tune(
                scenario, controller, folder, trials=self.budget.trials(dimensions),
                objective=self.budget.objective_for(scenario), sampler=self.budget.sampler,
                seed=self.budget.seed,
            )  # fmt: skip
            kept = {
                "identity": identity,
                "dimensions": dimensions,
                "trials": outcome.trials,
                "objective": self.budget.objective_for(scenario),
                "default_value": outcome.default_value,
                "best_value": outcome.best_value,
                "first_better_trial": outcome.first_better_trial,
                "gains": {
                    k: list(v) if isinstance(v, tuple) else v for k, v in outcome.best_gains.items()
                },
                "seconds": time.perf_counter() - started,
            }
            write_json(folder / "tuned.json", kept)
        self.found[key] = kept
        return dict(kept["gains"])


def _read(path: Path) -> dict[str, Any] | None:
    """A JSON file written by this module, or None if absent or unreadable (then redone)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def _campaign(
    directory: Path, scenario: Scenario, controller: str, kind: str, gains_hash: str, n: int
) -> dict[str, Any]:
    """The Monte Carlo numbers of one controller on every case of ``scenario``."""
    from quadtrack import montecarlo

    folder = (
        directory / "montecarlo" / kind / _slug(scenario.name) / f"{_slug(controller)}-{gains_hash}"
    )
    campaign = montecarlo.run_campaign(scenario, folder, n=n, controllers=(controller,))
    rows = montecarlo.read_rows(folder)
    data = {name: rows.column(name).to_numpy(zero_copy_only=False) for name in rows.column_names}
    out = {}
    for case in scenario.cases:
        label = f"{controller} | {case.name}"
        entry = campaign.summary[label]
        mine = data["case"] == case.name
        completed = data["status"][mine] == "completed"
        worst = np.where(completed, 0.0, np.inf)
        for signal in metrics.SIGNAL_INDEX:
            over = data[f"{signal}_overshoot_pct"][mine].astype(float)
            if not np.isfinite(over).any():
                continue  # this signal has no step to measure in any run
            times = data[f"{signal}_settling_time_s"][mine].astype(float)
            worst = np.fmax(worst, np.where(np.isfinite(times), times, np.inf))
        # Observed values, not interpolations (which would be undefined next to inf).
        settling: float | None = float(np.percentile(worst, 95, method="inverted_cdf"))
        tracking = None
        if scenario.is_tracking:  # settling to the path's last point says nothing here
            rms = data["tracking_rms_position_error_m"][mine].astype(float)  # NaN: failed
            off = np.where(completed & np.isfinite(rms), rms, np.inf)
            settling, tracking = None, float(np.percentile(off, 95, method="inverted_cdf"))
        out[case.name] = {
            "runs": entry["runs"],
            "status": entry["status"],
            "events": entry["events"],
            "success_rate": entry["success_rate"],
            "success": entry.get("success"),
            "settling_p95_s": settling,
            "tracking_rms_p95_m": tracking,
            "folder": str(folder),
        }
    return out


def _cell(scenario: Scenario, case: int, controller: str, gains: dict[str, Any]) -> dict[str, Any]:
    """Simulate one cell (one run, as ``quadtrack run`` does) and reduce it."""
    chosen = scenario.cases[case]
    with_gains = dataclasses.replace(scenario, gains={**scenario.gains, controller: gains})
    started = time.perf_counter()
    result = with_gains.run(controller, chosen)
    status = result.statuses()[0]
    cell: dict[str, Any] = {
        "status": status.name.lower(),
        "message": result.message(),
        "t_end_s": float(result.t_end),
        "events": [e.label for e, _ in result.run_events()],
        "event_times_s": {e.label: t for e, t in result.run_events()},
    }
    if status is Status.COMPLETED:
        cell.update(cell_metrics(result, scenario, controller))
    else:
        cell.update({"signals": None, "tracking": None, "values": dict.fromkeys(METRIC_KEYS),
                     "success": False, "failure": cell["message"]})  # fmt: skip
    cell["seconds"] = time.perf_counter() - started
    return cell


def _not_applicable(
    scenario: Scenario, case: int, controller: str, kind: str, reason: str
) -> dict[str, Any]:
    """The cell of a controller that cannot do the scenario's task (:func:`applicability`)."""
    return {"scenario": scenario.name, "case": scenario.cases[case].name,
            "controller": controller, "kind": kind, "status": NOT_APPLICABLE, "message": reason,
            "events": [], "event_times_s": {}, "signals": None, "tracking": None,
            "values": dict.fromkeys(METRIC_KEYS), "success": False, "failure": reason,
            "seconds": 0.0}  # fmt: skip


def cell_path(directory: Path, kind: str, scenario: str, case: str, controller: str) -> Path:
    """Where one cell's file is."""
    return directory / "cells" / kind / _slug(scenario) / f"{_slug(case)}.{_slug(controller)}.json"


def compare(
    chosen_scenarios: list[Scenario],
    directory: str | Path,
    *,
    controllers_: tuple[str, ...] | None = None,
    tuned: bool = False,
    budget: Budget | None = None,
    montecarlo: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Comparison:
    """Compute (or read back) every cell of a comparison; see the module docstring.

    Parameters
    ----------
    chosen_scenarios : list of Scenario
        The scenarios, each with a distinct ``name``.
    directory : path
        The comparison's folder; the same folder resumes.
    controllers_ : tuple of str, optional
        Controller names; default every name of :data:`quadtrack.controllers.REGISTRY`.
    tuned : bool
        Also run each controller with gains tuned by ``budget`` (the same for every one).
    budget : Budget, optional
        The search of ``tuned``; default :class:`Budget()`.
    montecarlo : int, optional
        Runs of a robustness campaign per cell (success rate, 95th percentile).
    progress : callable, optional
        Called as ``progress(cells_done, cells_total)`` after each cell, read back or computed.

    Returns
    -------
    Comparison
    """
    started = time.perf_counter()
    chosen = (
        tuple(controllers.REGISTRY) if controllers_ is None else tuple(dict.fromkeys(controllers_))
    )
    budget = (budget or Budget()) if tuned else None
    _check(chosen, montecarlo, budget)
    if tuned:  # refused before any cell is computed, not after the default ones
        require("optuna", "tune")
    if montecarlo is not None:
        require("pyarrow", "mc")
    names = [s.name for s in chosen_scenarios]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ConfigurationError(
            f"--scenarios: two scenarios are named {twice[0]!r}; give each file its own name"
        )
    if not chosen_scenarios:
        raise ConfigurationError("--scenarios: give at least one scenario")
    out = Path(directory)
    kinds = KINDS if tuned else KINDS[:1]
    tuner = _Tuner(out, budget) if budget is not None else None
    plan = [
        (kind, s, k, c)
        for kind in kinds
        for s in chosen_scenarios
        for c in chosen
        for k in range(len(s.cases))
    ]
    hashes = {s.name: hashlib.sha256(s.text.encode()).hexdigest() for s in chosen_scenarios}
    code = code_fingerprint()
    comparison = Comparison(
        out,
        [{"name": s.name, "title": s.title, "cases": [c.name for c in s.cases],
          "tracking": s.is_tracking, "source": s.source} for s in chosen_scenarios],
        chosen, kinds, budget, montecarlo, [],
    )  # fmt: skip
    campaigns: dict[tuple[str, str, str], dict[str, Any]] = {}
    reasons = {(s.name, c): applicability(s, c) for s in chosen_scenarios for c in chosen}
    for done, (kind, scenario, case, controller) in enumerate(plan, start=1):
        reason = reasons[(scenario.name, controller)]
        if reason is not None:  # listed, never run nor ranked
            comparison.cells.append(_not_applicable(scenario, case, controller, kind, reason))
            if progress is not None:
                progress(done, len(plan))
            continue
        if kind == "tuned" and tuner is not None:
            overrides = tuner.gains(scenario, hashes[scenario.name], controller)
        else:
            overrides = dict(scenario.gains.get(controller, {}))
        gains = _gains(controller, overrides)
        case_name = scenario.cases[case].name
        identity = {
            "format": FORMAT,
            "quadtrack": quadtrack.__version__,
            "code": code,
            "scenario_sha256": hashes[scenario.name],
            "case": case_name,
            "controller": controller,
            "kind": kind,
            "gains": gains,
            "montecarlo": montecarlo,
        }
        path = cell_path(out, kind, scenario.name, case_name, controller)
        kept = _read(path)
        if kept is not None and kept.get("identity") == identity:
            cell = kept
            comparison.cells_reused += 1
        else:
            cell = {"identity": identity, "scenario": scenario.name, "case": case_name,
                    "controller": controller, "kind": kind}  # fmt: skip
            cell.update(_cell(scenario, case, controller, overrides))
            if montecarlo is not None:
                key = (kind, scenario.name, controller)
                if key not in campaigns:
                    with_gains = dataclasses.replace(
                        scenario, gains={**scenario.gains, controller: overrides}
                    )
                    campaigns[key] = _campaign(
                        out, with_gains, controller, kind, _digest(gains), montecarlo
                    )
                mc = campaigns[key][case_name]
                cell["montecarlo"] = mc
                cell["values"]["mc_success_pct"] = 100.0 * mc["success_rate"]
                cell["values"]["mc_settling_p95_s"] = mc["settling_p95_s"]
                cell["values"]["mc_tracking_p95_m"] = mc["tracking_rms_p95_m"]
            write_json(path, _json_ready(cell))
            cell = _read(path) or cell
            comparison.cells_run += 1
        comparison.cells.append(cell)
        if progress is not None:
            progress(done, len(plan))
    if tuner is not None:
        comparison.tuning = tuner.found
    comparison.seconds = time.perf_counter() - started
    return comparison


def _json_ready(value: Any) -> Any:
    """``value`` with infinities as the string ``"inf"`` (JSON has none; read back by
    :func:`number`)."""
    if isinstance(value, float) and np.isinf(value):
        return "inf" if value > 0 else "-inf"
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_ready(v) for v in value]
    return value


def number(value: Any) -> float | None:
    """A metric value of a cell file as a float (``"inf"`` -> inf), None where it has none."""
    if value is None:
        return None
    return float(value)


__all__ = [
    "KINDS",
    "METRICS",
    "Budget",
    "Comparison",
    "ConfigurationError",
    "Metric",
    "cell_metrics",
    "cell_path",
    "compare",
    "number",
]
