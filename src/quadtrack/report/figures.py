"""Time-response figures of simulation results: states, inputs, differences and named signals.

The figures of campaigns and searches (:mod:`quadtrack.report.campaign_figures`) and the
drawing of many figures at once (:mod:`quadtrack.report.drawing`) are named here too.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from quadtrack.dynamics import unmix
from quadtrack.engine.result import SimResult
from quadtrack.params import QuadrotorParams
from quadtrack.report import style
from quadtrack.report.campaign_figures import plot_distributions as plot_distributions
from quadtrack.report.campaign_figures import plot_history as plot_history
from quadtrack.report.drawing import Drawing as Drawing
from quadtrack.report.drawing import draw_all as draw_all

if TYPE_CHECKING:
    from quadtrack.scenarios import Scenario

# (state index, reference channel, label, unit) of the six plotted signals, paper Fig. 2 order.
SIGNALS = (
    (0, 0, "roll φ", "rad"),
    (2, 1, "pitch θ", "rad"),
    (4, 2, "yaw ψ", "rad"),
    (8, 4, "x", "m"),
    (10, 5, "y", "m"),
    (6, 3, "z", "m"),
)
# An input axis is cut to the 0.5-99.5 percentile range only where the full range is this many
# times wider (a spike at t = 0); the cut is then marked on the axis and in the panel.
CLIP_RATIO = 4.0
# Height of an event strip under a panel, per run, relative to the panel's height.
STRIP_ROW = 0.06
TITLE_AND_LEGEND = 1.2  # height a figure adds for its title and legend [in]
# The applied input differs from the command where they differ by more than this fraction of
# the command's range (the rotors clip it, or lag behind it).
APPLIED_TOLERANCE = 1e-6
# (label, unit) of the inputs U1..U4 on the input figure's axes.
INPUT_LABELS = (("U1 thrust", "N"), ("U2 roll", "N"), ("U3 pitch", "N"), ("U4 yaw torque", "N m"))
COLOURS = style.COLOURS


def colour(name: str, position: int = 0) -> str:
    """The colour controller ``name`` has in every figure (:func:`quadtrack.report.style.colour`;
    ``position`` is ignored: a colour depends on the name alone)."""
    del position
    return style.colour(name)


def figure_title(results: Mapping[str, SimResult], scenario: Scenario | None, fallback: str) -> str:
    """The title of the figures of saved runs: the scenario's title where the runs are a
    built-in scenario's (:func:`quadtrack.scenarios.match_builtin`), else ``fallback`` (the
    file's name), with the model variant and plant the runs record."""
    first = next(iter(results.values()), None)
    meta = first.metadata if first is not None else {}
    how = ", ".join(
        f"{meta[k]} {word}" for k, word in (("variant", "model"), ("plant", "plant")) if meta.get(k)
    )
    head = scenario.title if scenario is not None and scenario.title else fallback
    return f"{head} ({how})" if how else head


def untracked_signals(
    results: Mapping[str, SimResult], scenario: Scenario | None
) -> tuple[int, ...]:
    """Roll and pitch (states 0 and 2) where their reference channel is not what the runs
    follow, else none: in a step scenario every run's controller flies x and y, so its
    position loop sets roll and pitch (the channels hold 0). On a path the channels hold the
    attitude the path needs, which the loops do follow; unknown runs are left as drawn."""
    from quadtrack.controllers import REGISTRY

    names = {style.controller_of(label, r) for label, r in results.items()}
    if scenario is None or scenario.is_tracking or not names:
        return ()
    if not names <= {*REGISTRY, *scenario.custom}:
        return ()
    return (0, 2) if all(scenario.flies_position(n) for n in names) else ()


def _save(
    fig: Any,
    path: Path,
    suffixes: tuple[str, ...] = (".png", ".svg"),
    *,
    title: str = "",
    extra: Sequence[Any] = (),
) -> list[Path]:
    """Give ``fig`` its one legend (:func:`quadtrack.report.style.finish`) and title, write it
    as PNG and SVG (or ``suffixes``) next to ``path``, atomically, and close it."""
    style.finish(fig, title=title, extra=extra)
    return style.save(fig, path, suffixes)


def _panels(
    n: int, cols: int, strip_rows: int, width: float, height: float
) -> tuple[Any, list[Any], list[Any | None]]:
    """A figure of ``n`` panels in ``cols`` columns; under each, a strip of ``strip_rows`` event
    rows sharing its time axis (none for 0). Returns the figure, the panels and the strips."""
    rows = -(-n // cols)
    strip = STRIP_ROW * strip_rows + 0.04 if strip_rows else 0.0
    # Room for the title and the legend on top of the panels' own height.
    tall = height * rows * (1.0 + strip) + TITLE_AND_LEGEND
    fig, grid = plt.subplots(rows, cols, figsize=(width * cols, tall), squeeze=False)
    panels, strips = [], []
    for k, ax in enumerate(grid.flat):
        if k >= n:
            ax.set_visible(False)
            continue
        below = None
        if strip_rows:
            # A child of the panel, just under it: tight_layout keeps room for it and its
            # labels (an axes' tight box includes its children).
            below = ax.inset_axes((0.0, -0.03 - strip, 1.0, strip), sharex=ax)
            ax.tick_params(labelbottom=False)
            below.set_xlabel("time [s]")
        else:
            ax.set_xlabel("time [s]")
        panels.append(ax)
        strips.append(below)
    return fig, panels, strips


def _masks(
    shading: Mapping[str, Mapping[str, np.ndarray]] | None, labels: Sequence[str]
) -> dict[str, dict[str, np.ndarray]]:
    """The event masks of each run that has an event at some sample."""
    return {
        label: {k: np.asarray(m) for k, m in (shading or {}).get(label, {}).items() if np.any(m)}
        for label in labels
        if any(np.any(m) for m in (shading or {}).get(label, {}).values())
    }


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
    results : mapping of run label to SimResult
        Single-run results on the same time grid; each is drawn in its controller's colour
        (:func:`quadtrack.report.style.run_styles`).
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
        Intervals of events, e.g. ``"rotor saturated"``, ``"tilt clamp"``: drawn as bars in a
        strip under each panel, one row per run that has one.

    Returns
    -------
    list of Path
        The files written.
    """
    styles = style.run_styles(results)
    masks = _masks(shading, list(results))
    windy = next((r for r in results.values() if r.wind is not None), None)
    n = len(signals) + (windy is not None)
    cols = 3 if n > 3 else n
    fig, panels, strips = _panels(n, cols, len(masks), 4.4, 3.0)
    kinds: set[str] = set()
    extra: list[Any] = []
    if windy is not None:
        _wind_panel(panels.pop(), strips.pop(), windy)
    for ax, below, (index, channel, label, unit) in zip(panels, strips, signals, strict=True):
        for name, result in results.items():
            s = styles[name]
            ax.plot(result.t, result.state[:, index], **s, label=name)
            series = (commanded or {}).get(name, {}).get(index)
            if series is not None:
                ax.plot(result.t, series, color=s["color"], lw=1.0, ls=":")
                extra = [style.line_handle("dotted: roll/pitch the position loop commands",
                                           color="#555555", lw=1.0, ls=":")]  # fmt: skip
        if index not in untracked:
            first = next(iter(results.values()))
            style.reference_line(ax, first.t, first.reference[:, channel, 0])
        else:
            # Above the panel, not in it: a note inside would cover the curves.
            ax.set_title("no reference: the position loop sets it", loc="right", fontsize=7,
                         color="#555555")  # fmt: skip
        ax.set_ylabel(f"{label} [{unit}]")
        ax.grid(True, alpha=0.3)
        if below is not None:
            kinds |= style.event_strip(
                below, {k: results[k].t for k in masks}, masks, {k: styles[k] for k in masks}
            )
    return _save(fig, path, title=title, extra=[*extra, *style.event_handles(kinds)])


def _wind_panel(ax: Any, below: Any, result: SimResult) -> None:
    """The wind a run flew in, earth frame, in its own panel (every run of a figure flies the
    same air: one scenario, one seed)."""
    assert result.wind is not None
    for k, (label, look) in enumerate(style.WIND):
        ax.plot(result.t, result.wind[:, k], lw=1.0, label=label, **look)
    ax.set_ylabel("wind [m/s]")
    ax.grid(True, alpha=0.3)
    if below is not None:  # no events to show under it
        below.set_visible(False)
        ax.tick_params(labelbottom=True)
        ax.set_xlabel("time [s]")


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


def applied_inputs(result: SimResult, params: QuadrotorParams) -> np.ndarray:
    """The inputs ``(U1..U4)`` the rotors produced, ``(n_samples, 4)`` [N, N, N, N m]: the
    mixer (:func:`quadtrack.dynamics.unmix`) of the recorded rotor speeds."""
    return np.asarray(unmix(result.rotor_speeds, params))


def _applied_by_run(
    results: Mapping[str, SimResult],
    params: QuadrotorParams | Mapping[str, QuadrotorParams] | None,
) -> dict[str, np.ndarray | None]:
    """Each run's applied inputs (:func:`applied_inputs`), None where its vehicle is unknown.

    The vehicle is ``params`` (one for all runs, or one per run label), else the run's
    recorded ``metadata["params"]`` (:meth:`SimResult.vehicle`).
    """
    applied: dict[str, np.ndarray | None] = {}
    for name, result in results.items():
        vehicle = params.get(name) if isinstance(params, Mapping) else params
        vehicle = vehicle or result.vehicle()
        applied[name] = None if vehicle is None else applied_inputs(result, vehicle)
    return applied


def _draw_input(
    ax: Any,
    k: int,
    results: Mapping[str, SimResult],
    styles: Mapping[str, dict[str, Any]],
    applied: Mapping[str, np.ndarray | None],
) -> tuple[list[np.ndarray], bool]:
    """Draw input ``k`` of every run on ``ax``: the applied input solid and the command dashed
    where it differs, or the command alone where the vehicle is unknown.

    Returns the series drawn and whether a command was drawn beside its applied input.
    """
    drawn = []
    differs = False
    for name, result in results.items():
        s = styles[name]
        command = result.inputs[:, k]
        real = applied[name]
        if real is None:
            ax.plot(result.t, command, **s, label=name)
            drawn.append(command)
            continue
        ax.plot(result.t, real[:, k], **s, label=name)
        drawn.append(real[:, k])
        scale = float(np.nanmax(np.abs(command))) if command.size else 0.0
        if np.nanmax(np.abs(command - real[:, k]), initial=0.0) > APPLIED_TOLERANCE * (
            scale + 1e-12
        ):
            ax.plot(result.t, command, color=s["color"], lw=0.8, ls=(0, (3, 2)), alpha=0.8,
                    zorder=s["zorder"] - 0.5)  # fmt: skip
            drawn.append(command)
            differs = True
    return drawn, differs


def _fit_input_axis(
    ax: Any,
    k: int,
    results: Mapping[str, SimResult],
    styles: Mapping[str, dict[str, Any]],
    applied: Mapping[str, np.ndarray | None],
    drawn: Sequence[np.ndarray],
) -> None:
    """Limit the axis of input ``k`` to the finite values ``drawn`` (:func:`_clip_limits`).

    An axis cut short of a spike is marked: triangles at the edge where a run's curve leaves
    it, and the full range written above the panel.
    """
    finite = np.concatenate(drawn)
    finite = finite[np.isfinite(finite)]
    if not finite.size:
        return
    lo, hi, clipped = _clip_limits(finite)
    ax.set_ylim(lo, hi)
    if not clipped:
        return
    for name, result in results.items():
        real = applied[name]
        u = result.inputs[:, k] if real is None else real[:, k]
        for mask, edge, marker in ((u > hi, hi, "^"), (u < lo, lo, "v")):
            if mask.any():
                ax.plot(result.t[mask], np.full(mask.sum(), edge), marker,
                        color=styles[name]["color"], ms=5, clip_on=False)  # fmt: skip
    # Above the panel, not in it: the note would cover the curves.
    ax.set_title(f"axis cut (▲▼ beyond it); full range {finite.min():.3g} to "
                 f"{finite.max():.3g} {INPUT_LABELS[k][1]}", loc="left", fontsize=7,
                 color="#aa0000")  # fmt: skip


def _input_handles(known: bool, differs: bool) -> list[Any]:
    """Legend entries saying what the input figure's solid and dashed lines are."""
    if not known:
        return [style.line_handle("the law's command (vehicle unknown: applied not drawn)",
                                  color="#555555", lw=1.2)]  # fmt: skip
    handles = [style.line_handle("solid: applied (mixer of the rotor speeds)",
                                 color="#555555", lw=1.3)]  # fmt: skip
    if differs:
        handles.append(style.line_handle("dashed: the law's command, where the rotors "
                                         "do not deliver it", color="#555555", lw=0.9,
                                         ls=(0, (3, 2))))  # fmt: skip
    return handles


def plot_inputs(
    results: Mapping[str, SimResult],
    path: Path,
    *,
    title: str = "",
    shading: Mapping[str, Mapping[str, np.ndarray]] | None = None,
    params: QuadrotorParams | Mapping[str, QuadrotorParams] | None = None,
) -> list[Path]:
    """Plot the four inputs U1..U4 of several controllers; write PNG and SVG.

    Where the vehicle is known (``params``, one for all runs or one per run label, or the
    run's recorded ``metadata["params"]``), the solid line is the *applied* input, the mixer
    of the recorded rotor speeds, and the law's *command* is drawn dashed where it differs
    (the rotors clip it at a speed limit, or lag behind it). Without the vehicle only the
    command is drawn, and the axes say so. An axis cut short of a spike is marked: triangles
    at the edge where the curve leaves it, and the full range written in the panel.
    ``shading`` as in :func:`plot_responses`.
    """
    styles = style.run_styles(results)
    masks = _masks(shading, list(results))
    fig, panels, strips = _panels(4, 2, len(masks), 5.0, 3.0)
    applied = _applied_by_run(results, params)
    known = all(a is not None for a in applied.values())
    differs = False
    kinds: set[str] = set()
    for k, (ax, below) in enumerate(zip(panels, strips, strict=True)):
        drawn, apart = _draw_input(ax, k, results, styles, applied)
        differs |= apart
        word = "applied" if known else "command"
        ax.set_ylabel(f"{INPUT_LABELS[k][0]} {word} [{INPUT_LABELS[k][1]}]")
        ax.grid(True, alpha=0.3)
        _fit_input_axis(ax, k, results, styles, applied, drawn)
        if below is not None:
            kinds |= style.event_strip(
                below, {n: results[n].t for n in masks}, masks, {n: styles[n] for n in masks}
            )
    extra = _input_handles(known, differs)
    return _save(fig, path, title=title, extra=[*extra, *style.event_handles(kinds)])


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

    Top row: every run, the baseline on top, the others thinner and in a darker shade of the
    controller's colour underneath, and the reference (dotted).
    Bottom row: the difference from the baseline, with the band
    ``±bands[index]`` shaded from ``after[index]`` on (the signal's settling band after the
    baseline's transient: a difference inside it does not show in the settling metrics), its
    start marked by a vertical line.

    Parameters
    ----------
    results : mapping of case name to SimResult
        Single runs on the same time grid; ``baseline`` is one of the names. The controller
        is the runs' ``metadata["controller"]``: its colour, the cases' shades.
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
    fig, axes = plt.subplots(2, n, figsize=(4.6 * n, 5.8), squeeze=False, sharex=True)
    base = results[baseline]
    others = [k for k in results if k != baseline]
    controller = style.controller_of(baseline, base)
    # The baseline as the controller's first case (solid, on top), the others as its later
    # cases (:func:`quadtrack.report.style.styles_for`).
    styles = style.styles_for(dict.fromkeys([baseline, *others], controller))
    extra: list[Any] = []
    for col, (index, channel, label, unit) in enumerate(signals):
        top, bottom = axes[0, col], axes[1, col]
        for name in [baseline, *others]:
            r = results[name]
            top.plot(r.t, r.state[:, index], **styles[name], label=f"{controller}, {name}")
        style.reference_line(top, base.t, base.reference[:, channel, 0], ls=":", lw=1.2)
        top.set_ylabel(f"{label} [{unit}]")
        top.grid(True, alpha=0.3)
        for name in others:
            r = results[name]
            difference = r.state[:, index] - base.state[:, index]
            bottom.plot(r.t, difference, color=styles[name]["color"], lw=1.0,
                        label=f"difference: {name} − {baseline}")  # fmt: skip
        band = (bands or {}).get(index)
        start = (after or {}).get(index)
        if band is not None and start is not None:
            late = base.t >= start
            bottom.fill_between(base.t[late], -band, band, color="#2ca02c", alpha=0.15,
                                label="settling band (± the signal's 2 % band), "
                                "from the end of the transient")  # fmt: skip
            bottom.axvline(start, color="#555555", lw=0.8, ls="--")
            extra = [style.line_handle("vertical dashed line: end of the transient (the "
                                       "baseline's settling time)", color="#555555", lw=0.8,
                                       ls="--")]  # fmt: skip
        bottom.set_xlabel("time [s]")
        bottom.set_ylabel(f"Δ{label.split()[-1]} [{unit}]")
        bottom.grid(True, alpha=0.3)
    return _save(fig, path, title=title, extra=extra)


def plot_series(
    t: np.ndarray,
    series: Mapping[str, Mapping[str, np.ndarray]],
    path: Path,
    *,
    title: str = "",
    units: Mapping[str, str] | None = None,
    controller: str = "",
) -> list[Path]:
    """Plot named signals (one panel each) for several runs; write PNG and SVG.

    ``series`` maps a run (a case of ``controller``, or a controller) to {signal: values};
    ``units`` gives each signal's unit (the y label is ``"s (signal) [unit]"``).
    """
    names = list(next(iter(series.values())))
    fig, axes = plt.subplots(1, len(names), figsize=(3.8 * len(names), 3.2), squeeze=False)
    runs = list(series)
    styles = style.styles_for(
        dict.fromkeys(runs, controller) if controller else {r: r for r in runs}
    )
    for ax, signal in zip(axes.flat, names, strict=True):
        for run in runs:
            ax.plot(t, series[run][signal], **styles[run],
                    label=f"{controller}, {run}" if controller else run)  # fmt: skip
        ax.set_xlabel("time [s]")
        unit = (units or {}).get(signal)
        ax.set_ylabel(f"s ({signal})" + (f" [{unit}]" if unit else ""))
        ax.grid(True, alpha=0.3)
    return _save(fig, path, title=title)
