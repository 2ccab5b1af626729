"""Figures of campaigns and searches: a Monte Carlo campaign's settling-time distributions
and a tuning study's objective history.

Drawn in the style of every figure (:mod:`quadtrack.report.style`: a controller's colour, one
legend under the panels); :mod:`quadtrack.report.figures` names them with the time-response
figures.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from quadtrack.report import style


def _ecdf(values: np.ndarray, total: int) -> tuple[np.ndarray, np.ndarray]:
    """Steps of the empirical distribution of ``values`` as a fraction of ``total`` runs: the
    curve ends at (settled runs) / (all runs), not at 1."""
    x = np.sort(values)
    return np.repeat(x, 2)[1:], np.repeat(np.arange(1, x.size + 1) / max(total, 1), 2)[:-1]


def plot_distributions(table: Any, path: Path, *, title: str = "") -> list[Path]:
    """Settling-time distributions of a Monte Carlo campaign: ECDFs and unsettled counts.

    ``table`` is the campaign's rows (a ``pyarrow.Table``). Top row, one panel per signal that
    moves: the empirical cumulative distribution of the settling time of each controller and
    case, as a fraction of *all* its runs (a curve that stops below 1 has runs that did not
    settle; a distribution with several modes shows as several steps, which a box plot
    would hide). Bottom row: per controller and case, how many runs did not settle, and how
    many did not complete (diverged, left the envelope), as bars.
    """
    data = {n: table.column(n).to_numpy(zero_copy_only=False) for n in table.column_names}
    groups = list(dict.fromkeys(zip(data["controller"], data["case"], strict=True)))
    names = ("roll", "pitch", "yaw", "x", "y", "z")
    moving = [s for s in names if np.isfinite(data[f"{s}_overshoot_pct"].astype(float)).any()]
    if not moving:
        return []
    labels = {g: f"{g[0]} ({g[1]})" for g in groups}
    palette = style.styles_for({labels[g]: str(g[0]) for g in groups})
    completed = (
        np.asarray(data["status"]) == "completed"
        if "status" in data
        else np.ones(len(data["run"]), bool)
    )
    fig, axes = plt.subplots(2, len(moving), figsize=(3.4 * len(moving), 6.4), squeeze=False,
                             height_ratios=(2.2, 1.0))  # fmt: skip
    for col, signal in enumerate(moving):
        top, bottom = axes[0, col], axes[1, col]
        unsettled, failed = [], []
        for g in groups:
            rows = (data["controller"] == g[0]) & (data["case"] == g[1])
            times = data[f"{signal}_settling_time_s"][rows].astype(float)
            ok = times[np.isfinite(times)]
            s = palette[labels[g]]
            if ok.size:
                top.plot(*_ecdf(ok, int(rows.sum())), color=s["color"], ls=s["ls"], lw=1.5,
                         label=labels[g])  # fmt: skip
            gone = int((rows & ~completed).sum())
            failed.append(gone)
            unsettled.append(int(rows.sum()) - ok.size - gone)
        top.set_title(f"{signal}", fontsize=10)
        top.set_xlabel(f"{signal} settling time [s]")
        top.set_ylabel("fraction of runs settled by then")
        top.set_ylim(0.0, 1.02)
        top.grid(True, alpha=0.3)
        x = np.arange(len(groups))
        colours_ = [palette[labels[g]]["color"] for g in groups]
        bottom.bar(x, unsettled, color=colours_, alpha=0.55, label="completed, not settled")
        bottom.bar(x, failed, bottom=unsettled, color=colours_, hatch="xx", edgecolor="white",
                   label="did not complete")  # fmt: skip
        for k, (a, b) in enumerate(zip(unsettled, failed, strict=True)):
            bottom.text(k, a + b, f"{a + b}", ha="center", va="bottom", fontsize=7)
        bottom.set_xticks(x, [str(g[0]) for g in groups], fontsize=7, rotation=30, ha="right")
        bottom.set_ylabel("runs not settled")
        bottom.set_ylim(0, max(1, max(a + b for a, b in zip(unsettled, failed, strict=True))) * 1.3)
        bottom.grid(True, axis="y", alpha=0.3)
    counts = {g: int(((data["controller"] == g[0]) & (data["case"] == g[1])).sum()) for g in groups}
    sizes = sorted(set(counts.values()))
    per = (
        f"{sizes[0]} runs per controller and case"
        if len(sizes) == 1
        else ", ".join(f"{labels[g]} {n} runs" for g, n in counts.items())
    )
    heading = f"{title}: " if title else ""  # the campaign's scenario
    extra = [
        Patch(facecolor="#999999", alpha=0.55, label="bar: runs completed but not settled"),
        Patch(facecolor="#999999", hatch="xx", edgecolor="white",
              label="hatched bar: runs that did not complete"),
    ]  # fmt: skip
    for ax in axes[1]:  # the bars are explained by the patches above, not per panel
        for container in ax.containers:
            container.set_label("_bar")
    style.finish(fig, title=f"{heading}settling times, Monte Carlo ({per})", extra=extra)
    # PNG only: with thousands of runs an SVG is megabytes and seconds to write.
    return style.save(fig, path, (".png",))


def plot_history(
    values: np.ndarray,
    path: Path,
    *,
    ylabel: str,
    title: str,
    notes: Sequence[str] | None = None,
) -> list[Path]:
    """Objective value per trial and the best so far (a tuning study's history).

    ``notes`` gives, per trial, why its value is not a plain measurement: ``"failed"`` (the
    run did not complete: the objective's failure value), ``"penalised"`` (a constraint was
    broken: a penalty added), or ``""``. Such trials are drawn with their own markers and
    counted in the legend; a value that is not finite is drawn at the top edge as a failure.
    """
    values = np.asarray(values, dtype=float)
    notes = list(notes) if notes is not None else [""] * values.size
    fig, ax = plt.subplots(figsize=(7.0, 3.8))
    trials = np.arange(values.size)
    kind = np.array([n if n else ("failed" if not np.isfinite(v) else "") for n, v in
                     zip(notes, values, strict=True)])  # fmt: skip
    finite = np.isfinite(values)
    top = float(np.nanmax(values)) * 2.0 if finite.any() else 1.0
    shown = np.where(finite, values, top)
    plain = kind == ""
    ax.plot(trials[plain], shown[plain], "o", color="#7f7f7f", ms=4,
            label=f"trial ({int(plain.sum())})")  # fmt: skip
    for mark, word, fill in (("s", "penalised", "#ff7f0e"), ("X", "failed", "#d62728")):
        chosen = kind == word
        if chosen.any():
            why = {"penalised": "a constraint broken: +penalty",
                   "failed": "run did not complete"}[word]  # fmt: skip
            ax.plot(trials[chosen], shown[chosen], mark, color=fill, ms=6,
                    label=f"{word} ({int(chosen.sum())}: {why})")  # fmt: skip
    best = np.fmin.accumulate(np.where(finite, values, np.inf))
    best = np.where(np.isfinite(best), best, np.nan)
    ax.step(trials, best, where="post", color="#1f77b4", lw=1.6, label="best so far")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("trial number (0: the default gains)")
    ax.set_ylabel(f"{ylabel} (log scale)")
    if finite.any() and float(np.nanmin(shown)) > 0.0:
        ax.set_yscale("log")
    ax.grid(True, alpha=0.3)
    style.finish(fig, title=title)
    return style.save(fig, path)
