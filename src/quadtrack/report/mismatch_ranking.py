"""The model-mismatch verdicts: each controller's change from the Euler to the rigid-body run,
which controllers degrade most and least in a scenario (changes within a floor are ties), and
over all scenarios."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from quadtrack.report.formatting import _fmt, _label, _signed


def relative_increase(euler: Mapping[str, Any], rigid: Mapping[str, Any], key: str) -> float | None:
    """(rigid − Euler) / Euler of metric ``key``: the table's relative change of one row.

    ``None`` (not ranked) where the Euler run gives no positive value to compare with;
    ``inf`` where the rigid-body run does not complete or never settles. The verdict ranks the
    absolute change instead (:func:`row_change`): divided by an Euler value near zero, a
    change the delay alone explains would look like thousands of percent.
    """
    base = None if euler["metrics"] is None else euler["metrics"].get(key)
    if base is None or not math.isfinite(float(base)) or float(base) <= 0.0:
        return None
    value = None if rigid["metrics"] is None else rigid["metrics"].get(key)
    if value is None or not math.isfinite(float(value)):
        return math.inf
    return (float(value) - float(base)) / float(base)


def row_score(row: Mapping[str, Any]) -> float | None:
    """A stored row's :func:`relative_increase` (JSON holds no infinity: ``rigid_fails``)."""
    if not row["ranked"]:
        return None
    return math.inf if row["rigid_fails"] else float(row["relative_increase"])


def row_change(row: Mapping[str, Any]) -> float | None:
    """A stored row's change of the main metric, rigid body − Euler, as the verdict ranks it.

    ``None`` (not ranked) where the Euler run gives no value; ``inf`` where the rigid-body run
    does not complete or never settles.
    """
    if not row["ranked"]:
        return None
    return math.inf if row["rigid_fails"] else float(row["main_change"])


@dataclass(frozen=True)
class Floor:
    """The change of a scenario's main metric below which two controllers count as equal."""

    value: float  # in the main metric's unit
    unit: str
    basis: str  # where the value comes from, in words


@dataclass(frozen=True)
class Ranking:
    """Which controllers degrade most and which least, by the section's rule."""

    worst: list[str]
    least: list[str]
    text: str


def _names(items: list[str]) -> str:
    labels = [_label(c) for c in items]
    if len(labels) < 2:
        return labels[0] if labels else "none"
    return f"{', '.join(labels[:-1])} and {labels[-1]}"


def _changes_text(items: list[str], changes: Mapping[str, float], unit: str) -> str:
    return _names([f"{_label(c)} ({_signed(changes[c])} {unit})" for c in items])


def scenario_ranking(
    changes: Mapping[str, float | None],
    metric: str,
    floor: Floor,
    flown: Mapping[str, float] | None = None,
) -> Ranking:
    """The verdict of one scenario from each controller's change (:func:`row_change`).

    Two changes of ``metric`` differ where they are more than ``floor`` apart. Degrades most:
    the controllers whose change is within the floor of the largest and more than the floor
    above the smallest; degrades least: those within the floor of the smallest and more than
    the floor below the largest; no controller differs where the largest and the smallest are
    within the floor. A rigid-body run that fails counts as an unbounded change: of several
    that fail, the one that ends first (``flown``: the time each rigid-body run lasted [s])
    degrades most, ties all named, and degrades least is found among the runs that complete.
    A controller without a change is not ranked.
    """
    ranked = {c: s for c, s in changes.items() if s is not None}
    unranked = [c for c, s in changes.items() if s is None]
    unit = floor.unit
    rule = (
        f"rule: the change of the {metric} from the Euler to the rigid-body run; two changes "
        f"differ only where more than the floor of {_fmt(floor.value)} {unit} apart "
        f"({floor.basis}); a rigid-body run that fails (does not complete, or never settles) "
        "counts as unbounded, and of several failing the first to end degrades most"
    )
    tail = f"; not ranked (no Euler value to compare with): {_names(unranked)}" if unranked else ""
    if not ranked:
        return Ranking([], [], f"No controller can be ranked ({rule}): no Euler run to compare.")
    finite = {c: s for c, s in ranked.items() if math.isfinite(s)}
    failed = [c for c in ranked if c not in finite]
    if failed:
        lasted = flown or {}
        first = min(lasted.get(c, 0.0) for c in failed)
        worst = [c for c in failed if lasted.get(c, 0.0) == first]
        how = f"fails: ends first, after {_fmt(first)} s" if first > 0 else "fails"
        text = f"Degrades most ({rule}): {_names(worst)} ({how})"
        if len(failed) > len(worst):
            text += f"; failing too: {_names([c for c in failed if c not in worst])}"
        least = [c for c, s in finite.items() if s <= min(finite.values()) + floor.value]
        if least:
            text += f"; degrades least: {_changes_text(least, finite, unit)}"
        else:
            text += "; none degrades least: every ranked rigid-body run fails"
        return Ranking(worst, least, text + tail + ".")
    high, low = max(finite.values()), min(finite.values())
    if high - low <= floor.value:
        order = sorted(finite, key=lambda c: finite[c])
        return Ranking(
            [],
            [],
            f"No controller differs ({rule}): every change lies within the floor of every "
            f"other, from {_changes_text(order[:1], finite, unit)} to "
            f"{_changes_text(order[-1:], finite, unit)}{tail}.",
        )
    worst = [c for c, s in finite.items() if s >= high - floor.value and s > low + floor.value]
    least = [c for c, s in finite.items() if s <= low + floor.value and s < high - floor.value]
    text = (
        f"Degrades most ({rule}): {_changes_text(worst, finite, unit)}; degrades least: "
        f"{_changes_text(least, finite, unit)}"
    )
    return Ranking(worst, least, text + tail + ".")


def overall_ranking(
    per_scenario: Mapping[str, tuple[Mapping[str, float | None], Ranking]],
) -> Ranking:
    """The verdict over all scenarios, from each scenario's changes and verdict.

    Degrades most: the controller whose rigid-body runs fail in the most scenarios, ties broken
    by the most scenarios whose verdict names it degrading most less those naming it degrading
    least. Degrades least: the fewest failures, ties broken by the same count, lowest first.
    No controller differs where every controller has the same failures and count.
    """
    names = list(dict.fromkeys(c for changes, _ in per_scenario.values() for c in changes))
    stats: dict[str, tuple[int, int, int, int]] = {}
    for c in names:
        scored = [
            (changes[c], r) for changes, r in per_scenario.values() if changes.get(c) is not None
        ]
        fails = sum(1 for v, _ in scored if v is not None and math.isinf(v))
        named_most = sum(1 for _, r in scored if c in r.worst)
        named_least = sum(1 for _, r in scored if c in r.least)
        stats[c] = (fails, len(scored), named_most, named_least)
    ranked = {c: s for c, s in stats.items() if s[1] > 0}
    rule = (
        "rule: most scenarios whose rigid-body run fails, then the most scenarios whose verdict "
        "names it degrading most less those naming it degrading least; degrades least: the "
        "fewest failures, then the lowest such count"
    )
    if not ranked:
        return Ranking([], [], f"Overall ({rule}): no controller can be ranked.")

    def key(c: str) -> tuple[int, int]:
        fails, _, most, least = ranked[c]
        return fails, most - least

    def said(c: str) -> str:
        fails, n, most, least = ranked[c]
        return (
            f"{_label(c)} (fails in {fails} of {n} ranked scenarios; named degrading most in "
            f"{most}, least in {least})"
        )

    top, bottom = max(key(c) for c in ranked), min(key(c) for c in ranked)
    if top == bottom:
        return Ranking(
            [],
            [],
            f"Overall ({rule}): no controller differs: {' and '.join(said(c) for c in ranked)}.",
        )
    worst = [c for c in ranked if key(c) == top]
    least = [c for c in ranked if key(c) == bottom]
    return Ranking(
        worst,
        least,
        f"Overall ({rule}): degrades most {' and '.join(said(c) for c in worst)}; degrades "
        f"least {' and '.join(said(c) for c in least)}.",
    )
