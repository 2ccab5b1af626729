"""The files of a sweep (:mod:`quadtrack.sweep`): ``sweep.csv``, ``sweep.json``, ``sweep.md`` and
one line figure per metric, ``figures/METRIC.png`` (and ``.svg``).

The cells are those of :func:`quadtrack.compare.compare` and are ranked as a leaderboard ranks
them (:func:`quadtrack.report.ranking.rows`: per metric among the controllers of one point, one
case and one gain set, the task first). A figure's x axis is the first swept key (or the path's
peak speed, ``against = "peak-speed"``); every other combination of the other keys' values, of
cases and of gain sets is a panel of its own (facets side by side, sharing the y axis), so that
no line mixes two of them.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import quadtrack
from quadtrack.compare import METRICS, NOT_APPLICABLE, Metric
from quadtrack.io import write_json, write_text
from quadtrack.report.ranking import TIE, fmt, rows
from quadtrack.report.sweep_figure import plot_metric
from quadtrack.sweep.axes import literal

if TYPE_CHECKING:
    from quadtrack.sweep import Sweep

FORMAT = "quadtrack-sweep-1"


def cells(sweep: Sweep) -> list[dict[str, Any]]:
    """One row per cell: its ranked leaderboard row, the values its point sets (``point``), the
    path's peak speed where it has one, and when a run that ended early ended (``t_end_s``)."""
    by_name = {p.scenario.name: p for p in sweep.points}
    out = []
    for row, cell in zip(rows(sweep.comparison), sweep.comparison.cells, strict=True):
        point = by_name[row["scenario"]]
        out.append({
            **row,
            "point": dict(point.values),
            "peak_speed_m_s": sweep.peak_speeds.get(row["scenario"]),
            "t_end_s": cell.get("t_end_s"),
        })  # fmt: skip
    return out


def _x(sweep: Sweep, row: dict[str, Any]) -> tuple[float, list[tuple[float, str]]]:
    """Where a row sits on the x axis, and the axis' labelled ticks (values that are no
    numbers sit at their index in the first axis' list)."""
    if sweep.against == "peak-speed":
        return float(row["peak_speed_m_s"]), []
    first = sweep.axes[0]
    value = row["point"][first.key]
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in first.values):
        return float(value), []
    labels = [literal(v) for v in first.values]
    return float(labels.index(literal(value))), [(float(k), t) for k, t in enumerate(labels)]


def _panel(sweep: Sweep, row: dict[str, Any]) -> str:
    parts = [f"{a.key} = {literal(row['point'][a.key])}" for a in sweep.axes[1:]]
    if len(sweep.base.cases) > 1:
        parts.append(f"case {row['case']}")
    if len(sweep.comparison.kinds) > 1:
        parts.append(f"{row['kind']} gains")
    return ", ".join(parts)


def _used(all_rows: list[dict[str, Any]]) -> list[Metric]:
    return [m for m in METRICS if any(r["values"][m.key] is not None for r in all_rows)]


def figures(sweep: Sweep, all_rows: list[dict[str, Any]]) -> list[Path]:
    """One line figure per metric that has a value (:mod:`quadtrack.report.sweep_figure`)."""
    ran = [r for r in all_rows if r["status"] != NOT_APPLICABLE]
    drawn: list[dict[str, Any]] = []
    ticks: list[tuple[float, str]] = []
    for r in ran:
        x, ticks = _x(sweep, r)
        drawn.append({"controller": r["controller"], "panel": _panel(sweep, r), "x": x,
                      "success": r["success"], "ended": r["status"] != "completed"})  # fmt: skip
    skipped = {r["controller"]: r["message"] for r in all_rows if r["status"] == NOT_APPLICABLE}
    controllers = [c for c in sweep.comparison.controllers if c not in skipped]
    x_label = ("path peak speed [m/s]" if sweep.against == "peak-speed"
               else sweep.axes[0].key)  # fmt: skip
    files: list[Path] = []
    for metric in _used(all_rows):
        for shown, r in zip(drawn, ran, strict=True):
            shown["value"] = r["values"][metric.key]
        files += plot_metric(
            drawn, metric, sweep.directory / "figures" / metric.key, controllers=controllers,
            x_label=x_label, title=f"{sweep.name}: {metric.label} against {x_label}",
            ticks=ticks, not_applicable=skipped,
        )  # fmt: skip
    return files


def _cell_text(r: dict[str, Any], metric: Metric) -> str:
    if r["status"] == NOT_APPLICABLE:
        return "n/a"
    if r["status"] != "completed":
        ended = "" if r["t_end_s"] is None else f" at {r['t_end_s']:.3g} s"
        return f"{r['status']}{ended}"
    text = fmt(r["values"][metric.key], metric)
    got = r["ranks"][metric.key]
    if got is None and metric.key in r["ties"] and r["success"]:
        text = f"{text} ({TIE})"
    elif got is not None:
        text = f"{text} ({got})"
    return text if r["success"] else f"{text}, failed"


def _point_label(r: dict[str, Any]) -> str:
    text = ", ".join(f"{k} = {literal(v)}" for k, v in r["point"].items())
    if r["peak_speed_m_s"] is not None:
        text += f" ({r['peak_speed_m_s']:.3g} m/s)"
    return text


def markdown(sweep: Sweep, all_rows: list[dict[str, Any]], images: list[Path]) -> str:
    """``sweep.md``: what was swept, then per metric a table of points by controllers."""
    comparison = sweep.comparison
    keys = ", ".join(f"`{a.key}` over {', '.join(literal(v) for v in a.values)}"
                     for a in sweep.axes)  # fmt: skip
    lines = [
        f"# Sweep {sweep.name}", "",
        f"quadtrack {quadtrack.__version__}: scenario `{sweep.base.name}` "
        f"({sweep.base.source}: {sweep.base.title}) with {keys}; {len(sweep.points)} points x "
        f"{len(comparison.controllers)} controllers ({', '.join(comparison.controllers)}), "
        f"{len(comparison.cells)} cells ({comparison.cells_run} computed now, "
        f"{comparison.cells_reused} read back) in {comparison.seconds:.1f} s.", "",
        "Each cell is one run, as `quadtrack run` makes it of the scenario with the point's "
        "values set, measured and ranked as `quadtrack compare` does: ranks (in brackets) are "
        "per metric among the controllers of one point, every cell that did the task before "
        "every one that did not ('failed': completed but off the path or not settled); a run "
        "that ended early shows its status and when; 'n/a': the controller does not control a "
        "signal the scenario commands.", "",
    ]  # fmt: skip
    if comparison.montecarlo is not None:
        lines += [f"Monte Carlo: {comparison.montecarlo} perturbed runs per cell.", ""]
    panels = {(r["kind"], r["case"]) for r in all_rows}
    for metric in _used(all_rows):
        lines += [f"## {metric.label} [{metric.unit}]", "", f"{metric.definition}.", ""]
        image = next((p for p in images if p.stem == metric.key and p.suffix == ".png"), None)
        if image is not None:
            lines += [f"![{metric.label}]({image.relative_to(sweep.directory).as_posix()})", ""]
        for kind, case in sorted(panels):
            if len(panels) > 1:
                lines += [f"{case} ({kind} gains):", ""]
            mine = [r for r in all_rows if (r["kind"], r["case"]) == (kind, case)]
            lines += _metric_table(mine, comparison.controllers, metric)
    return "\n".join(lines)


def _metric_table(mine: list[dict[str, Any]], controllers: tuple[str, ...],
                  metric: Metric) -> list[str]:  # fmt: skip
    by_point: dict[str, dict[str, dict[str, Any]]] = {}
    for r in mine:
        by_point.setdefault(_point_label(r), {})[r["controller"]] = r
    out = ["| point | " + " | ".join(controllers) + " |", "|---|" + "---|" * len(controllers)]
    for label, row in by_point.items():
        out.append(f"| {label} | " + " | ".join(_cell_text(row[c], metric) for c in controllers)
                   + " |")  # fmt: skip
    return [*out, ""]


def _number(value: Any) -> str:
    if value is None:
        return ""
    return "inf" if isinstance(value, float) and math.isinf(value) else repr(value)


def csv_text(sweep: Sweep, all_rows: list[dict[str, Any]]) -> str:
    """``sweep.csv``: one row per cell, the swept values first (TOML literals)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    keys = [m.key for m in METRICS]
    writer.writerow([*(a.key for a in sweep.axes), "peak_speed_m_s", "case", "gains",
                     "controller", "status", "success", "failure", "t_end_s", *keys,
                     *(f"rank_{k}" for k in keys)])  # fmt: skip
    for r in all_rows:
        writer.writerow([
            *(literal(r["point"][a.key]) for a in sweep.axes), _number(r["peak_speed_m_s"]),
            r["case"], r["kind"], r["controller"], r["status"], str(r["success"]).lower(),
            r["failure"] or "", _number(r["t_end_s"]), *(_number(r["values"][k]) for k in keys),
            *("" if r["ranks"][k] is None else str(r["ranks"][k]) for k in keys),
        ])  # fmt: skip
    return buffer.getvalue()


def summary(sweep: Sweep, all_rows: list[dict[str, Any]], images: list[Path]) -> dict[str, Any]:
    """``sweep.json``: the sweep's settings, its points and every cell's numbers and ranks."""
    comparison = sweep.comparison

    def ready(value: Any) -> Any:
        return "inf" if isinstance(value, float) and math.isinf(value) else value

    return {
        "format": FORMAT,
        "quadtrack": quadtrack.__version__,
        "name": sweep.name,
        "scenario": {"name": sweep.base.name, "title": sweep.base.title,
                     "source": sweep.base.source},
        "axes": [{"key": a.key, "values": list(a.values)} for a in sweep.axes],
        "against": sweep.against,
        "controllers": list(comparison.controllers),
        "gains": list(comparison.kinds),
        "montecarlo_runs": comparison.montecarlo,
        "metrics": [{"key": m.key, "label": m.label, "unit": m.unit, "definition": m.definition,
                     "better": "higher" if m.higher_is_better else "lower"} for m in METRICS],
        "cells": [{**{k: v for k, v in r.items() if k != "values"},
                   "values": {k: ready(v) for k, v in r["values"].items()}} for r in all_rows],
        "figures": [p.relative_to(sweep.directory).as_posix() for p in images],
        "cells_run": comparison.cells_run,
        "cells_reused": comparison.cells_reused,
        "seconds": comparison.seconds,
    }  # fmt: skip


def write(sweep: Sweep) -> list[Path]:
    """Write the sweep's figures, ``sweep.csv``, ``sweep.json`` and ``sweep.md`` in its folder,
    atomically; the files written."""
    all_rows = cells(sweep)
    images = figures(sweep, all_rows)
    out = sweep.directory
    files = [
        *images,
        write_text(out / "sweep.csv", csv_text(sweep, all_rows)),
        write_json(out / "sweep.json", summary(sweep, all_rows, images)),
        write_text(out / "sweep.md", markdown(sweep, all_rows, images)),
    ]
    return files


__all__ = ["cells", "csv_text", "figures", "markdown", "summary", "write"]
