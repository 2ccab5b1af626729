"""The report's Table 2: the paper's settling times, overshoots and steady-state errors of
Scenario I beside ours, as a long table (CSV) and in the paper's layout (Markdown)."""

from __future__ import annotations

import csv
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from quadtrack.io import atomic_path, write_text
from quadtrack.metrics import (
    SIGNAL_INDEX,
)
from quadtrack.report.formatting import TINY, _fmt, _markdown_table, _signed

# The paper's Table 2: signal -> controller -> (settling time s, overshoot %, steady-state error %).
PAPER_TABLE2 = {
    "roll": {"lqr": (5.9, 0.0, 0.0041), "smc-bs": (3.7, 0.0, 0.0014)},
    "pitch": {"lqr": (6.5, 0.0, 0.0032), "smc-bs": (3.8, 0.0, 0.0012)},
    "yaw": {"lqr": (6.9, 0.0, 0.0054), "smc-bs": (4.5, 0.0, 0.0023)},
    "x": {"lqr": (7.6, 1.8, 0.0056), "smc-bs": (4.2, 0.0, 0.0016)},
    "y": {"lqr": (5.5, 1.9, 0.0071), "smc-bs": (3.0, 0.0, 0.0027)},
    "z": {"lqr": (4.8, 1.8, 0.0064), "smc-bs": (3.5, 0.0, 0.0021)},
}


SETTLING_BAND = 0.02  # metrics.step_info's default band, a fraction of the step


def _table2_rows(metrics: dict[str, dict[str, dict[str, Any]]]) -> list[dict[str, Any]]:
    rows = []
    for signal, by_ctrl in PAPER_TABLE2.items():
        for ctrl, (ts, os_, sse) in by_ctrl.items():
            ours = metrics[ctrl][signal]
            for quantity, paper_value, key in (
                ("settling time (s)", ts, "settling_time_s"),
                ("overshoot (%)", os_, "overshoot_pct"),
                ("steady-state error (%)", sse, "steady_state_error_pct"),
            ):
                value = ours.get(key)
                rows.append(
                    {
                        "signal": signal,
                        "controller": ctrl,
                        "quantity": quantity,
                        "paper": paper_value,
                        "ours": value,
                        "difference": None if value is None else value - paper_value,
                    }
                )
    return rows


def _table2_wide(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Table 2's layout: a row per quantity and controller, a column per signal, with cells
    "paper → ours (difference)"."""
    wide: dict[tuple[str, str], dict[str, Any]] = {}
    for r in rows:
        key = (r["quantity"], r["controller"])
        row = wide.setdefault(key, {"quantity": r["quantity"], "controller": r["controller"]})
        diff = "" if r["difference"] is None else f" ({_signed(r['difference'])})"
        row[r["signal"]] = f"{_fmt(r['paper'])} → {_fmt(r['ours'])}{diff}"
    return list(wide.values())


TABLE2_NOTE = (
    "Each cell reads *paper → ours (ours − paper)*. Settling time: first time after which the "
    f"signal stays within {SETTLING_BAND:.0%} of its step from the target [s]; overshoot and "
    "steady-state error in % of the step. Three significant figures; magnitudes below "
    f"{TINY:g} print as “< {TINY:g}”; “not settled”: the signal never stays in the band."
)


def table2_section(
    metrics: Mapping[str, Any], figs: Mapping[str, Path], directory: Path
) -> tuple[list[Path], list[tuple[str, str]]]:
    """Table 2 of Scenario I: with the default gains in both model variants (each also written
    to ``directory`` as CSV and Markdown) and with the tuned gains in the coupled model.

    Parameters
    ----------
    metrics : mapping
        Per gain set (``"default"``, ``"tuned"``), the scenarios' metrics.
    figs : mapping of figure stem to Path
        The figures shown beside the tables (``fig2_*``, ``inputs_I_*``).
    directory : Path
        Where the table files are written.

    Returns
    -------
    files : list of Path
        The table files written.
    blocks : list of (kind, text)
        The report's blocks of the section.
    """
    files: list[Path] = []
    tables: list[tuple[str, str]] = []
    for variant, tag in (("coupled", "coupled"), ("paper-literal", "literal")):
        rows = _table2_rows(metrics["default"]["I"][variant])
        with atomic_path(directory / f"table2_{tag}.csv") as tmp, tmp.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        files.append(directory / f"table2_{tag}.csv")
        table = _markdown_table(_table2_wide(rows), ["quantity", "controller", *SIGNAL_INDEX])
        files.append(
            write_text(
                directory / f"table2_{tag}.md",
                f"# Table 2, {variant} model\n\n{table}\n\n{TABLE2_NOTE}\n",
            )
        )
        tables += [
            ("h", f"Table 2 — Scenario I, {variant} model, default gains"),
            ("table", table),
            ("p", TABLE2_NOTE),
            ("img", str(figs[f"fig2_{tag}"])),
            ("img", str(figs[f"inputs_I_{tag}"])),
        ]
    tuned_rows = _table2_rows(metrics["tuned"]["I"]["coupled"])
    tables += [
        ("h", "Table 2 — Scenario I, coupled model, tuned gains"),
        (
            "table",
            _markdown_table(_table2_wide(tuned_rows), ["quantity", "controller", *SIGNAL_INDEX]),
        ),
        ("p", TABLE2_NOTE),
        ("img", str(figs["fig2_coupled_tuned"])),
    ]
    return files, tables
