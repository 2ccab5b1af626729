"""Every controller on every scenario: the cells of a leaderboard, computed once and kept.

A comparison runs each compiled law (:data:`quadtrack.controllers.LAWS`, or chosen controllers)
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

What a cell measures is said in :mod:`quadtrack.compare_metrics`, the shared tuning search in
:mod:`quadtrack.compare_budget`, and how the folder's files are named, written and read back in
:mod:`quadtrack.compare_store`. :mod:`quadtrack.report.leaderboard` turns the cells into the
leaderboard files; the command-line ``quadtrack compare`` is both.
"""

from __future__ import annotations

import dataclasses
import hashlib
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import quadtrack
from quadtrack import controllers, metrics
from quadtrack._extras import require
from quadtrack.compare_budget import TRIALS_PER_DIMENSION, Budget, Tuner
from quadtrack.compare_metrics import (
    METRIC_KEYS,
    METRICS,
    Metric,
    applicability,
    cell_metrics,
    compute_values,
    task_outcome,
)
from quadtrack.compare_store import (
    cell_path,
    code_fingerprint,
    data_digest,
    file_name,
    json_ready,
    number,
    read_kept,
)
from quadtrack.engine.result import Status
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.io import write_json

if TYPE_CHECKING:
    from quadtrack.scenarios import Scenario

FORMAT = "quadtrack-compare-1"
KINDS = ("default", "tuned")
NOT_APPLICABLE = "not_applicable"  # the status of a cell that is listed, never run
CONTROLLER_FALLBACK = "controller_fallback"  # the event of a Python controller's own events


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


def _gains(entry: controllers.Entry, overrides: dict[str, Any] | None) -> dict[str, Any]:
    """Every gain of ``entry``'s controller with ``overrides`` applied (JSON-ready); none for
    a controller without a gains dataclass."""
    if entry.gains is None:
        return {}
    resolved = dataclasses.asdict(entry.gains(**(overrides or {})))
    return {k: list(v) if isinstance(v, tuple) else v for k, v in resolved.items()}


def _check(
    chosen: tuple[str, ...], scenarios: list[Scenario], montecarlo: int | None,
    budget: Budget | None,
) -> None:  # fmt: skip
    if not chosen:
        raise ConfigurationError("--controllers: give at least one controller name")
    for name in chosen:
        for scenario in scenarios:
            scenario.entry(name)  # a name neither built in nor the scenario's: refused
    if montecarlo is not None and (
        isinstance(montecarlo, bool) or not isinstance(montecarlo, int) or montecarlo < 1
    ):
        raise ParameterError(f"montecarlo must be an integer >= 1, got {montecarlo!r}")
    if budget is not None:
        budget.check()


def _check_scenarios(chosen: list[Scenario]) -> None:
    names = [s.name for s in chosen]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ConfigurationError(
            f"--scenarios: two scenarios are named {twice[0]!r}; give each file its own name"
        )
    if not chosen:
        raise ConfigurationError("--scenarios: give at least one scenario")


def _campaign(
    directory: Path, scenario: Scenario, controller: str, kind: str, gains_hash: str, n: int
) -> dict[str, Any]:
    """The Monte Carlo numbers of one controller on every case of ``scenario``."""
    from quadtrack import montecarlo

    name = f"{file_name(controller)}-{gains_hash}"
    folder = directory / "montecarlo" / kind / file_name(scenario.name) / name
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
    fallbacks = result.metadata.get("controller_events", {})
    if fallbacks.get("count"):  # a Python controller's own (an MPC's failed solves)
        cell["events"].append(CONTROLLER_FALLBACK)
        first = fallbacks["first"][0] if fallbacks["first"] else {}
        cell["event_times_s"][CONTROLLER_FALLBACK] = first.get("t")
    if status is Status.COMPLETED:
        cell.update(cell_metrics(result, scenario, controller))
    else:
        values = {**dict.fromkeys(METRIC_KEYS), **compute_values(result)}
        cell.update({"signals": None, "tracking": None, "values": values,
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


class _Cells:
    """The cells of one comparison: each read back where its inputs are unchanged, computed
    otherwise; the tuned gains and the Monte Carlo campaigns they need are made once each."""

    def __init__(
        self, directory: Path, scenarios: list[Scenario], montecarlo: int | None,
        budget: Budget | None,
    ) -> None:  # fmt: skip
        self.directory = directory
        self.montecarlo = montecarlo
        self.tuner = Tuner(directory, budget) if budget is not None else None
        self.hashes = {s.name: hashlib.sha256(s.text.encode()).hexdigest() for s in scenarios}
        self.code = code_fingerprint()
        # (kind, scenario, controller) -> case -> the campaign's numbers (all cases at once)
        self.campaigns: dict[tuple[str, str, str], dict[str, Any]] = {}

    def get(
        self, kind: str, scenario: Scenario, case: int, controller: str
    ) -> tuple[dict[str, Any], bool]:
        """The cell of ``controller`` on case ``case`` of ``scenario`` with gains ``kind``, and
        whether it was computed now (False: read back from its file)."""
        if kind == "tuned" and self.tuner is not None:
            overrides = self.tuner.gains(scenario, self.hashes[scenario.name], controller)
        else:
            overrides = dict(scenario.gains.get(controller, {}))
        gains = _gains(scenario.entry(controller), overrides)
        case_name = scenario.cases[case].name
        identity = {
            "format": FORMAT,
            "quadtrack": quadtrack.__version__,
            "code": self.code,
            "scenario_sha256": self.hashes[scenario.name],
            "case": case_name,
            "controller": controller,
            "kind": kind,
            "gains": gains,
            "montecarlo": self.montecarlo,
        }
        path = cell_path(self.directory, kind, scenario.name, case_name, controller)
        kept = read_kept(path)
        if kept is not None and kept.get("identity") == identity:
            return kept, False
        cell: dict[str, Any] = {
            "identity": identity,
            "scenario": scenario.name,
            "case": case_name,
            "controller": controller,
            "kind": kind,
        }
        cell.update(_cell(scenario, case, controller, overrides))
        if self.montecarlo is not None:
            key = (kind, scenario.name, controller)
            if key not in self.campaigns:
                with_gains = dataclasses.replace(
                    scenario, gains={**scenario.gains, controller: overrides}
                )
                self.campaigns[key] = _campaign(
                    self.directory, with_gains, controller, kind, data_digest(gains),
                    self.montecarlo,
                )  # fmt: skip
            mc = self.campaigns[key][case_name]
            cell["montecarlo"] = mc
            cell["values"]["mc_success_pct"] = 100.0 * mc["success_rate"]
            cell["values"]["mc_settling_p95_s"] = mc["settling_p95_s"]
            cell["values"]["mc_tracking_p95_m"] = mc["tracking_rms_p95_m"]
        write_json(path, json_ready(cell))
        return read_kept(path) or cell, True


def _notify(
    progress: Callable[[int, int], None] | None,
    cells_progress: Callable[[int, int, int], None] | None,
    done: int, total: int, reused: int,
) -> None:  # fmt: skip
    """Call :func:`compare`'s progress callbacks after a cell."""
    if progress is not None:
        progress(done, total)
    if cells_progress is not None:
        cells_progress(done, total, reused)


def compare(
    chosen_scenarios: list[Scenario],
    directory: str | Path,
    *,
    controllers_: tuple[str, ...] | None = None,
    tuned: bool = False,
    budget: Budget | None = None,
    montecarlo: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    cells_progress: Callable[[int, int, int], None] | None = None,
) -> Comparison:
    """Compute (or read back) every cell of a comparison; see the module docstring.

    Parameters
    ----------
    chosen_scenarios : list of Scenario
        The scenarios, each with a distinct ``name``.
    directory : path
        The comparison's folder; the same folder resumes.
    controllers_ : tuple of str, optional
        Controller names, each built in (:data:`quadtrack.controllers.REGISTRY`) or known to
        every scenario (:meth:`Scenario.adopting`); default the compiled laws
        (:data:`quadtrack.controllers.LAWS`).
    tuned : bool
        Also run each controller with gains tuned by ``budget`` (the same for every one).
    budget : Budget, optional
        The search of ``tuned``; default :class:`Budget()`.
    montecarlo : int, optional
        Runs of a robustness campaign per cell (success rate, 95th percentile).
    progress, cells_progress : callable, optional
        Called after each cell, read back or computed: ``progress(cells_done, cells_total)``,
        ``cells_progress(cells_done, cells_total, cells_read_back)``.

    Returns
    -------
    Comparison
    """
    started = time.perf_counter()
    chosen = controllers.LAWS if controllers_ is None else tuple(dict.fromkeys(controllers_))
    budget = (budget or Budget()) if tuned else None
    _check(chosen, chosen_scenarios, montecarlo, budget)
    if tuned:  # refused before any cell is computed, not after the default ones
        require("optuna", "tune")
    if montecarlo is not None:
        require("pyarrow", "mc")
    _check_scenarios(chosen_scenarios)
    out = Path(directory)
    kinds = KINDS if tuned else KINDS[:1]
    comparison = Comparison(
        out,
        [{"name": s.name, "title": s.title, "cases": [c.name for c in s.cases],
          "tracking": s.is_tracking, "source": s.source} for s in chosen_scenarios],
        chosen, kinds, budget, montecarlo, [],
    )  # fmt: skip
    cells = _Cells(out, chosen_scenarios, montecarlo, budget)
    plan = [
        (kind, s, k, c)
        for kind in kinds
        for s in chosen_scenarios
        for c in chosen
        for k in range(len(s.cases))
    ]
    reasons = {(s.name, c): applicability(s, c) for s in chosen_scenarios for c in chosen}
    for done, (kind, scenario, case, controller) in enumerate(plan, start=1):
        reason = reasons[(scenario.name, controller)]
        if reason is not None:  # listed, never run nor ranked
            comparison.cells.append(_not_applicable(scenario, case, controller, kind, reason))
        else:
            cell, computed = cells.get(kind, scenario, case, controller)
            comparison.cells.append(cell)
            if computed:
                comparison.cells_run += 1
            else:
                comparison.cells_reused += 1
        _notify(progress, cells_progress, done, len(plan), comparison.cells_reused)
    if cells.tuner is not None:
        comparison.tuning = cells.tuner.found
    comparison.seconds = time.perf_counter() - started
    return comparison


__all__ = [
    "KINDS",
    "METRICS",
    "METRIC_KEYS",
    "NOT_APPLICABLE",
    "TRIALS_PER_DIMENSION",
    "Budget",
    "Comparison",
    "ConfigurationError",
    "Metric",
    "applicability",
    "cell_metrics",
    "cell_path",
    "compare",
    "number",
    "task_outcome",
]
