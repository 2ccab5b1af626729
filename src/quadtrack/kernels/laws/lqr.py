"""The LQR law (:mod:`quadtrack.controllers.lqr`), compiled."""

from __future__ import annotations

from quadtrack.controllers.base import ZERO_MEMORY
from quadtrack.kernels import inline


@inline
def _row(g, k, e):  # type: ignore[no-untyped-def]  # pragma: no cover
    """``g[k:k+12] · e``."""
    return (
        g[k] * e[0] + g[k + 1] * e[1] + g[k + 2] * e[2] + g[k + 3] * e[3]
        + g[k + 4] * e[4] + g[k + 5] * e[5] + g[k + 6] * e[6] + g[k + 7] * e[7]
        + g[k + 8] * e[8] + g[k + 9] * e[9] + g[k + 10] * e[10] + g[k + 11] * e[11]
    )  # fmt: skip


@inline
def lqr_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]  # pragma: no cover
    """``U = U_hover − K (X − X_ref)``; gains = (m g, K row-major 6 x 12)."""
    err = (
        x[0] - ref[0], x[1] - ref[1], x[2] - ref[3], x[3] - ref[4], x[4] - ref[6],
        x[5] - ref[7], x[6] - ref[9], x[7] - ref[10], x[8] - ref[12], x[9] - ref[13],
        x[10] - ref[15], x[11] - ref[16],
    )  # fmt: skip
    # Rows at constant offsets, written out: indexing the gain tuple with a loop variable makes
    # numba copy the tuple to the stack on every call.
    u1 = gains[0] - _row(gains, 1, err)
    u2 = -_row(gains, 13, err)
    u3 = -_row(gains, 25, err)
    u4 = -_row(gains, 37, err)
    u5 = -_row(gains, 49, err)
    u6 = -_row(gains, 61, err)
    return (u1, u2, u3, u4, u5, u6), ZERO_MEMORY
