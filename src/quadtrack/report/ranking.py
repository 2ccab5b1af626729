"""How a leaderboard ranks its cells (:mod:`quadtrack.compare`), and how it prints a value.

Controllers are ranked per metric within each table (one case of one scenario, one gain set),
and a rank is earned by doing the task first: ranking is lexicographic, first whether the cell
did the scenario's task (:func:`quadtrack.compare.task_outcome`: completed, and every signal
that moves settled, or on a path within its tolerance), then the metric. So a cell that failed
ranks after every cell that succeeded, on every metric, and keeps its row and its status; a run
that ended early, with no numbers, ranks last. A controller that does not control a signal the
scenario commands is listed as "not applicable" and never ranked. 1 is best, equal values share
a rank and the next rank counts them (1, 1, 3); values are compared as printed (three
significant figures, on the metric's own resolution: below it a value prints as "< resolution"
and counts as 0). A metric on which every cell that did the task ties gives none of them a
rank, and the table says so. There is no overall score: :func:`first_places` only counts, per
metric, the tables a controller ranks first in having done the task.
"""

from __future__ import annotations

import math
from typing import Any

from quadtrack.compare import METRICS, NOT_APPLICABLE, Comparison, Metric, number

TIE = "tie"  # what a rank reads when every cell that did the task ties on the metric


def fmt(value: float | None, metric: Metric | None = None) -> str:
    """A value as the tables print it: three significant figures (``< resolution`` below the
    metric's resolution), ``not settled`` for an infinite settling time, ``—`` where the
    metric does not apply."""
    if value is None:
        return "—"
    if math.isinf(value):  # a settling time that never came, or a run that failed
        return "not settled" if metric is None or "settling" in metric.key else "failed runs"
    if value == 0.0:
        return "0"
    resolution = 1e-6 if metric is None else metric.resolution
    if abs(value) < resolution:
        return f"< {resolution:g}"
    return f"{value:.3g}"


def _as_printed(value: float, resolution: float) -> float:
    """The value :func:`fmt` prints: 0 below ``resolution``, else on its grid to three
    significant figures."""
    if math.isinf(value):
        return value
    if abs(value) < resolution:
        return 0.0
    return float(f"{round(value / resolution) * resolution:.3g}")


def rank(
    values: dict[str, float | None],
    higher_is_better: bool = False,
    resolution: float = 1e-6,
    succeeded: dict[str, bool] | None = None,
) -> dict[str, int | None]:
    """Competition ranks (1 best; ties share a rank), the task first, then the value.

    Parameters
    ----------
    values : dict
        Controller -> value, None where the cell has none.
    higher_is_better : bool
        Whether a larger value is better.
    resolution : float
        The metric's resolution (:attr:`quadtrack.compare.Metric.resolution`).
    succeeded : dict, optional
        Controller -> whether its cell did the task; default: every one did.

    Returns
    -------
    dict
        Controller -> rank. Cells that did the task come first, by value; then the failed
        cells with a value, by value; then the failed cells without one (runs that ended
        early), sharing the last rank. None for a cell that did the task but has no value,
        and for every cell when none has a value.
    """
    done = succeeded or dict.fromkeys(values, True)
    if all(v is None for v in values.values()):
        return dict.fromkeys(values)
    sign = -1.0 if higher_is_better else 1.0
    keys = {
        k: (0 if done[k] else 1, 0, sign * _as_printed(v, resolution))
        if v is not None
        else (1, 1, 0.0)
        for k, v in values.items()
        if v is not None or not done[k]
    }
    return {
        k: None if k not in keys else 1 + sum(o < keys[k] for o in keys.values()) for k in values
    }


def rows(comparison: Comparison) -> list[dict[str, Any]]:
    """One row per cell with its values, whether it did the task, and its ranks in its table
    (``ties``: the metrics on which every cell that did the task ties)."""
    out = []
    for cell in comparison.cells:
        out.append({
            "scenario": cell["scenario"],
            "case": cell["case"],
            "kind": cell["kind"],
            "controller": cell["controller"],
            "status": cell["status"],
            "message": cell["message"],
            "success": bool(cell.get("success")),
            "failure": cell.get("failure"),
            "events": list(cell["events"]),
            "values": {k: number(cell["values"].get(k)) for k in (m.key for m in METRICS)},
            "ranks": {},
            "seconds": cell["seconds"],
        })  # fmt: skip
    for table in tables(out):
        ranked = [r for r in table if r["status"] != NOT_APPLICABLE]
        for r in table:
            r["ties"] = []
            r["ranks"] = {m.key: None for m in METRICS}
        for metric in (m for m in METRICS if m.ranked):
            got = rank({r["controller"]: r["values"][metric.key] for r in ranked},
                       metric.higher_is_better, metric.resolution,
                       {r["controller"]: r["success"] for r in ranked})  # fmt: skip
            winners = [r for r in ranked if r["success"] and got[r["controller"]] is not None]
            tied = len(winners) >= 2 and all(got[r["controller"]] == 1 for r in winners)
            for r in ranked:
                r["ranks"][metric.key] = None if tied and r in winners else got[r["controller"]]
                if tied:
                    r["ties"].append(metric.key)
    return out


def tables(all_rows: list[dict[str, Any]]) -> list[list[dict[str, Any]]]:
    """The rows grouped by table (kind, scenario, case), in the comparison's order."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in all_rows:
        groups.setdefault((r["kind"], r["scenario"], r["case"]), []).append(r)
    return list(groups.values())


def first_places(all_rows: list[dict[str, Any]], kind: str) -> dict[str, dict[str, int]]:
    """Per controller and metric: in how many tables of ``kind`` it ranks first having done
    the task (a failed cell can rank 1 only in a table where no cell succeeded: it never
    counts)."""
    out: dict[str, dict[str, int]] = {}
    for r in all_rows:
        if r["kind"] != kind:
            continue
        counts = out.setdefault(r["controller"], {})
        for key, got in r["ranks"].items():
            counts[key] = counts.get(key, 0) + (got == 1 and r["success"])
    return out
