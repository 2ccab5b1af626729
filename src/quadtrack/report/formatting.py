"""How the report of ``quadtrack reproduce`` prints numbers, controller names, lists and
Markdown tables."""

from __future__ import annotations

import math
from typing import Any

TINY = 1e-6  # magnitudes below this print as "< 1e-6"


LABELS = {
    "smc-bs": "SMC-BS",
    "lqr": "LQR",
    "backstepping": "backstepping",
    "pid": "PID",
    "mpc": "MPC",
    "nmpc": "NMPC",
}


def _fmt(value: Any) -> str:
    """A number to three significant figures (magnitudes below 1e-6 as "< 1e-6")."""
    if value is None:
        return "not settled"
    if isinstance(value, float):
        if value == 0.0 or not math.isfinite(value):
            return f"{value:g}"
        if abs(value) < TINY:
            return f"< {TINY:g}"
        return f"{value:.3g}"
    return str(value)


def _signed(value: float) -> str:
    if value != 0.0 and abs(value) < TINY:
        return f"{'+' if value > 0 else '−'}< {TINY:g}"
    return f"{value:+.3g}"


def _label(name: str) -> str:
    return LABELS.get(name, name)


def _list(items: list[str]) -> str:
    return ", ".join(items) if items else "none"


def _markdown_table(rows: list[dict[str, Any]], columns: list[str]) -> str:
    # A "|" inside a cell would split it: cells use "‖" for absolute values instead.
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_fmt(r[c]).replace("|", "‖") for c in columns) + " |" for r in rows]
    return "\n".join(lines)


def _ms(seconds: float) -> str:
    return f"{seconds * 1e3:.3g} ms"
