"""Time-response figures of simulation results."""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Collection, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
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
# One colour per controller name in every figure: the paper's four are fixed; any other name
# (a user's controller, a case) takes the next colour of USER_COLOURS the first time it is drawn
# and keeps it for the rest of the process.
COLOURS = {"smc-bs": "#1f77b4", "lqr": "#d62728", "backstepping": "#2ca02c", "pid": "#ff7f0e"}
USER_COLOURS = ("#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f", "#000000")
_assigned: dict[str, str] = {}
HATCHES = {"rotor saturated": "////", "tilt clamp": "...."}
# An input axis is cut to the 0.5-99.5 percentile range only where the full range is this many
# times wider (a spike at t = 0); the cut is then marked on the axis and in the panel.
CLIP_RATIO = 4.0


def colour(name: str, position: int = 0) -> str:
    """The colour ``name`` has in every figure.

    The paper's controllers have fixed colours; other names get distinct colours in the order
    they are first drawn (``position`` is kept for callers that pass one; it is not used: a
    colour depends on the name alone).
    """
    del position
    if name in COLOURS:
        return COLOURS[name]
    if name not in _assigned:
        k = len(_assigned)
        if k < len(USER_COLOURS):
            _assigned[name] = USER_COLOURS[k]
        else:  # beyond the palette: hues spread by the golden angle, never a paper colour
            hue = (0.13 + 0.618034 * k) % 1.0
            r, g, b = (float(v) for v in matplotlib.colors.hsv_to_rgb((hue, 0.8, 0.6)))
            _assigned[name] = matplotlib.colors.to_hex((r, g, b))
    return _assigned[name]


# A figure to draw: a plotting function of this module, its arguments and keyword arguments.
Drawing = tuple[Callable[..., list[Path]], tuple[Any, ...], dict[str, Any]]


def _draw(drawing: Drawing) -> list[Path]:
    function, args, kwargs = drawing
    return function(*args, **kwargs)


def draw_all(drawings: Sequence[Drawing], processes: int | None = None) -> list[Path]:
    """Draw ``drawings`` in worker processes (one per core by default); the files written.

    Matplotlib renders one figure at a time per process, and writing a report's figures as PNG
    and SVG takes most of its time: processes draw them side by side. Spawned, not forked:
    the parent holds numba's and the engine's threads.
    """
    workers = min(len(drawings), processes or os.cpu_count() or 1)
    if workers <= 1:
        return [path for drawing in drawings for path in _draw(drawing)]
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        return [path for paths in pool.map(_draw, drawings) for path in paths]


def _save(
    fig: Any, path: Path, suffixes: tuple[str, ...] = (".png", ".svg"), *, title: str = ""
) -> list[Path]:
    """Title ``fig`` (if ``title``), lay it out, write it as PNG and SVG (or ``suffixes``) next
    to ``path``, atomically, and close it."""
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    written = []
    for suffix in suffixes:
        target = path.with_suffix(suffix)
        with atomic_path(target) as tmp:
            fig.savefig(tmp, dpi=130, format=suffix[1:])
        written.append(target)
    plt.close(fig)
    return written


def _intervals(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Time intervals [s] over which ``mask`` holds (each sample covers one sample period)."""
    step = float(t[1] - t[0]) if t.size > 1 else 0.0
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return [
        (float(t[a]), float(t[b - 1]) + step) for a, b in zip(edges[::2], edges[1::2], strict=True)
    ]


def _shade(
    ax: Any, t: np.ndarray, masks: Mapping[str, np.ndarray], color: str, run: str, seen: set[str]
) -> None:
    """Shade the intervals of each named mask, hatched by kind, in the run's colour."""
    for kind, mask in masks.items():
        for k, (a, b) in enumerate(_intervals(t, mask)):
            label = f"{run}: {kind}" if k == 0 and f"{run}:{kind}" not in seen else None
            seen.add(f"{run}:{kind}")
            ax.axvspan(a, b, facecolor=color, alpha=0.12, hatch=HATCHES.get(kind, "xx"),
                       edgecolor=color, lw=0.0, label=label)  # fmt: skip


def plot_responses(
    results: Mapping[str, SimResult],
    path: Path,
    *,
    title: str = "",
    signals: Sequence[tuple[int, int, str, str]] = SIGNALS,
    untracked: Collection[int] = (),
    commanded: Mapping[str, Mapping[int, np.ndarray]] | None = None,
    shading: Mapping[str, Mapping[str, np.ndarray]] | None = None,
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
    untracked : collection of int
        State indices whose reference channel the laws do not follow (roll and pitch under
        position control): no reference line is drawn for them.
    commanded : mapping of run name to {state index: ndarray (n_samples,)}, optional
        What a run's own loop commanded for a signal (φ_d, θ_d set by the position loop)
        [rad]; drawn dotted in the run's colour.
    shading : mapping of run name to {kind: bool ndarray (n_samples,)}, optional
        Intervals to shade in every panel, e.g. ``"rotor saturated"``, ``"tilt clamp"``.

    Returns
    -------
    list of Path
        The files written.
    """
    n = len(signals)
    cols = 3 if n > 3 else n
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.4 * cols, 3.1 * rows), squeeze=False)
    for ax, (index, channel, label, unit) in zip(axes.flat, signals, strict=False):
        seen: set[str] = set()
        for name, result in results.items():
            c = colour(name)
            _shade(ax, result.t, (shading or {}).get(name, {}), c, name, seen)
            ax.plot(result.t, result.state[:, index], color=c, lw=1.6, label=name)
            series = (commanded or {}).get(name, {}).get(index)
            if series is not None:
                ax.plot(result.t, series, color=c, lw=1.1, ls=":", label=f"{name}: commanded")
        if index not in untracked:
            first = next(iter(results.values()))
            ax.plot(first.t, first.reference[:, channel, 0], "k--", lw=1.0, label="reference")
        else:
            ax.text(0.98, 0.97, "no reference: the position loop sets it", transform=ax.transAxes,
                    ha="right", va="top", fontsize=7, color="#555555")  # fmt: skip
        ax.set_xlabel("time [s]")
        ax.set_ylabel(f"{label} [{unit}]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    return _save(fig, path, title=title)


def _clip_limits(values: np.ndarray) -> tuple[float, float, bool]:
    """Axis limits of ``values``: the full range, or the 0.5-99.5 percentile range (and True)
    where the full range is more than :data:`CLIP_RATIO` times wider."""
    lo_all, hi_all = float(values.min()), float(values.max())
    lo, hi = (float(v) for v in np.percentile(values, [0.5, 99.5]))
    if hi_all - lo_all > CLIP_RATIO * (hi - lo) + 1e-12:
        pad = 0.1 * (hi - lo) + 1e-9
        return lo - pad, hi + pad, True
    pad = 0.05 * (hi_all - lo_all) + 1e-9
    return lo_all - pad, hi_all + pad, False


def plot_inputs(
    results: Mapping[str, SimResult],
    path: Path,
    *,
    title: str = "",
    shading: Mapping[str, Mapping[str, np.ndarray]] | None = None,
) -> list[Path]:
    """Plot the four inputs U1..U4 of several controllers; write PNG and SVG.

    An axis cut short of a spike is marked: triangles at the edge where the curve leaves it,
    and the full range written in the panel. ``shading`` as in :func:`plot_responses`.
    """
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.2), squeeze=False)
    labels = (("U1", "N"), ("U2", "N"), ("U3", "N"), ("U4", "N m"))
    for k, ax in enumerate(axes.flat):
        seen: set[str] = set()
        for name, result in results.items():
            _shade(ax, result.t, (shading or {}).get(name, {}), colour(name), name, seen)
            ax.plot(result.t, result.inputs[:, k], color=colour(name), lw=1.2, label=name)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(f"{labels[k][0]} [{labels[k][1]}]")
        ax.grid(True, alpha=0.3)
        finite = np.concatenate([r.inputs[:, k] for r in results.values()])
        finite = finite[np.isfinite(finite)]
        if finite.size:
            lo, hi, clipped = _clip_limits(finite)
            ax.set_ylim(lo, hi)
            if clipped:
                for name, result in results.items():
                    u = result.inputs[:, k]
                    for mask, edge, marker in ((u > hi, hi, "^"), (u < lo, lo, "v")):
                        if mask.any():
                            ax.plot(result.t[mask], np.full(mask.sum(), edge), marker,
                                    color=colour(name), ms=5, clip_on=False)  # fmt: skip
                ax.text(0.02, 0.03, f"axis cut (▲▼ beyond it); full range {finite.min():.3g} to "
                        f"{finite.max():.3g} {labels[k][1]}", transform=ax.transAxes,
                        fontsize=7, color="#aa0000")  # fmt: skip
        ax.legend(loc="best", fontsize=7)
    return _save(fig, path, title=title)


def plot_difference(
    results: Mapping[str, SimResult],
    path: Path,
    *,
    baseline: str,
    title: str = "",
    signals: Sequence[tuple[int, int, str, str]] = SIGNALS,
    bands: Mapping[int, float] | None = None,
    after: Mapping[int, float | None] | None = None,
) -> list[Path]:
    """Runs of one controller in several cases and, below, each case minus ``baseline``.

    Top row: every run, the baseline drawn last and dashed so that neither hides the other,
    and the reference. Bottom row: the difference from the baseline, with the band
    ``±bands[index]`` shaded from ``after[index]`` on (the signal's settling band after the
    baseline's transient: a difference inside it does not show in the settling metrics).

    Parameters
    ----------
    results : mapping of case name to SimResult
        Single runs on the same time grid; ``baseline`` is one of the names.
    path : Path
        Output path without suffix.
    baseline : str
        The run the differences are taken from.
    title : str
        Figure title.
    signals : sequence of (state index, reference channel, label, unit)
        Panels to draw.
    bands, after : mapping of state index to float, optional
        Half-width of the band [signal unit] and when it starts [s].

    Returns
    -------
    list of Path
        The files written.
    """
    n = len(signals)
    fig, axes = plt.subplots(2, n, figsize=(4.4 * n, 5.6), squeeze=False, sharex=True)
    base = results[baseline]
    others = [k for k in results if k != baseline]
    for col, (index, channel, label, unit) in enumerate(signals):
        top, bottom = axes[0, col], axes[1, col]
        for name in [*others, baseline]:
            r = results[name]
            dashed = name == baseline
            top.plot(r.t, r.state[:, index], color=colour(name), lw=1.2 if dashed else 1.4,
                     ls="--" if dashed else "-", label=name)  # fmt: skip
        top.plot(base.t, base.reference[:, channel, 0], "k:", lw=1.0, label="reference")
        top.set_ylabel(f"{label} [{unit}]")
        top.grid(True, alpha=0.3)
        top.legend(loc="best", fontsize=7)
        for name in others:
            r = results[name]
            difference = r.state[:, index] - base.state[:, index]
            bottom.plot(r.t, difference, color=colour(name), lw=1.0, label=f"{name} − {baseline}")
        band = (bands or {}).get(index)
        start = (after or {}).get(index)
        if band is not None and start is not None:
            late = base.t >= start
            bottom.fill_between(base.t[late], -band, band, color="#2ca02c", alpha=0.15,
                                label=f"±{band:.3g} {unit}: settling band")  # fmt: skip
            bottom.axvline(start, color="#555555", lw=0.8, ls="--")
        bottom.set_xlabel("time [s]")
        bottom.set_ylabel(f"Δ{label.split()[-1]} [{unit}]")
        bottom.grid(True, alpha=0.3)
        bottom.legend(loc="best", fontsize=7)
    return _save(fig, path, title=title)


def plot_series(
    t: np.ndarray, series: Mapping[str, Mapping[str, np.ndarray]], path: Path, *, title: str = ""
) -> list[Path]:
    """Plot named signals (one panel each) for several runs; write PNG and SVG."""
    names = list(next(iter(series.values())))
    fig, axes = plt.subplots(1, len(names), figsize=(3.6 * len(names), 3.0), squeeze=False)
    for k, (ax, signal) in enumerate(zip(axes.flat, names, strict=True)):
        for run, values in series.items():
            ax.plot(t, values[signal], color=colour(run), lw=1.0, label=run)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(f"s ({signal})")
        ax.grid(True, alpha=0.3)
        if k == 0:
            ax.legend(fontsize=8)
    return _save(fig, path, title=title)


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
        for controller, case in groups:
            rows = (data["controller"] == controller) & (data["case"] == case)
            times = data[f"{signal}_settling_time_s"][rows].astype(float)
            ok = times[np.isfinite(times)]
            missing = int(rows.sum() - ok.size)
            label = f"{controller} ({case})" + (f", {missing} unsettled" if missing else "")
            axes[0, col].hist(ok, bins=40, alpha=0.6, color=colour(str(controller)),
                              label=label, histtype="stepfilled")  # fmt: skip
            boxes.append(ok)
            labels.append(str(controller))
        axes[0, col].set_title(f"{signal} settling time")
        axes[0, col].set_xlabel(f"{signal} settling time [s]")
        axes[0, col].set_ylabel("runs")
        axes[0, col].legend(fontsize=7)
        axes[1, col].boxplot(boxes, tick_labels=labels, showfliers=True)
        axes[1, col].set_ylabel(f"{signal} settling time [s]")
        axes[1, col].tick_params(axis="x", labelsize=7)
    counts = {
        (c, k): int(((data["controller"] == c) & (data["case"] == k)).sum()) for c, k in groups
    }
    sizes = sorted(set(counts.values()))
    per = (
        f"{sizes[0]} runs per controller and case"
        if len(sizes) == 1
        else "runs per controller and case: "
        + ", ".join(f"{c} ({k}) {n}" for (c, k), n in counts.items())
    )
    title = f"Monte Carlo: {per} ({len(groups)} groups, {len(data['run'])} rows)"
    # PNG only: with thousands of outliers an SVG is megabytes and seconds to write.
    return _save(fig, path, (".png",), title=title)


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
    return _save(fig, path)
