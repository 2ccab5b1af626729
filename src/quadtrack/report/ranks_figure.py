"""The leaderboard's ranking heatmap: one panel per table, controllers by metrics.

The ranks are those of :mod:`quadtrack.report.ranking`; the figure is drawn with the Matplotlib
that :mod:`quadtrack.report.figures` imports, and saved as PNG and SVG.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from quadtrack.compare import METRICS, NOT_APPLICABLE, Comparison
from quadtrack.report.ranking import TIE, tables

FAILED_COLOUR = "#6a3d9a"  # a cell that did not do the task: outside the rank colours
NOT_APPLICABLE_COLOUR = "#d9d9d9"


def _square(ax: Any, plt: Any, i: int, j: int, colour: str, text: str, ink: str) -> None:
    """Fill the heatmap square (row ``i``, column ``j``) and label it."""
    ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, color=colour))
    ax.text(j, i, text, ha="center", va="center", fontsize=6, color=ink)


def plot_ranks(comparison: Comparison, all_rows: list[dict[str, Any]], path: Path) -> list[Path]:
    """The ranking heatmap: one panel per table, controllers by metrics. A cell that did the
    task is coloured by its rank (1 green, last red, on the colour bar); one that failed is
    purple with its rank after them; a controller that is not applicable is grey ("n/a"); a
    metric without a value is left white ("—", or "tie" where every cell that did the task
    ties)."""
    from matplotlib.patches import Patch

    from quadtrack.report import figures

    plt = figures.plt  # type: ignore[attr-defined]  # figures is the Matplotlib importer
    panels = tables(all_rows)
    used = [m for m in METRICS if any(r["ranks"][m.key] is not None for r in all_rows)] or list(
        METRICS
    )
    n_c = len(comparison.controllers)
    fig, axes = plt.subplots(
        len(panels), 1, figsize=(2.2 + 0.75 * len(used), 1.1 + (0.32 * n_c + 0.55) * len(panels)),
        squeeze=False,
    )  # fmt: skip
    cmap = plt.get_cmap("RdYlGn_r").with_extremes(bad="white")
    for ax, table in zip(axes[:, 0], panels, strict=True):
        grid = np.full((len(table), len(used)), np.nan)
        for i, r in enumerate(table):
            for j, m in enumerate(used):
                got = r["ranks"][m.key]
                if r["status"] == NOT_APPLICABLE:
                    _square(ax, plt, i, j, NOT_APPLICABLE_COLOUR, "n/a", "black")
                elif not r["success"] and got is not None:
                    _square(ax, plt, i, j, FAILED_COLOUR, f"{got}", "white")
                elif got is not None:
                    grid[i, j] = got
                    ax.text(j, i, f"{got}", ha="center", va="center", fontsize=7)
                else:
                    mark = TIE if m.key in r["ties"] else "—"
                    ax.text(j, i, mark, ha="center", va="center", fontsize=6, color="#555555")
        last = max(2, sum(r["status"] != NOT_APPLICABLE for r in table))
        image = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, vmin=1, vmax=last,
                          aspect="auto", zorder=0)  # fmt: skip
        bar = fig.colorbar(image, ax=ax, fraction=0.03, pad=0.01, ticks=range(1, last + 1))
        bar.set_label("rank", fontsize=7)
        bar.ax.tick_params(labelsize=6)
        ax.set_yticks(range(len(table)), [r["controller"] for r in table], fontsize=7)
        ax.set_xticks(
            range(len(used)), [m.label for m in used], fontsize=7, rotation=35, ha="right"
        )
        first = table[0]
        ax.set_title(f"{first['scenario']} — {first['case']} ({first['kind']} gains)", fontsize=8)
    # The figure's title goes on the first panel: a suptitle over the stacked panels collided
    # with the first panel's own title.
    top = axes[0, 0]
    top.set_title(f"Rank per metric (1 = best; colours rank the cells that did the task)\n"
                  f"{top.get_title()}", fontsize=8)  # fmt: skip
    axes[-1, 0].legend(
        handles=[Patch(color=FAILED_COLOUR, label="did not do the task (ranked after)"),
                 Patch(color=NOT_APPLICABLE_COLOUR, label="not applicable (not run)")],
        loc="upper center", bbox_to_anchor=(0.5, -0.42), fontsize=7, frameon=False, ncol=2,
    )  # fmt: skip
    return figures._save(fig, path, (".png", ".svg"))
