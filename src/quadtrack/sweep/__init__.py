"""Sweeps: one scenario over a grid of values of its keys, every point on compare's cells.

``quadtrack sweep SCENARIO --set KEY=V1,V2,… [--set …]`` sets each dotted key of the scenario
file (:mod:`quadtrack.sweep.axes`: lists, ranges, TOML-typed values) at every point of the
product grid, validates each point as a file (:mod:`quadtrack.sweep.runner`), and runs each
point x controller as one cell of :func:`quadtrack.compare.compare`: the same cells, kept in
the sweep's folder and read back when unchanged, the same metrics, task outcome and ranks.
Named studies (:mod:`quadtrack.sweep.studies`) are sweeps defined as data.
:mod:`quadtrack.report.sweep` writes the tables and figures.

The names below load on first use: the command line lists the studies without NumPy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

_EXPORTS = {
    "AGAINST": "quadtrack.sweep.runner",
    "Axis": "quadtrack.sweep.axes",
    "Point": "quadtrack.sweep.runner",
    "STUDIES": "quadtrack.sweep.studies",
    "Study": "quadtrack.sweep.studies",
    "Sweep": "quadtrack.sweep.runner",
    "peak_speed": "quadtrack.sweep.runner",
    "points": "quadtrack.sweep.runner",
    "run": "quadtrack.sweep.runner",
}

if TYPE_CHECKING:
    from quadtrack.sweep.axes import Axis
    from quadtrack.sweep.runner import AGAINST, Point, Sweep, peak_speed, points, run
    from quadtrack.sweep.studies import STUDIES, Study


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'quadtrack.sweep' has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value


__all__ = [
    "AGAINST",
    "STUDIES",
    "Axis",
    "Point",
    "Study",
    "Sweep",
    "peak_speed",
    "points",
    "run",
]
