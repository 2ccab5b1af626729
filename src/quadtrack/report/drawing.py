"""Figures drawn side by side in worker processes (:func:`draw_all`)."""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

# A figure to draw: a plotting function of quadtrack.report, its arguments and keyword arguments.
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
