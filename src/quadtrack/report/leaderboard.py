"""The leaderboard of a comparison (:mod:`quadtrack.compare`): Markdown, CSV, JSON, HTML and a
ranking heatmap.

Each table is one case of one scenario with one gain set; its cells are ranked per metric, the
task first (:mod:`quadtrack.report.ranking`, which says how), and the heatmap of the ranks is
:mod:`quadtrack.report.ranks_figure`. There is no overall score: the "first places" table only
counts, per metric, the tables a controller ranks first in having done the task.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import math
from pathlib import Path
from typing import Any

import quadtrack
from quadtrack.compare import METRICS, NOT_APPLICABLE, Comparison, Metric
from quadtrack.io import write_json, write_text
from quadtrack.report.ranking import TIE, first_places, fmt, rank, rows, tables
from quadtrack.report.ranks_figure import plot_ranks


def _used(table: list[dict[str, Any]]) -> list[Metric]:
    """The metrics that have a value in some row of ``table``."""
    return [m for m in METRICS if any(r["values"][m.key] is not None for r in table)]


def _settings_text(comparison: Comparison) -> list[str]:
    names = ", ".join(s["name"] for s in comparison.scenarios)
    lines = [
        f"quadtrack {quadtrack.__version__}: {len(comparison.controllers)} controllers "
        f"({', '.join(comparison.controllers)}) on {len(comparison.scenarios)} scenarios "
        f"({names}), every case of each; {len(comparison.cells)} cells "
        f"({comparison.cells_run} computed now, {comparison.cells_reused} read back) in "
        f"{comparison.seconds:.1f} s.",
    ]
    if comparison.budget is not None:
        b = comparison.budget
        lines.append(
            f"Tuned gains: every controller tuned on every scenario by the same search, "
            f"{b.trials_per_dimension} trials per searched gain of the {b.sampler} sampler with "
            f"seed {b.seed} on the objective {_objectives(comparison)} of the scenario's first "
            "case, no constraints, starting from the controller's default gains (`quadtrack "
            "tune`); the tuned gains then run every case. Each search's gains, trials and seed "
            "are in the Tuning table."
        )
    else:
        lines.append("Default gains only (add `--tuned` to compare each tuned the same way).")
    lines.append(_defaults_text(comparison))
    if comparison.montecarlo is not None:
        lines.append(
            f"Monte Carlo: {comparison.montecarlo} perturbed runs per cell, the scenario's "
            "`[montecarlo]` spreads and seed (`quadtrack montecarlo`)."
        )
    higher = " and ".join(m.label for m in METRICS if m.higher_is_better)
    lines.append(
        "Each cell is one run, as `quadtrack run` makes it; its numbers reduce the run's "
        "per-signal, per-step metrics to one value per metric, the worst signal and step "
        "(never a sum or a weighted score; the tuning objectives minimise the same). A cell "
        "did the task when its run completed and every signal that moves settled in its band "
        "in every step (on a path: stayed within the tolerance after the transient). Ranks "
        "are per metric within each table, the task first: every cell that did it ranks "
        "before every cell that did not, which keeps its row, its status and a rank after "
        "them (a run that ended early, without numbers, ranks last). 1 is best (lowest; "
        f"highest for {higher}); values equal as printed (3 significant figures on the "
        "metric's resolution) share a rank; a metric on which every cell that did the task "
        f"ties ranks none of them ('{TIE}'). A controller that does not control a signal the "
        "scenario commands (pd has no x/y loop) is listed as not applicable, never run nor "
        "ranked. First places count only cells that did the task."
    )
    return lines


def _defaults_text(comparison: Comparison) -> str:
    """Where the compared controllers' default gains come from, and which tables that makes
    in-sample for them."""
    from quadtrack.controllers import DEFAULTS_TUNED_ON

    shown = {s["name"] for s in comparison.scenarios}
    tuned: dict[str, list[str]] = {}
    for name in comparison.controllers:
        scenario = DEFAULTS_TUNED_ON.get(name)
        if scenario is not None:
            tuned.setdefault(scenario, []).append(name)
    untuned = [c for c in comparison.controllers if DEFAULTS_TUNED_ON.get(c) is None]
    parts = []
    for scenario, names in tuned.items():
        where = "one of the tables below" if scenario in shown else "not compared here"
        parts.append(
            f"the defaults of {', '.join(names)} were found by one random search each on "
            f"Scenario {scenario} (`scripts/tune_defaults.py`; {where}, so in-sample for them)"
        )
    if untuned:
        parts.append(f"those of {', '.join(untuned)} by a design rule that saw no scenario")
    return "Default gains: " + "; ".join(parts) + "."


def _objectives(comparison: Comparison) -> str:
    """The objective(s) the comparison's scenarios were tuned on, in words."""
    assert comparison.budget is not None
    path = str(comparison.budget.as_dict()["path_objective"])
    kinds = {s["tracking"] for s in comparison.scenarios}
    if path == comparison.budget.objective or kinds == {False}:
        return comparison.budget.objective
    if kinds == {True}:
        return path
    return f"{comparison.budget.objective} (step scenarios) or {path} (path scenarios)"


def _definitions(used: list[Metric]) -> list[str]:
    return [f"- **{m.label}** [{m.unit}]: {m.definition}." for m in used]


def _cell_text(r: dict[str, Any], metric: Metric) -> str:
    value, got = r["values"][metric.key], r["ranks"][metric.key]
    if metric.key in r["ties"] and r["success"]:
        return f"{fmt(value, metric)} ({TIE})"
    return fmt(value, metric) if got is None else f"{fmt(value, metric)} ({got})"


def _status_text(r: dict[str, Any]) -> str:
    """The status; why a completed run did not do the task; for a run that ended early how
    and when (its last state is in the cell file); why a controller is not applicable."""
    if r["status"] == NOT_APPLICABLE:
        return f"not applicable: {r['message']}"
    if r["status"] == "completed":
        return "completed" if r["success"] else f"completed, failed: {r['failure']}"
    return str(r["message"]).split(" (")[0]


def markdown(comparison: Comparison, all_rows: list[dict[str, Any]]) -> list[tuple[str, Any]]:
    """The leaderboard as blocks: ``("h1"|"h2"|"p", text)``, ``("table", (head, rows))`` (the
    Markdown and HTML files render the same blocks)."""
    blocks: list[tuple[str, Any]] = [("h1", "Controller leaderboard")]
    blocks += [("p", line) for line in _settings_text(comparison)]
    used_anywhere = [m for m in METRICS if any(r["values"][m.key] is not None for r in all_rows)]
    blocks.append(("p", "Metrics (value, and in brackets the rank in its table):"))
    blocks.append(("list", _definitions(used_anywhere)))
    for kind in comparison.kinds:
        counts = first_places(all_rows, kind)
        ranked = [m for m in used_anywhere if m.ranked]
        head = ["controller", *(m.label for m in ranked)]
        body = [[c, *(str(counts.get(c, {}).get(m.key, 0)) for m in ranked)]
                for c in comparison.controllers]  # fmt: skip
        blocks.append(("h2", f"First places per metric ({kind} gains)"))
        n_tables = len(tables([r for r in all_rows if r["kind"] == kind]))
        blocks.append(("p", f"How many of the {n_tables} tables of {kind} gains each controller "
                            "ranks first in having done the task, per metric (shared first "
                            "places count for each)."))  # fmt: skip
        blocks.append(("table", (head, body)))
    titles = {s["name"]: s["title"] for s in comparison.scenarios}
    for table in tables(all_rows):
        first = table[0]
        used = _used(table)
        blocks.append(
            ("h2", f"{titles[first['scenario']]} — {first['case']} ({first['kind']} gains)")
        )
        head = ["controller", "status", *(f"{m.label} [{m.unit}]" for m in used), "events"]
        body = [
            [r["controller"], _status_text(r), *(_cell_text(r, m) for m in used),
             ", ".join(r["events"]) or "none"]
            for r in table
        ]  # fmt: skip
        blocks.append(("table", (head, body)))
        tied = [m.label for m in used if any(m.key in r["ties"] for r in table)]
        if tied:
            named = ", ".join(f"'{label}'" for label in tied)
            blocks.append(("p", f"Every cell that did the task ties on {named}: no first "
                                "place there."))  # fmt: skip
    if comparison.tuning:
        blocks.append(("h2", "Tuning (the same budget for each)"))
        head = [
            "scenario / controller",
            "gains searched",
            "trials",
            "seed",
            "objective",
            "at defaults",
            "tuned",
            "first better at trial",
        ]
        body = [
            [key, str(t.get("dimensions", "—")), str(t["trials"]),
             str(t["identity"]["budget"]["seed"]),
             str(t.get("objective") or "—"), _objective(t["default_value"]),
             _objective(t["best_value"]),
             "never" if t["first_better_trial"] is None else str(t["first_better_trial"])]
            for key, t in comparison.tuning.items()
        ]  # fmt: skip
        blocks.append(("table", (head, body)))
    return blocks


def _objective(value: float | None) -> str:
    return "—" if value is None else f"{value:.4g}"


def _markdown_text(blocks: list[tuple[str, Any]], image: str) -> str:
    out: list[str] = []
    for kind, content in blocks:
        if kind == "h1":
            out += [f"# {content}", "", f"![ranks]({image})", ""]
        elif kind == "h2":
            out += [f"## {content}", ""]
        elif kind == "p":
            out += [content, ""]
        elif kind == "list":
            out += [*content, ""]
        else:
            head, body = content
            out.append("| " + " | ".join(head) + " |")
            out.append("|" + "---|" * len(head))
            out += ["| " + " | ".join(c.replace("|", "/") for c in row) + " |" for row in body]
            out.append("")
    return "\n".join(out)


def _inline(text: str) -> str:
    """Markdown's ``**bold**`` and backticks of a paragraph as HTML (the text escaped)."""
    escaped = html.escape(text)
    parts = escaped.split("**")
    escaped = "".join(f"<b>{p}</b>" if k % 2 else p for k, p in enumerate(parts))
    parts = escaped.split("`")
    return "".join(f"<code>{p}</code>" if k % 2 else p for k, p in enumerate(parts))


def _rank_colour(cell: str) -> str:
    """A background for a ranked cell: green for rank 1, red for the last ranks."""
    if cell.endswith(")") and "(" in cell:
        try:
            got = int(cell.rsplit("(", 1)[1].rstrip(")"))
        except ValueError:
            return ""
        shade = {1: "#c7e9c0", 2: "#edf8e9", 3: "#fff7bc"}.get(got, "#fde0dd")
        return f' style="background:{shade}"'
    return ""


def _html_text(blocks: list[tuple[str, Any]], png: Path) -> str:
    body: list[str] = []
    image = base64.b64encode(png.read_bytes()).decode("ascii")
    for kind, content in blocks:
        if kind == "h1":
            body.append(f"<h1>{html.escape(content)}</h1>")
        elif kind == "h2":
            body.append(f"<h2>{html.escape(content)}</h2>")
        elif kind == "p":
            body.append(f"<p>{_inline(content)}</p>")
        elif kind == "list":
            items = "".join(f"<li>{_inline(c[2:])}</li>" for c in content)
            body.append(f"<ul>{items}</ul>")
            body.append(
                f'<img alt="ranks" src="data:image/png;base64,{image}" style="max-width:100%">'
            )
        else:
            head, rows_ = content
            cells = "".join(f"<th>{html.escape(c)}</th>" for c in head)
            trs = "".join(
                "<tr>"
                + "".join(f"<td{_rank_colour(c)}>{html.escape(c)}</td>" for c in row)
                + "</tr>"
                for row in rows_
            )
            body.append(f"<table><tr>{cells}</tr>{trs}</table>")
    style = (
        "body{font-family:sans-serif;max-width:1400px;margin:2em auto;line-height:1.45}"
        "table{border-collapse:collapse;margin:1em 0;font-size:90%}"
        "td,th{border:1px solid #bbb;padding:3px 6px;vertical-align:top}th{background:#eee}"
    )
    return (
        "<!doctype html><html><head><meta charset='utf-8'><title>Controller leaderboard</title>"
        f"<style>{style}</style></head><body>{''.join(body)}</body></html>\n"
    )


def _csv_text(all_rows: list[dict[str, Any]]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    keys = [m.key for m in METRICS]
    writer.writerow(["scenario", "case", "gains", "controller", "status", "events", *keys,
                     *(f"rank_{k}" for k in keys)])  # fmt: skip
    for r in all_rows:
        values = ["" if r["values"][k] is None else repr(r["values"][k]) for k in keys]
        ranks = ["" if r["ranks"][k] is None else str(r["ranks"][k]) for k in keys]
        writer.writerow([r["scenario"], r["case"], r["kind"], r["controller"], r["status"],
                         " ".join(r["events"]), *values, *ranks])  # fmt: skip
    return buffer.getvalue()


def _json_value(value: float | None) -> Any:
    if value is not None and math.isinf(value):
        return "inf"
    return value


def summary(comparison: Comparison, all_rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The leaderboard as JSON-ready data (what ``leaderboard.json`` holds)."""
    budget = None if comparison.budget is None else comparison.budget.as_dict()
    return {
        "format": "quadtrack-leaderboard-1",
        "quadtrack": quadtrack.__version__,
        "scenarios": comparison.scenarios,
        "controllers": list(comparison.controllers),
        "gains": list(comparison.kinds),
        "tuning_budget": budget,
        "tuning": comparison.tuning,
        "montecarlo_runs": comparison.montecarlo,
        "metrics": [{"key": m.key, "label": m.label, "unit": m.unit, "definition": m.definition,
                     "better": "higher" if m.higher_is_better else "lower"} for m in METRICS],
        "cells": [
            {**{k: v for k, v in r.items() if k != "values"},
             "values": {k: _json_value(v) for k, v in r["values"].items()}}
            for r in all_rows
        ],
        "first_places": {kind: first_places(all_rows, kind) for kind in comparison.kinds},
        "cells_run": comparison.cells_run,
        "cells_reused": comparison.cells_reused,
        "seconds": comparison.seconds,
    }  # fmt: skip


def write(comparison: Comparison) -> list[Path]:
    """Write ``leaderboard.md``, ``.csv``, ``.json``, ``.html`` and ``ranks.png``/``.svg`` in
    the comparison's folder, atomically; the files written."""
    out = comparison.directory
    all_rows = rows(comparison)
    files = plot_ranks(comparison, all_rows, out / "ranks")
    blocks = markdown(comparison, all_rows)
    files.append(write_text(out / "leaderboard.md", _markdown_text(blocks, "ranks.png")))
    files.append(write_text(out / "leaderboard.csv", _csv_text(all_rows)))
    files.append(write_json(out / "leaderboard.json", summary(comparison, all_rows)))
    files.append(write_text(out / "leaderboard.html", _html_text(blocks, out / "ranks.png")))
    return files


__all__ = ["first_places", "fmt", "markdown", "plot_ranks", "rank", "rows", "summary", "write"]
