"""Time-response figures of simulation results."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from quadtrack.engine.result import SimResult
from quadtrack.io import atomic_path

# (state index, reference channel, label, unit) of the six plotted signals, paper Fig. 2 order.
SIGNALS = (
    (0, 0, "roll φ", "rad"),
    (2, 1, "pitch θ", "rad"),
    (4, 2, "yaw ψ", "rad"),
    (8, 4, "x", "m"),
    (10, 5, "y", "m"),
    (6, 3, "z", "m"),
)
COLOURS = {"smc-bs": "#1f77b4", "lqr": "#d62728", "backstepping": "#2ca02c", "pid": "#ff7f0e"}
CASE_COLOURS = ("#1f77b4", "#9467bd", "#8c564b", "#e377c2")


def colour(name: str, position: int = 0) -> str:
    """The colour a controller has in every figure (other runs: by position)."""
    return COLOURS.get(name, CASE_COLOURS[position % len(CASE_COLOURS)])


def _save(fig: Any, path: Path, suffixes: tuple[str, ...] = (".png", ".svg")) -> list[Path]:
    """Write ``fig`` as PNG and SVG (or ``suffixes``) next to ``path``, atomically; close it."""
    written = []
    for suffix in suffixes:
        target = path.with_suffix(suffix)
        with atomic_path(target) as tmp:
            fig.savefig(tmp, dpi=130, format=suffix[1:])
        written.append(target)
    plt.close(fig)
    return written


def plot_responses(
    results: Mapping[str, SimResult],
    path: Path,
    *,
    title: str = "",
    signals: Sequence[tuple[int, int, str, str]] = SIGNALS,
) -> list[Path]:
    """Plot one panel per signal for several controllers; write PNG and SVG.

    Parameters
    ----------
    results : mapping of controller name to SimResult
        Single-run results on the same time grid.
    path : Path
        Output path without suffix; ``.png`` and ``.svg`` are written atomically.
    title : str
        Figure title.
    signals : sequence of (state index, reference channel, label, unit)
        Panels to draw.

    Returns
    -------
    list of Path
        The files written.
    """
    n = len(signals)
    cols = 3 if n > 3 else n
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.9 * rows), squeeze=False)
    for ax, (index, channel, label, unit) in zip(axes.flat, signals, strict=False):
        reference_drawn = False
        for position, (name, result) in enumerate(results.items()):
            ax.plot(
                result.t, result.state[:, index], color=colour(name, position), lw=1.6, label=name
            )
            if not reference_drawn:
                ax.plot(result.t, result.reference[:, channel, 0], "k--", lw=1.0, label="reference")
                reference_drawn = True
        ax.set_xlabel("time [s]")
        ax.set_ylabel(f"{label} [{unit}]")
        ax.grid(True, alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    axes.flat[0].legend(loc="best", fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def plot_inputs(results: Mapping[str, SimResult], path: Path, *, title: str = "") -> list[Path]:
    """Plot the four inputs U1..U4 of several controllers; write PNG and SVG."""
    fig, axes = plt.subplots(2, 2, figsize=(9, 5.5), squeeze=False)
    labels = (("U1", "N"), ("U2", "N"), ("U3", "N"), ("U4", "N m"))
    for k, ax in enumerate(axes.flat):
        for n, (name, result) in enumerate(results.items()):
            ax.plot(result.t, result.inputs[:, k], color=colour(name, n), lw=1.2, label=name)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(f"{labels[k][0]} [{labels[k][1]}]")
        ax.grid(True, alpha=0.3)
        finite = np.concatenate([r.inputs[:, k] for r in results.values()])
        finite = finite[np.isfinite(finite)]
        if finite.size:
            lo, hi = np.percentile(finite, [0.5, 99.5])
            pad = 0.1 * (hi - lo) + 1e-9
            ax.set_ylim(lo - pad, hi + pad)
    axes.flat[0].legend(loc="best", fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def plot_series(
    t: np.ndarray, series: Mapping[str, Mapping[str, np.ndarray]], path: Path, *, title: str = ""
) -> list[Path]:
    """Plot named signals (one panel each) for several runs; write PNG and SVG."""
    names = list(next(iter(series.values())))
    fig, axes = plt.subplots(1, len(names), figsize=(3.6 * len(names), 3.0), squeeze=False)
    for k, (ax, signal) in enumerate(zip(axes.flat, names, strict=True)):
        for n, (run, values) in enumerate(series.items()):
            ax.plot(t, values[signal], color=CASE_COLOURS[n % len(CASE_COLOURS)], lw=1.0, label=run)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(f"s ({signal})")
        ax.grid(True, alpha=0.3)
        if k == 0:
            ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def plot_distributions(table: Any, path: Path) -> list[Path]:
    """Histograms and box plots of the settling times of a Monte Carlo campaign.

    ``table`` is the campaign's rows (a ``pyarrow.Table``); one histogram per signal that moves,
    one colour per controller and case; below, a box plot per signal. Runs that did not
    complete, or did not settle, are counted in the legend rather than drawn.
    """
    data = {n: table.column(n).to_numpy(zero_copy_only=False) for n in table.column_names}
    groups = list(dict.fromkeys(zip(data["controller"], data["case"], strict=True)))
    names = ("roll", "pitch", "yaw", "x", "y", "z")
    moving = [s for s in names if np.isfinite(data[f"{s}_overshoot_pct"].astype(float)).any()]
    if not moving:
        return []
    fig, axes = plt.subplots(2, len(moving), figsize=(3.2 * len(moving), 6.0), squeeze=False)
    for col, signal in enumerate(moving):
        boxes, labels = [], []
        for k, (controller, case) in enumerate(groups):
            rows = (data["controller"] == controller) & (data["case"] == case)
            times = data[f"{signal}_settling_time_s"][rows].astype(float)
            ok = times[np.isfinite(times)]
            missing = int(rows.sum() - ok.size)
            label = f"{controller} ({case})" + (f", {missing} unsettled" if missing else "")
            axes[0, col].hist(ok, bins=40, alpha=0.6, color=colour(str(controller), k),
                              label=label, histtype="stepfilled")  # fmt: skip
            boxes.append(ok)
            labels.append(str(controller))
        axes[0, col].set_title(f"{signal} settling time")
        axes[0, col].set_xlabel("s")
        axes[0, col].legend(fontsize=7)
        axes[1, col].boxplot(boxes, tick_labels=labels, showfliers=True)
        axes[1, col].set_ylabel("settling time [s]")
        axes[1, col].tick_params(axis="x", labelsize=7)
    fig.suptitle(f"Monte Carlo: {len(data['run'])} runs")
    fig.tight_layout()
    # PNG only: with thousands of outliers an SVG is megabytes and seconds to write.
    return _save(fig, path, (".png",))


def plot_history(values: np.ndarray, path: Path, *, ylabel: str, title: str) -> list[Path]:
    """Objective value per trial and the best so far (a tuning study's history)."""
    fig, ax = plt.subplots(figsize=(6.0, 3.5))
    trials = np.arange(values.size)
    ax.plot(trials, values, ".", color="#7f7f7f", label="trial")
    ax.plot(trials, np.fmin.accumulate(values), color="#1f77b4", lw=1.5, label="best so far")
    ax.set_xlabel("trial")
    ax.set_ylabel(ylabel)
    ax.set_yscale("log")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    return _save(fig, path)
