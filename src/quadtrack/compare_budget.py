"""The one search every controller of a ``tuned`` comparison is tuned by, and its outcomes.

A :class:`Budget` fixes the sampler, seed and objective, and gives each controller trials in
proportion to the gains it searches, so that no controller is compared at gains tuned harder
than another's. :class:`Tuner` runs that search once per scenario and controller
(:func:`quadtrack.tuning.tune`, from the defaults) and keeps the outcome in the comparison's
``tuning/`` folder, so that a rerun with the same inputs tunes nothing again.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import quadtrack
from quadtrack.compare_store import code_fingerprint, file_name, read_kept
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.io import write_json
from quadtrack.objectives import OBJECTIVES, SAMPLERS

if TYPE_CHECKING:
    from quadtrack.scenarios import Scenario

PATH_OBJECTIVE = "tracking"  # what a path scenario is tuned on, where tuning offers it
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
        return file_name(
            f"{self.objective}-{self.sampler}-{self.trials_per_dimension}perdim-seed{self.seed}"
        )

    def check(self) -> None:
        """Refuse a seed the samplers cannot take, a count of trials below 1, and an unknown
        objective or sampler."""
        from quadtrack.tuning import check_seed

        check_seed(self.seed)
        per = self.trials_per_dimension
        if isinstance(per, bool) or not isinstance(per, int) or per < 1:
            raise ParameterError(f"trials_per_dimension must be an integer >= 1, got {per!r}")
        for name, value, known in (("objective", self.objective, OBJECTIVES),
                                   ("sampler", self.sampler, SAMPLERS)):  # fmt: skip
            if value not in known:
                raise ConfigurationError(f"unknown {name} {value!r}; allowed: {', '.join(known)}")


class Tuner:
    """Tunes each (scenario, controller) once per comparison with the shared budget; the
    outcome is kept in the study folder so that a rerun does not repeat even the report."""

    def __init__(self, directory: Path, budget: Budget) -> None:
        self.root = directory / "tuning" / budget.slug
        self.budget = budget
        self.found: dict[str, dict[str, Any]] = {}

    def gains(self, scenario: Scenario, scenario_hash: str, controller: str) -> dict[str, Any]:
        """The gain overrides of ``controller``'s tuned cells on ``scenario`` (whose file hashes
        to ``scenario_hash``): tuned now, or read back where the study's inputs are unchanged."""
        key = f"{scenario.name} | {controller}"
        if key in self.found:
            return dict(self.found[key]["gains"])
        folder = self.root / file_name(scenario.name) / file_name(controller)
        identity = {
            "scenario_sha256": scenario_hash,
            "controller": controller,
            "budget": self.budget.as_dict(),
            "quadtrack": quadtrack.__version__,
            "code": code_fingerprint(),
        }
        kept = read_kept(folder / "tuned.json")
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
