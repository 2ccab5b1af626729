"""The LQR law (:mod:`quadtrack.controllers.lqr`), compiled."""

from __future__ import annotations

import math

from quadtrack import layout
from quadtrack.kernels import inline
from quadtrack.kernels.laws._common import roll_pitch_inputs
from quadtrack.layout import ZERO_MEMORY

G_FEEDFORWARD = 73  # after m g and K (6 x 12)
G_MODEL = 74  # the nominal vehicle's coefficient vector


@inline
def _row(g, k, e):  # type: ignore[no-untyped-def]  # pragma: no cover
    """``g[k:k+12] · e``."""
    return (
        g[k] * e[0] + g[k + 1] * e[1] + g[k + 2] * e[2] + g[k + 3] * e[3]
        + g[k + 4] * e[4] + g[k + 5] * e[5] + g[k + 6] * e[6] + g[k + 7] * e[7]
        + g[k + 8] * e[8] + g[k + 9] * e[9] + g[k + 10] * e[10] + g[k + 11] * e[11]
    )  # fmt: skip


@inline
def nominal_inputs(ref, mg, g, c):  # type: ignore[no-untyped-def]  # pragma: no cover
    """The input that keeps the model on the reference: ``(U1, U2, U3, U4)``.

    ``U1 = m |p̈ + D ṗ + g e3|`` (written ``m g |...| / g`` so that a resting reference gives
    exactly ``mg``); U2-U4 invert the attitude equations at the reference's angles, rates and
    accelerations (roll and pitch: a path's nominal attitude, :mod:`quadtrack.flatness`).
    """
    grav = g[c + layout.C_G]
    a_x = ref[14] + g[c + layout.C_F5] * ref[13]
    a_y = ref[17] + g[c + layout.C_F6] * ref[16]
    a_z = ref[11] + grav + g[c + layout.C_F4] * ref[10]
    u1 = mg * math.sqrt(a_x * a_x + a_y * a_y + a_z * a_z) / grav
    v_phi = ref[2] - g[c + layout.C_A1] * ref[4] * ref[7] + g[c + layout.C_F1] * ref[1]
    v_theta = ref[5] - g[c + layout.C_A3] * ref[1] * ref[7] + g[c + layout.C_F2] * ref[4]
    v_psi = ref[8] - g[c + layout.C_A5] * ref[1] * ref[4] + g[c + layout.C_F3] * ref[7]
    u4 = v_psi * (1.0 / g[c + layout.C_BZ])
    u2, u3 = roll_pitch_inputs(v_phi, v_theta, u1, u4, ref[1], ref[4], g, c)
    return u1, u2, u3, u4


@inline
def lqr_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]  # pragma: no cover
    """``U = U_ref − K (X − X_ref)``; gains = (m g, K row-major 6 x 12, feed-forward flag,
    nominal vehicle coefficients)."""
    err = (
        x[0] - ref[0], x[1] - ref[1], x[2] - ref[3], x[3] - ref[4], x[4] - ref[6],
        x[5] - ref[7], x[6] - ref[9], x[7] - ref[10], x[8] - ref[12], x[9] - ref[13],
        x[10] - ref[15], x[11] - ref[16],
    )  # fmt: skip
    # Rows at constant offsets, written out: indexing the gain tuple with a loop variable makes
    # numba copy the tuple to the stack on every call.
    if gains[G_FEEDFORWARD] != 0.0:
        f1, f2, f3, f4 = nominal_inputs(ref, gains[0], gains, G_MODEL)
    else:
        f1, f2, f3, f4 = gains[0], 0.0, 0.0, 0.0
    u1 = f1 - _row(gains, 1, err)
    u2 = f2 - _row(gains, 13, err)
    u3 = f3 - _row(gains, 25, err)
    u4 = f4 - _row(gains, 37, err)
    u5 = -_row(gains, 49, err)
    u6 = -_row(gains, 61, err)
    return (u1, u2, u3, u4, u5, u6), ZERO_MEMORY
