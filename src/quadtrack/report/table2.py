"""The report's Table 2: the paper's settling times, overshoots and steady-state errors of
Scenario I beside ours, as a long table (CSV) and in the paper's layout (Markdown)."""

from __future__ import annotations

from typing import Any

from quadtrack.report.formatting import TINY, _fmt, _signed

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
