"""A sweep's line figure: one metric against the swept value, one line per controller.

Each controller is drawn in its colour of :mod:`quadtrack.report.style`, every panel alike. A
cell that completed and did its task is a filled dot on the line; one that completed but did
not do the task (off the path, not settled) an open dot on the line, at its value; a run that
ended early (diverged, left the envelope) has no value, so the line breaks there and an ``x`` in
the controller's colour marks the swept value at the panel's top edge. Controllers that are not
applicable to the scenario are listed under the title, not drawn.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from quadtrack.report import style

FAILED_RUN_MARKER = "x"  # a run that ended early: at the top edge, at its swept value
PANEL_COLUMNS = 3
LOG_SPAN = 100.0  # a metric whose positive values span more than this many times is drawn log


def plot_metric(
    cells: Sequence[Mapping[str, Any]],
    metric: Any,
    path: Path,
    *,
    controllers: Sequence[str],
    x_label: str,
    title: str,
    ticks: Sequence[tuple[float, str]] = (),
    not_applicable: Mapping[str, str] | None = None,
) -> list[Path]:
    """Draw one metric of a sweep's cells and save it as PNG and SVG next to ``path``.

    Parameters
    ----------
    cells : sequence of mapping
        One per cell that ran: ``controller``, ``panel`` (the panel's title), ``x`` (its
        position on the x axis), ``value`` (None: none), ``success`` (did the task), ``ended``
        (True: the run ended early, without numbers).
    metric : quadtrack.compare.Metric
        What is drawn (its label and unit name the y axis).
    controllers : sequence of str
        The lines, in legend order.
    ticks : sequence of (x, label), optional
        Labelled ticks for values that are not numbers (strings, arrays): their positions.
    not_applicable : mapping, optional
        Controller -> why it is not applicable: listed under the title, not drawn.

    Returns
    -------
    list of Path
        The files written.
    """
    panels = list(dict.fromkeys(c["panel"] for c in cells)) or [""]
    n_cols = min(PANEL_COLUMNS, len(panels))
    n_rows = math.ceil(len(panels) / n_cols)
    fig, axes = plt.subplots(
        n_rows, n_cols, figsize=(1.0 + 4.2 * n_cols, 1.4 + 3.0 * n_rows), squeeze=False,
        sharey=True,
    )  # fmt: skip
    palette = style.colours(controllers)
    ended_any = failed_any = False
    for k, ax in enumerate(axes.flat):
        if k >= len(panels):
            ax.set_visible(False)
            continue
        mine = [c for c in cells if c["panel"] == panels[k]]
        for name in controllers:
            ended, failed = _draw_controller(ax, [c for c in mine if c["controller"] == name],
                                             name, palette[name])  # fmt: skip
            ended_any, failed_any = ended_any or ended, failed_any or failed
        ax.set_title(style.wrap(panels[k], 4.0, 9.0), fontsize=9)
        ax.set_xlabel(x_label)
        if ticks:
            labels = [label for _, label in ticks]
            # Long labels (arrays, names) would run into each other level: tilt them.
            tilt = 30 if sum(len(label) for label in labels) > 60 else 0
            ax.set_xticks([t for t, _ in ticks], labels, fontsize=7, rotation=tilt,
                          ha="right" if tilt else "center")  # fmt: skip
        ax.grid(True, alpha=0.3)
    axes[0, 0].set_ylabel(f"{metric.label} [{metric.unit}]")
    _scale(axes[0, 0], [c["value"] for c in cells])
    extra = []
    if failed_any:
        extra.append(style.line_handle("completed, did not do the task (open dot)", marker="o",
                                       ls="", color="#555555", mfc="white"))  # fmt: skip
    if ended_any:
        extra.append(
            style.line_handle(
                "run ended early (x at the top, at its value)",
                marker=FAILED_RUN_MARKER,
                ls="",
                color="#555555",
            )
        )
    heading = title
    if not_applicable:
        heading += "\nnot applicable, not drawn: " + "; ".join(not_applicable.values())
    style.finish(fig, title=heading, extra=extra)
    return style.save(fig, path)


def _draw_controller(
    ax: Any, cells: Sequence[Mapping[str, Any]], name: str, colour: str
) -> tuple[bool, bool]:
    """Draw one controller's line and marks on ``ax``; whether it has runs that ended early and
    cells that failed the task."""
    if not cells:
        return False, False
    ordered = sorted(cells, key=lambda c: c["x"])
    xs = [c["x"] for c in ordered]
    ys = [math.nan if c["value"] is None else float(c["value"]) for c in ordered]
    ys = [math.nan if math.isinf(y) else y for y in ys]  # never settled: no point on a line
    ax.plot(xs, ys, color=colour, lw=1.6, zorder=3, label=name)
    done = [(c["x"], y) for c, y in zip(ordered, ys, strict=True) if c["success"]]
    missed = [(c["x"], y) for c, y in zip(ordered, ys, strict=True)
              if not c["success"] and not c["ended"]]  # fmt: skip
    ended = [c["x"] for c in ordered if c["ended"]]
    if done:
        ax.plot(*zip(*done, strict=True), ls="", marker="o", ms=4, color=colour, zorder=4)
    if missed:
        ax.plot(*zip(*missed, strict=True), ls="", marker="o", ms=5, color=colour, mfc="white",
                zorder=4)  # fmt: skip
    if ended:
        ax.plot(
            ended,
            [1.0] * len(ended),
            ls="",
            marker=FAILED_RUN_MARKER,
            ms=7,
            mew=1.6,
            color=colour,
            transform=ax.get_xaxis_transform(),
            clip_on=False,
            zorder=6,
        )
    return bool(ended), bool(missed)


def _scale(ax: Any, values: Sequence[float | None]) -> None:
    """A log y axis where the positive values span more than :data:`LOG_SPAN` times."""
    finite = [float(v) for v in values if v is not None and math.isfinite(v)]
    if finite and min(finite) > 0.0 and max(finite) / min(finite) > LOG_SPAN:
        ax.set_yscale("log")
