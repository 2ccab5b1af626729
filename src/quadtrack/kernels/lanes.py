"""Lanes of the engine's work buffer, and arithmetic on the tuples they load.

The compiled loop holds blocks of ``B`` runs in structure-of-arrays layout: row ``r`` of lane
``j`` sits at ``w[r * B + j]`` (:mod:`quadtrack.engine.kernel`). The loaders here read a lane's
rows into a tuple, so that the values live in registers; :func:`axpy` and :func:`rk4_sum` work
on tuples of any width a plant's state has (12 for the Euler plant, 18 for the rigid body),
each width compiled from an explicit expression, so the tuple never becomes an array.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba.extending import overload

from quadtrack.kernels import internal

# ---- addressing ---------------------------------------------------------------------------
# Offsets are unsigned: numba then emits no negative-index wrap-around selects, which would make
# every address data-dependent and stop LLVM from vectorising the lane loops.


@internal
def at(row, j, B):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Index of row ``row`` of lane ``j`` in a work buffer of ``B`` lanes."""
    return np.uint64(row) * np.uint64(B) + np.uint64(j)


@internal
def lane6(w, row, j, B):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Rows ``[row, row + 6)`` of lane ``j``."""
    o = at(row, j, B)
    s = np.uint64(B)
    return (w[o], w[o + s], w[o + 2 * s], w[o + 3 * s], w[o + 4 * s], w[o + 5 * s])


@internal
def lane12(w, row, j, B):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Rows ``[row, row + 12)`` of lane ``j``."""
    a = lane6(w, row, j, B)
    b = lane6(w, row + 6, j, B)
    return (a[0], a[1], a[2], a[3], a[4], a[5], b[0], b[1], b[2], b[3], b[4], b[5])


@internal
def lane18(w, row, j, B):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Rows ``[row, row + 18)`` of lane ``j``."""
    return (*lane12(w, row, j, B), *lane6(w, row + 12, j, B))


@internal
def lane27(w, row, j, B):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Rows ``[row, row + 27)`` of lane ``j`` (a vehicle's coefficients)."""
    o = at(row + 24, j, B)
    s = np.uint64(B)
    tail = (w[o], w[o + s], w[o + 2 * s])
    return (*lane12(w, row, j, B), *lane12(w, row + 12, j, B), *tail)


def store(w: Any, row: int, j: int, B: int, v: tuple[float, ...]) -> None:
    """Write tuple ``v`` to rows ``[row, row + len(v))`` of lane ``j``."""
    for i, value in enumerate(v):
        w[(row + i) * B + j] = value  # plain Python: the compiled `at` has no Python wrapper


@internal
def _store_loop(w, row, j, B, v):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    o = at(row, j, B)
    s = np.uint64(B)
    for i in range(len(v)):
        w[o + np.uint64(i) * s] = v[i]


@internal
def _store_split(w, row, j, B, v):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    _store_loop(w, row, j, B, v[:12])
    _store_loop(w, row + 12, j, B, v[12:])


# A loop over a tuple indexes it at run time until LLVM unrolls the loop, and it unrolls 18
# trips no more: the tuple then stays in memory and the lane loop is not vectorised. Wider
# tuples are written in parts of at most 12.
@overload(store, inline="always")
def _compiled_store(w, row, j, B, v):  # type: ignore[no-untyped-def]
    compiled = _store_loop if v.count <= 12 else _store_split

    def forward(w, row, j, B, v):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
        compiled(w, row, j, B, v)

    return forward


# ---- tuple arithmetic ---------------------------------------------------------------------
# `axpy` and `rk4_sum` are plain Python for the engine's Python twin; compiled code gets, through
# `overload`, the explicit expression for the tuple's width.


def axpy(y: tuple[float, ...], a: float, k: tuple[float, ...]) -> tuple[float, ...]:
    """``y + a k``, element by element."""
    return tuple(yi + a * ki for yi, ki in zip(y, k, strict=True))


def rk4_sum(
    y: tuple[float, ...],
    h6: float,
    k1: tuple[float, ...],
    k2: tuple[float, ...],
    k3: tuple[float, ...],
    k4: tuple[float, ...],
) -> tuple[float, ...]:
    """``y + h/6 (k1 + 2 k2 + 2 k3 + k4)``, element by element (``h6`` is ``h/6``)."""
    return tuple(
        yi + h6 * (a + 2.0 * b + 2.0 * c + d)
        for yi, a, b, c, d in zip(y, k1, k2, k3, k4, strict=True)
    )


@internal
def _axpy6(y, a, k):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    return (
        y[0] + a * k[0], y[1] + a * k[1], y[2] + a * k[2],
        y[3] + a * k[3], y[4] + a * k[4], y[5] + a * k[5],
    )  # fmt: skip


@internal
def _axpy12(y, a, k):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    return (*_axpy6(y[:6], a, k[:6]), *_axpy6(y[6:], a, k[6:]))


@internal
def _axpy18(y, a, k):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    return (*_axpy12(y[:12], a, k[:12]), *_axpy6(y[12:], a, k[12:]))


@internal
def _rk4_sum6(y, h6, k1, k2, k3, k4):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    return (
        y[0] + h6 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
        y[1] + h6 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
        y[2] + h6 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
        y[3] + h6 * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]),
        y[4] + h6 * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4]),
        y[5] + h6 * (k1[5] + 2.0 * k2[5] + 2.0 * k3[5] + k4[5]),
    )


@internal
def _rk4_sum12(y, h6, k1, k2, k3, k4):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    return (
        *_rk4_sum6(y[:6], h6, k1[:6], k2[:6], k3[:6], k4[:6]),
        *_rk4_sum6(y[6:], h6, k1[6:], k2[6:], k3[6:], k4[6:]),
    )


@internal
def _rk4_sum18(y, h6, k1, k2, k3, k4):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    return (
        *_rk4_sum12(y[:12], h6, k1[:12], k2[:12], k3[:12], k4[:12]),
        *_rk4_sum6(y[12:], h6, k1[12:], k2[12:], k3[12:], k4[12:]),
    )


_AXPY = {6: _axpy6, 12: _axpy12, 18: _axpy18}
_RK4_SUM = {6: _rk4_sum6, 12: _rk4_sum12, 18: _rk4_sum18}


def _width(tuple_type: Any, what: str) -> int:
    width = int(tuple_type.count)
    if width not in _AXPY:
        raise TypeError(f"{what} has no compiled form for tuples of {width}")
    return width


# The implementations only forward to the compiled forms, which carry the package's flags.
@overload(axpy, inline="always")
def _compiled_axpy(y, a, k):  # type: ignore[no-untyped-def]
    compiled = _AXPY[_width(y, "axpy")]

    def forward(y, a, k):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
        return compiled(y, a, k)

    return forward


@overload(rk4_sum, inline="always")
def _compiled_rk4_sum(y, h6, k1, k2, k3, k4):  # type: ignore[no-untyped-def]
    compiled = _RK4_SUM[_width(y, "rk4_sum")]

    def forward(y, h6, k1, k2, k3, k4):  # type: ignore[no-untyped-def]  # pragma: no cover
        return compiled(y, h6, k1, k2, k3, k4)

    return forward


def probe(y: tuple[float, ...]) -> float:
    """0 when every value of ``y`` is finite, else NaN (``x * 0`` is NaN exactly then)."""
    total = 0.0
    for value in y:
        total += value * 0.0
    return total


@internal
def _probe_loop(y):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    total = 0.0
    for i in range(len(y)):
        total += y[i] * 0.0
    return total


@internal
def _probe_split(y):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    return _probe_loop(y[:12]) + _probe_loop(y[12:])


@overload(probe, inline="always")
def _compiled_probe(y):  # type: ignore[no-untyped-def]
    compiled = _probe_loop if y.count <= 12 else _probe_split  # as for `store`

    def forward(y):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
        return compiled(y)

    return forward
