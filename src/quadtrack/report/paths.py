"""Figures of a path flown: 3-D path, top and side views, 3-D position error against time.

Positions are in the earth frame of :mod:`quadtrack.dynamics` (z up) [m]: the vehicle's
``(x, y, z)`` are state columns 8, 10 and 6, the reference's are channels 4, 5 and 3 of
``SimResult.reference``. Every spatial axis has one scale (a circle is drawn as a circle).
A run that did not complete is drawn up to its last good sample, which is marked with an ×;
its legend entry says how it ended.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import MaxNLocator

from quadtrack.engine.result import SimResult, Status
from quadtrack.metrics import tracking_metrics
from quadtrack.report import style
from quadtrack.report.figures import _save

POSITION_STATES = (8, 10, 6)  # x, y, z in the state vector
POSITION_CHANNELS = (4, 5, 3)  # x, y, z in the reference's channel axis
AXIS_NAMES = ("x", "y", "z")
# The reference moves horizontally when its x-y speed exceeds PATH_SPEED on at least
# PATH_FRACTION of the samples: a path, not a regulation step (a step's rate is 0).
PATH_SPEED = 1e-3  # [m/s]
PATH_FRACTION = 0.25
TRANSIENT = 3.0  # default transient window of the error figure [s]
FLOOR = 0.1  # a flat axis of the 3-D box spans at least this fraction of the widest one
ZOOM = 1.15  # the 3-D box fills more of its axes than Matplotlib's default (1)


def positions(result: SimResult) -> np.ndarray:
    """Vehicle positions ``(n_samples, 3)`` [m], columns x, y, z (earth frame, z up)."""
    return np.stack([result.state[..., k] for k in POSITION_STATES], axis=-1)


def reference_positions(result: SimResult) -> np.ndarray:
    """Reference positions ``(n_samples, 3)`` [m], columns x, y, z (earth frame, z up)."""
    return np.stack([result.reference[:, k, 0] for k in POSITION_CHANNELS], axis=-1)


def position_error(result: SimResult) -> np.ndarray:
    """3-D position error ``‖p − p_ref‖`` per sample ``(n_samples,)`` [m]."""
    return np.asarray(
        np.linalg.norm(positions(result) - reference_positions(result), axis=-1), dtype=float
    )


def is_path(results: Mapping[str, SimResult]) -> bool:
    """Whether the runs' reference is a path: it moves in x or y most of the time.

    True when, in some run, the reference's horizontal speed ``√(ẋ_ref² + ẏ_ref²)`` exceeds
    :data:`PATH_SPEED` (1 mm/s) on at least :data:`PATH_FRACTION` (a quarter) of the samples.
    A step in x or y has zero reference rate (a regulation step, not a path); a helix, a
    figure-8 or a waypoint path moves all the time.
    """
    for result in results.values():
        rates = result.reference[:, [POSITION_CHANNELS[0], POSITION_CHANNELS[1]], 1]
        speed = np.hypot(rates[:, 0], rates[:, 1])
        if speed.size and np.mean(speed > PATH_SPEED) >= PATH_FRACTION:
            return True
    return False


def singles(results: Mapping[str, SimResult]) -> dict[str, SimResult]:
    """``results`` with every batch split into its runs, named ``"LABEL [run K]"``.

    Each run is truncated at its last good sample (:meth:`SimResult.run`).
    """
    out: dict[str, SimResult] = {}
    for label, result in results.items():
        if result.is_batch:
            out.update({f"{label} [run {k}]": result.run(k) for k in range(result.n_runs)})
        else:
            out[label] = result
    return out


def run_colours(results: Mapping[str, SimResult]) -> dict[str, dict[str, Any]]:
    """The colour and line style of each run (:func:`quadtrack.report.style.run_styles`): its
    controller's colour, the cases of one controller told apart by line style."""
    return style.run_styles(results)


def _ending(result: SimResult) -> str | None:
    """How a run that did not complete ended (``"diverged at t = 4.2 s"``), else None."""
    status = result.statuses()[0]
    if status is Status.COMPLETED:
        return None
    return f"{status.name.lower()} at t = {float(np.atleast_1d(result.t_end)[0]):.3g} s"


def _label(name: str, result: SimResult) -> str:
    ending = _ending(result)
    return name if ending is None else f"{name} (× {ending})"


def _longest(results: Mapping[str, SimResult]) -> SimResult:
    """The run with the most samples: its reference covers the others' (a run that ended
    early carries its reference only up to its end)."""
    return max(results.values(), key=lambda r: r.t.size)


def _spans(points: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Centre and span [m] per axis of a box holding ``points`` (arrays ``(n, 3)``), 5 % padded;
    an axis narrower than :data:`FLOOR` of the widest is widened (one scale is kept)."""
    stacked = np.concatenate([p[np.isfinite(p).all(axis=1)] for p in points])
    lo, hi = stacked.min(axis=0), stacked.max(axis=0)
    centre = (lo + hi) / 2.0
    span = hi - lo
    widest = max(float(span.max()), 1e-3)
    span = np.maximum(span, FLOOR * widest) * 1.1
    return centre, span


def _box(ax: Any, centre: np.ndarray, span: np.ndarray, *, zoom: float = ZOOM) -> None:
    """Set a 3-D axes to the box ``centre ± span / 2`` [m] on one scale, ticks spaced to fit.

    The box's proportions are the spans (``set_box_aspect``); a short axis (a flat path's z)
    gets fewer ticks, so that its labels do not run into each other.
    """
    for k, setter in enumerate((ax.set_xlim, ax.set_ylim, ax.set_zlim)):
        setter(centre[k] - span[k] / 2, centre[k] + span[k] / 2)
    ax.set_box_aspect(tuple(float(s) for s in span), zoom=zoom)
    widest = float(span.max())
    for axis, extent in zip((ax.xaxis, ax.yaxis, ax.zaxis), span, strict=True):
        axis.set_major_locator(MaxNLocator(nbins=max(2, round(7 * float(extent) / widest))))


def _draw_runs(
    ax: Any,
    results: Mapping[str, SimResult],
    columns: tuple[int, ...],
    colours: dict[str, dict[str, Any]],
) -> None:
    """Each run's path on the ``columns`` of (x, y, z), its end marked with × if it failed."""
    for name, result in results.items():
        p = positions(result)
        c = colours[name]["color"]
        ax.plot(*(p[:, k] for k in columns), color=c, ls=colours[name]["ls"], lw=1.4,
                label=_label(name, result))  # fmt: skip
        if _ending(result) is not None and len(p):
            ax.plot(*(p[-1:, k] for k in columns), "x", color=c, ms=10, mew=2.5)


def _failure_handle(runs: Mapping[str, SimResult]) -> list[Any]:
    """The legend entry of the × that ends a failed run, where one is drawn."""
    if all(_ending(r) is None for r in runs.values()):
        return []
    return [style.line_handle("× where a run ended early", color="#333333", marker="x",
                              ls="none", ms=8, mew=2)]  # fmt: skip


def plot_path_3d(results: Mapping[str, SimResult], path: Path, *, title: str = "") -> list[Path]:
    """The 3-D path of each run and the reference; write PNG and SVG.

    Parameters
    ----------
    results : mapping of run name to SimResult
        Runs following the same reference; a batch is split into its runs.
    path : Path
        Output path without suffix; ``.png`` and ``.svg`` are written atomically.
    title : str
        Figure title.

    Returns
    -------
    list of Path
        The files written.

    Notes
    -----
    Earth frame, z up [m]. The reference is dashed black, drawn over the runs, each run in
    its controller's colour (:func:`run_colours`). The box's proportions are the data's spans
    (``set_box_aspect``), so the three axes share one scale.
    """
    runs = singles(results)
    colours = run_colours(runs)
    ref = reference_positions(_longest(runs))
    fig = plt.figure(figsize=(10.5, 6.0))
    ax = fig.add_subplot(projection="3d")
    ax.computed_zorder = False  # the reference stays on top of the runs that hide it
    style.reference_line(ax, ref[:, 0], ref[:, 1], ref[:, 2])
    _draw_runs(ax, runs, (0, 1, 2), colours)
    centre, span = _spans([ref, *(positions(r) for r in runs.values())])
    _box(ax, centre, span)
    ax.set_xlabel("x [m]", labelpad=9)
    ax.set_ylabel("y [m]", labelpad=9)
    ax.set_zlabel("z [m]")
    return _save(fig, path, title=title, extra=_failure_handle(runs))


def plot_path_views(results: Mapping[str, SimResult], path: Path, *, title: str = "") -> list[Path]:
    """Top (x-y) and side (x-z, y-z) views of each run's path and the reference.

    Parameters as in :func:`plot_path_3d`. Each panel has equal scales on its two axes
    (``set_aspect("equal")``); one legend under the three.

    Returns
    -------
    list of Path
        The files written.
    """
    runs = singles(results)
    colours = run_colours(runs)
    ref = reference_positions(_longest(runs))
    fig, axes = plt.subplots(1, 3, figsize=(15.0, 5.0), squeeze=False)
    views = (((0, 1), "top view (x-y)"), ((0, 2), "side view (x-z)"), ((1, 2), "side view (y-z)"))
    for ax, (columns, name) in zip(axes.flat, views, strict=True):
        style.reference_line(ax, ref[:, columns[0]], ref[:, columns[1]])
        _draw_runs(ax, runs, columns, colours)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"{AXIS_NAMES[columns[0]]} [m]")
        ax.set_ylabel(f"{AXIS_NAMES[columns[1]]} [m]")
        ax.set_title(name, fontsize=10)
        ax.grid(True, alpha=0.3)
    return _save(fig, path, title=title, extra=_failure_handle(runs))


def plot_position_error(
    results: Mapping[str, SimResult],
    path: Path,
    *,
    title: str = "",
    transient: float = TRANSIENT,
    log: bool | None = None,
) -> list[Path]:
    """The 3-D position error ``‖p − p_ref‖`` [m] of each run against time [s].

    Parameters
    ----------
    results : mapping of run name to SimResult
        Runs to draw; a batch is split into its runs.
    path : Path
        Output path without suffix; ``.png`` and ``.svg`` are written atomically.
    title : str
        Figure title.
    transient : float
        The transient window [s] from the first sample, shaded grey; the legend gives each
        completed run's RMS error after it, as :func:`quadtrack.metrics.tracking_metrics`
        computes it (``quadtrack run --json``'s number). 0 draws no window (the RMS is then
        over the whole run).
    log : bool, optional
        ``False``: one panel, linear error axis; ``True``: one panel, logarithmic (samples of
        exactly zero error are not drawn); ``None`` (default): both, linear above log (a
        transient of decimetres and a tracking error of micrometres are both readable).

    Returns
    -------
    list of Path
        The files written.
    """
    runs = singles(results)
    colours = run_colours(runs)
    scales = ("linear", "log") if log is None else ("log",) if log else ("linear",)
    fig, axes = plt.subplots(len(scales), 1, figsize=(10.0, 3.6 * len(scales)), squeeze=False,
                             sharex=True)  # fmt: skip
    t0 = min(float(r.t[0]) for r in runs.values() if r.t.size)
    for ax, scale in zip(axes[:, 0], scales, strict=True):
        if transient > 0:
            ax.axvspan(t0, t0 + transient, color="#999999", alpha=0.18, lw=0,
                       label=f"transient (first {transient:g} s)")  # fmt: skip
        for name, result in runs.items():
            error = position_error(result)
            ended = _ending(result) is not None
            rms = ""
            if not ended and result.t.size and transient < float(result.t[-1]):
                value = tracking_metrics(result, transient)["rms_position_error_m"]
                rms = f": RMS {1e3 * value:.3g} mm"  # as 'quadtrack run' prints it
            shown = error if scale == "linear" else np.where(error > 0, error, np.nan)
            c = colours[name]["color"]
            ax.plot(result.t, shown, color=c, ls=colours[name]["ls"], lw=1.3,
                    label=_label(name, result) + rms)  # fmt: skip
            if ended and error.size:
                ax.plot(result.t[-1:], shown[-1:], "x", color=c, ms=10, mew=2.5)
        if scale == "log":
            ax.set_yscale("log")
        else:
            ax.set_ylim(bottom=0.0)
        ax.set_ylabel("‖p − p_ref‖ [m]" + (" (log scale)" if scale == "log" else ""))
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    heading = f"RMS after {transient:g} s" if transient > 0 else "RMS"
    axes[0, 0].set_title(f"3-D position error (legend: each run's {heading})", fontsize=10)
    return _save(fig, path, title=title, extra=_failure_handle(runs))


def plot_path_figures(
    results: Mapping[str, SimResult], stem: Path, *, title: str = ""
) -> list[Path]:
    """The three path figures, when the runs follow a path (:func:`is_path`), else none.

    Written as ``STEM_path3d``, ``STEM_path_views`` and ``STEM_position_error`` (PNG and SVG)
    with the default transient window; returns the files written.
    """
    if not is_path(results):
        return []
    written: list[Path] = []
    for suffix, function in (
        ("path3d", plot_path_3d),
        ("path_views", plot_path_views),
        ("position_error", plot_position_error),
    ):
        written += function(results, stem.with_name(f"{stem.name}_{suffix}"), title=title)
    return written
