"""One look for every figure quadtrack draws: colours, the reference, legends, event strips.

A controller is drawn in one colour in every figure (responses, inputs, paths, errors, Monte
Carlo, tuning, animation): the colour comes from :data:`COLOURS`, keyed by the controller's
name, never from the order in which runs are drawn. A name not in the table (a user's
controller) gets a colour of :data:`SPARE_COLOURS` picked by a hash of the name, so it is the
same in every process and every run; :func:`colours` moves a name whose hashed colour another
name of the same figure already holds to the next free one, in sorted-name order, so that the
figures of one run (which draw the same names) agree.

The reference is drawn in :data:`REFERENCE` style (black, dashed, *over* the runs, thin), a
colour no controller has, so that a run lying on it cannot hide it. Several cases of one
controller keep the controller's hue and differ by shade (:data:`CASE_SHADES`) and width.

Each figure has one legend (:func:`finish`), below the panels, outside every axes, listing
each item once. Event intervals (rotor saturation, the tilt clamp) are thin bars in a strip
under a panel, one row per run (:func:`event_strip`), not bands across the data.
"""

from __future__ import annotations

import textwrap
import zlib
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.layout_engine import TightLayoutEngine
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from quadtrack.io import atomic_path

# The built-in controllers, in the registry's order: tab10 without its grey and black-ish
# members, so that the reference's black is nobody's colour.
COLOURS = {
    "smc-bs": "#1f77b4",
    "lqr": "#d62728",
    "backstepping": "#2ca02c",
    "pid": "#ff7f0e",
    "pd": "#8c564b",
    "sta-smc": "#9467bd",
    "ntsmc": "#17becf",
    "geometric": "#e377c2",
}
# Colours for any other name (a user's controller): distinct from the table and the reference.
SPARE_COLOURS = (
    "#bcbd22",
    "#393b79",
    "#637939",
    "#8c6d31",
    "#843c39",
    "#7b4173",
    "#3182bd",
    "#e6550d",
    "#31a354",
    "#756bb1",
)
REFERENCE = {"color": "#000000", "lw": 1.0, "ls": (0, (5, 3)), "zorder": 5, "label": "reference"}
# Shades of a controller's colour for its cases (case 0 the colour itself, then darker, then
# lighter): all solid, since a dashed line means a command (inputs) or the reference.
# The wind's components: greys apart from every controller's colour, told apart by dashes.
WIND = (
    ("wind x", {"color": "#444444", "ls": "-"}),
    ("wind y", {"color": "#444444", "ls": "--"}),
    ("wind z", {"color": "#999999", "ls": "-."}),
)
CASE_SHADES = (1.0, 0.55, 1.45, 0.35)
EVENT_HATCHES = {"rotor saturated": "", "tilt clamp": "////"}
EVENT_ALPHA = {"rotor saturated": 0.85, "tilt clamp": 0.45}
LEGEND_FONTSIZE = 8
DPI = 130


def controller_of(label: str, result: Any = None) -> str:
    """The controller a run label names: the result's ``metadata["controller"]`` where it has
    one, else the label up to ``" | "`` (``"smc-bs | nominal"`` -> ``"smc-bs"``)."""
    metadata = getattr(result, "metadata", None) or {}
    name = metadata.get("controller")
    return str(name) if name else label.split(" | ")[0].split(" [run ")[0]


def _hashed(name: str) -> int:
    """A hash of ``name`` that is the same in every process (``hash`` of a str is salted)."""
    return zlib.crc32(name.encode("utf-8"))


def colour(name: str) -> str:
    """The colour of controller ``name`` (a hex string): the table's, or a spare one by hash."""
    if name in COLOURS:
        return COLOURS[name]
    return SPARE_COLOURS[_hashed(name) % len(SPARE_COLOURS)]


def colours(names: Iterable[str]) -> dict[str, str]:
    """The colour of each controller name of one figure, no two names sharing one.

    Table names keep their colour; the others take their hashed spare colour, or, where a
    name earlier in sorted order holds it, the next free spare colour (beyond the spare
    colours: hues spread by the golden angle).
    """
    unique = list(dict.fromkeys(names))
    out = {n: COLOURS[n] for n in unique if n in COLOURS}
    taken = set(out.values())
    for k, name in enumerate(sorted(n for n in unique if n not in COLOURS)):
        start = _hashed(name) % len(SPARE_COLOURS)
        free = [
            SPARE_COLOURS[(start + j) % len(SPARE_COLOURS)]
            for j in range(len(SPARE_COLOURS))
            if SPARE_COLOURS[(start + j) % len(SPARE_COLOURS)] not in taken
        ]
        if free:
            out[name] = free[0]
        else:
            hue = (0.13 + 0.618034 * k) % 1.0
            r, g, b = (float(v) for v in matplotlib.colors.hsv_to_rgb((hue, 0.8, 0.55)))
            out[name] = matplotlib.colors.to_hex((r, g, b))
        taken.add(out[name])
    return {n: out[n] for n in unique}


def run_styles(results: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Colour, line style, width and drawing order of each run label of one figure.

    A run takes its controller's colour (:func:`colours`; the controller is
    :func:`controller_of` the label and result). The first run of a controller is drawn
    on top; its second, third … run (other cases) in the next shade of the same colour
    (:data:`CASE_SHADES`), thinner and underneath, so that a noisy case does not hide a clean
    one. Every run is solid: dashes mean a command or the reference.
    """
    return styles_for({label: controller_of(label, r) for label, r in results.items()})


def styles_for(controllers: Mapping[str, str]) -> dict[str, dict[str, Any]]:
    """:func:`run_styles` of run labels whose controllers are given (label -> controller)."""
    palette = colours(controllers.values())
    seen: dict[str, int] = {}
    out = {}
    for label, name in controllers.items():
        k = seen.get(name, 0)
        seen[name] = k + 1
        out[label] = {
            "color": shade(palette[name], CASE_SHADES[k % len(CASE_SHADES)]),
            "ls": "-",
            "lw": 1.6 if k == 0 else 1.0,
            "zorder": 3 if k == 0 else 2,
        }
    return out


def shade(colour_: str, factor: float) -> str:
    """``colour_`` darker (``factor`` < 1: RGB scaled) or lighter (> 1: mixed towards white by
    ``factor − 1``); 1 gives it back."""
    rgb = np.asarray(matplotlib.colors.to_rgb(colour_))
    mixed = rgb * factor if factor <= 1.0 else rgb + (1.0 - rgb) * min(factor - 1.0, 1.0)
    r, g, b = (float(v) for v in mixed)
    return str(matplotlib.colors.to_hex((r, g, b)))


def reference_line(ax: Any, x: Any, y: Any, *z: Any, **overrides: Any) -> Any:
    """Draw the reference on ``ax`` (2-D, or 3-D with ``z``) in :data:`REFERENCE` style."""
    style = {**REFERENCE, **overrides}
    return ax.plot(x, y, *z, color=style.pop("color"), lw=style.pop("lw"), ls=style.pop("ls"),
                   **style)[0]  # fmt: skip


def intervals(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Time intervals [s] over which ``mask`` holds (each sample covers one sample period)."""
    step = float(t[1] - t[0]) if t.size > 1 else 0.0
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return [
        (float(t[a]), float(t[b - 1]) + step) for a, b in zip(edges[::2], edges[1::2], strict=True)
    ]


def event_strip(
    ax: Any,
    t: Mapping[str, np.ndarray],
    masks: Mapping[str, Mapping[str, np.ndarray]],
    styles: Mapping[str, Mapping[str, Any]],
) -> set[str]:
    """Draw the event intervals of each run as bars, one row per run; the kinds drawn.

    Parameters
    ----------
    ax : Axes
        The strip, sharing its time axis with the panel above it.
    t : mapping of run label to ndarray (n_samples,)
        Each run's sample times [s].
    masks : mapping of run label to {kind: bool ndarray (n_samples,)}
        The samples at which each kind of event is active.
    styles : mapping of run label to {"color": …}
        The runs' styles (:func:`run_styles`); the rows are in this order, top first.
    """
    rows = list(styles)
    drawn: set[str] = set()
    for row, label in enumerate(rows):
        kinds = [k for k, m in (masks.get(label) or {}).items() if np.any(m)]
        height = 0.8 / max(len(kinds), 1)
        for j, kind in enumerate(kinds):
            spans = [(a, b - a) for a, b in intervals(t[label], np.asarray(masks[label][kind]))]
            y = len(rows) - 1 - row - 0.4 + j * height
            ax.broken_barh(spans, (y, height), facecolor=styles[label]["color"],
                           alpha=EVENT_ALPHA.get(kind, 0.6), hatch=EVENT_HATCHES.get(kind, "xx"),
                           edgecolor="white", lw=0.0)  # fmt: skip
            drawn.add(kind)
    ax.set_ylim(-0.6, len(rows) - 0.4)
    ax.set_yticks(range(len(rows)), [_short(r) for r in reversed(rows)], fontsize=6)
    ax.tick_params(axis="y", length=0)
    ax.grid(True, axis="x", alpha=0.3)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    return drawn


def _short(label: str, width: int = 24) -> str:
    return label if len(label) <= width else label[: width - 1] + "…"


def event_handles(kinds: Iterable[str]) -> list[Any]:
    """Legend entries of the event kinds drawn in strips (grey: the bar takes the run's
    colour)."""
    return [
        Patch(facecolor="#777777", alpha=EVENT_ALPHA.get(k, 0.6), hatch=EVENT_HATCHES.get(k, "xx"),
              edgecolor="white", label=f"{k} (bar under the panel, in the run's colour)")
        for k in sorted(kinds)
    ]  # fmt: skip


def line_handle(label: str, **style: Any) -> Line2D:
    """A legend entry for a line that is drawn without a label."""
    return Line2D([], [], label=label, **style)


def collect(fig: Any) -> tuple[list[Any], list[str]]:
    """Every labelled artist of ``fig``'s axes, each label once, in drawing order."""
    handles: dict[str, Any] = {}
    for ax in fig.axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            if label and not label.startswith("_"):
                handles.setdefault(label, handle)
    return list(handles.values()), list(handles)


def finish(
    fig: Any,
    *,
    title: str = "",
    extra: Sequence[Any] = (),
    columns: int | None = None,
) -> Any:
    """Give ``fig`` its one legend, under the panels and outside every axes, and lay it out.

    The legend lists each label of every axes once, then ``extra`` handles (entries for
    artists drawn without a label). The panels are laid out above it (``tight_layout`` in
    the rectangle the legend leaves free), so no legend covers data. ``columns`` fixes the
    legend's columns (default: as many as fit the figure's width, at most 6); ``title`` is
    wrapped to the figure's width. Returns the legend (None when there is nothing to list).
    """
    handles, labels = collect(fig)
    for handle in extra:
        if handle.get_label() not in labels:
            handles.append(handle)
            labels.append(handle.get_label())
    if title:
        fig.suptitle(wrap(title, fig.get_figwidth()), fontsize=11)
    legend = None
    if handles:
        # As many columns as fit the figure's width (measured, not guessed), at most 6.
        renderer = fig.canvas.get_renderer()
        for ncol in range(columns or min(len(handles), 6), 0, -1):
            if legend is not None:
                legend.remove()
            legend = fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 0.0),
                                ncol=ncol, fontsize=LEGEND_FONTSIZE, frameon=False)  # fmt: skip
            if columns or legend.get_window_extent(renderer).width <= 0.98 * fig.bbox.width:
                break
    layout(fig, legend)
    return legend


def wrap(text: str, width: float, fontsize: float = 11.0) -> str:
    """``text`` broken into lines that fit ``width`` inches at ``fontsize`` points (a title
    wider than its figure would be cut at the frame's edges)."""
    chars = max(20, int(width * 72 / (0.56 * fontsize)))
    return "\n".join(textwrap.fill(line, chars) for line in text.splitlines())


def layout(fig: Any, legend: Any = None) -> None:
    """``tight_layout`` in the part of the figure above ``legend`` (all of it without one)."""
    bottom = 0.0
    if legend is not None:
        # The legend's box needs a renderer, not a drawn figure: drawing every line of the
        # panels first cost a third of a report figure's time.
        box = legend.get_window_extent(fig.canvas.get_renderer())
        box = box.transformed(fig.transFigure.inverted())
        bottom = min(0.5, float(box.y1) + 0.01)
    # The engine's layout applied once, as Figure.tight_layout does, without leaving a layout
    # engine on the figure: with one, every savefig draws the whole figure once more first.
    TightLayoutEngine(rect=(0.0, bottom, 1.0, 1.0)).execute(fig)


def save(fig: Any, path: Path, suffixes: tuple[str, ...] = (".png", ".svg")) -> list[Path]:
    """Write ``fig`` as PNG and SVG (or ``suffixes``) next to ``path``, atomically; close it."""
    written = []
    for suffix in suffixes:
        target = Path(path).with_suffix(suffix)
        with atomic_path(target) as tmp:
            fig.savefig(tmp, dpi=DPI, format=suffix[1:])
        written.append(target)
    plt.close(fig)
    return written


def legend_overlap(fig: Any) -> float:
    """The largest fraction of any axes' area that a legend of ``fig`` covers (0 for none).

    Drawn first (``fig.canvas.draw()``), so that the boxes are where the file has them.
    """
    fig.canvas.draw()
    legends = [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend())]
    worst = 0.0
    for legend in legends:
        lbox = legend.get_window_extent()
        for ax in fig.axes:
            if not ax.get_visible():
                continue
            abox = ax.get_window_extent()
            w = min(lbox.x1, abox.x1) - max(lbox.x0, abox.x0)
            h = min(lbox.y1, abox.y1) - max(lbox.y0, abox.y0)
            if w > 0 and h > 0 and abox.width * abox.height > 0:
                worst = max(worst, w * h / (abox.width * abox.height))
    return worst
