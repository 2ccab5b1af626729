"""A sweep's points, each a scenario, and their cells (:func:`quadtrack.compare.compare`).

The points are the product of the axes' values, the first axis varying slowest. Each point is
the scenario's TOML document with every axis' value set (:func:`quadtrack.sweep.axes.apply`),
validated by :func:`quadtrack.scenarios.parse` as a file would be, before any cell runs. A point
is named ``SCENARIO[KEY=VALUE, …]`` and its text (what identifies its cells) is the file's text
with the values it sets appended as comments, so a cell is read back only for the same file and
the same values.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import math
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from quadtrack.errors import ConfigurationError, ParameterError, QuadtrackError, ScenarioError
from quadtrack.sweep.axes import Axis, apply, literal

if TYPE_CHECKING:
    from quadtrack.compare import Budget, Comparison
    from quadtrack.scenarios import Scenario

POINT_LIMIT = 1000  # points of one sweep (the product of its axes)
AGAINST = ("value", "peak-speed")  # what the figures' x axis is
SPEED_SAMPLES = 200_001  # samples of a path's speed: 200 s at 1 ms, a bounded memory beyond


@dataclass(frozen=True)
class Point:
    """One point of a sweep: the values it sets and the scenario they make."""

    values: tuple[tuple[str, Any], ...]  # (key, value), in the axes' order
    scenario: Scenario

    @property
    def label(self) -> str:
        """``KEY=VALUE, …`` as the tables print it."""
        return ", ".join(f"{k}={literal(v)}" for k, v in self.values)


@dataclass
class Sweep:
    """What :func:`run` computed: its points and the comparison of their cells."""

    name: str  # the study's name, or the scenario's
    base: Scenario  # the scenario swept, as its file reads
    axes: tuple[Axis, ...]
    points: list[Point]
    against: str  # AGAINST
    comparison: Comparison
    peak_speeds: dict[str, float]  # point scenario name -> the path's peak speed [m/s]

    @property
    def directory(self) -> Path:
        return self.comparison.directory


def points(base: Scenario, axes: Sequence[Axis]) -> list[Point]:
    """Every point of the sweep of ``base`` over ``axes``, each validated.

    Raises
    ------
    ConfigurationError
        No axis, an axis given twice, too many points, a key that runs through a value.
    ScenarioError
        ``--set KEY=VALUE, …: FILE: …``: the scenario refuses a point (the scenario's message:
        an unknown key, a wrong type, a value out of range).
    """
    if not axes:
        raise ConfigurationError("--set: give at least one KEY=VALUES to sweep")
    keys = [a.key for a in axes]
    for key in keys:
        if keys.count(key) > 1:
            raise ConfigurationError(
                f"--set {key}: given twice; give each key once, its values in one list"
            )
    count = math.prod(len(a.values) for a in axes)
    if count > POINT_LIMIT:
        raise ParameterError(
            f"--set: the sweep has {count} points (the product of the --set lists), more than "
            f"{POINT_LIMIT}"
        )
    document = tomllib.loads(base.text)
    out = []
    for combination in itertools.product(*(a.values for a in axes)):
        values = tuple(zip(keys, combination, strict=True))
        out.append(Point(values, _point_scenario(base, document, values)))
    return out


def _point_scenario(
    base: Scenario, document: dict[str, Any], values: tuple[tuple[str, Any], ...]
) -> Scenario:
    from quadtrack import scenarios

    data = copy.deepcopy(document)
    for key, value in values:
        apply(data, key, value)
    label = ", ".join(f"{k}={literal(v)}" for k, v in values)
    try:
        parsed = scenarios.parse(data, base.source)
    except QuadtrackError as error:
        raise ScenarioError(f"--set {label}: {error}") from None
    set_lines = "".join(f"# {k} = {literal(v)}\n" for k, v in values)
    return dataclasses.replace(
        parsed,
        custom={**parsed.custom, **base.custom},  # the references of --controllers too
        name=f"{base.name}[{label}]",
        title=f"{parsed.title} ({label})",
        text=f"{base.text.rstrip()}\n\n# quadtrack sweep sets:\n{set_lines}",
    )


def peak_speed(scenario: Scenario) -> float | None:
    """The highest speed of a scenario's path over its run [m/s], None without a path.

    Sampled every millisecond over the run, at most :data:`SPEED_SAMPLES` times (a
    lemniscate's peak, through its centre at t = 0, is on the grid)."""
    from quadtrack.references import Trajectory

    if not isinstance(scenario.reference, Trajectory):
        return None
    samples = min(SPEED_SAMPLES, max(2, round(scenario.duration * 1000) + 1))
    times = np.linspace(0.0, scenario.duration, samples)
    velocity = scenario.reference.position(times)[:, 1]
    return float(np.max(np.linalg.norm(velocity, axis=1)))


def run(
    scenario: str | Scenario,
    axes: Sequence[Axis],
    directory: str | Path,
    *,
    name: str | None = None,
    controllers_: tuple[str, ...] | None = None,
    tuned: bool = False,
    budget: Budget | None = None,
    montecarlo: int | None = None,
    against: str = "value",
    cells_progress: Callable[[int, int, int], None] | None = None,
) -> Sweep:
    """Compute (or read back) every cell of a sweep: each point x controller x case (x gain set).

    Parameters
    ----------
    scenario : str or Scenario
        A built-in name or a file (:func:`quadtrack.scenarios.load`), or a loaded scenario.
    axes : sequence of Axis
        The swept keys; the points are their product, the first varying slowest.
    directory : path
        The sweep's folder (its cells as ``quadtrack compare`` keeps them); the same resumes.
    name : str, optional
        What the sweep is called (a study's name); default the scenario's.
    controllers_ : tuple of str, optional
        Default: the scenario's ``controllers``.
    tuned, budget, montecarlo :
        As :func:`quadtrack.compare.compare` takes them (per point).
    against : str
        The figures' x axis (:data:`AGAINST`): the first key's ``value``, or the path's
        ``peak-speed`` (a scenario with a ``[path]`` only).
    cells_progress : callable, optional
        Called as ``cells_progress(done, total, read_back)`` after each cell.

    Returns
    -------
    Sweep
    """
    from quadtrack import compare, scenarios

    base = scenarios.load(scenario) if isinstance(scenario, str) else scenario
    if against not in AGAINST:
        raise ConfigurationError(f"--against: got {against!r}; allowed: {', '.join(AGAINST)}")
    if against == "peak-speed" and not base.is_tracking:
        raise ConfigurationError(
            f"--against peak-speed: scenario {base.name!r} flies no [path], so it has no peak "
            "speed; plot against the swept value"
        )
    base, names = base.adopting(controllers_ or base.controllers)
    chosen = points(base, axes)
    comparison = compare.compare(
        [p.scenario for p in chosen], directory,
        controllers_=names, tuned=tuned, budget=budget,
        montecarlo=montecarlo, cells_progress=cells_progress,
    )  # fmt: skip
    speeds = {p.scenario.name: peak_speed(p.scenario) for p in chosen}
    return Sweep(
        name or base.name, base, tuple(axes), chosen, against, comparison,
        {k: v for k, v in speeds.items() if v is not None},
    )  # fmt: skip
