"""The backstepping law (:mod:`quadtrack.controllers.backstepping`), compiled."""

from __future__ import annotations

from quadtrack import layout
from quadtrack.kernels import inline
from quadtrack.kernels.laws._common import (
    attitude_reference,
    roll_pitch_inputs,
    thrust_and_direction,
)
from quadtrack.layout import BACKSTEPPING, ZERO_MEMORY

# Offsets in the gain vector (quadtrack.layout.BACKSTEPPING), module constants numba folds in.
G_FEEDFORWARD = BACKSTEPPING["feedforward"]
G_LITERAL = BACKSTEPPING["literal"]
G_MIN_COS = BACKSTEPPING["min_cos"]
G_MIN_U1 = BACKSTEPPING["min_u1"]
G_MODEL = BACKSTEPPING["model"]
G_POSITION = BACKSTEPPING["position"]
G_SIN_TILT = BACKSTEPPING["tilt"]


@inline
def _step(e, rate_error, dd_ref, a_first, a_second):  # type: ignore[no-untyped-def]  # pragma: no cover
    """The model-free part of the backstepping acceleration: z1 + q̈_d − α1(z2 + α1 z1) − α2 z2."""
    z2 = rate_error - a_first * e
    return e + dd_ref - a_first * (z2 + a_first * e) - a_second * z2


@inline
def backstepping_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Classical backstepping (signature of :mod:`quadtrack.controllers.base`)."""
    g = gains
    c = G_MODEL
    grav = g[c + layout.C_G]
    position = g[G_POSITION] != 0.0
    literal = g[G_LITERAL] != 0.0
    acc_z = (
        grav + g[c + layout.C_F4] * x[7] + _step(ref[9] - x[6], x[7] - ref[10], ref[11], g[6], g[7])
    )
    u1, u_x, u_y = thrust_and_direction(
        acc_z,
        g[c + layout.C_F5] * x[9] + _step(ref[12] - x[8], x[9] - ref[13], ref[14], g[8], g[9]),
        g[c + layout.C_F6] * x[11] + _step(ref[15] - x[10], x[11] - ref[16], ref[17], g[10], g[11]),
        x[0], x[2], g, c, g[G_MIN_COS], g[G_MIN_U1],
    )  # fmt: skip
    phi_d, dphi_d, ddphi_d, theta_d, dtheta_d, ddtheta_d = attitude_reference(
        u_x, u_y, x[4], ref, position and not literal, g[G_FEEDFORWARD] != 0.0,
        g[G_SIN_TILT], g[G_MIN_COS],
    )  # fmt: skip
    a1, a3, a5 = g[c + layout.C_A1], g[c + layout.C_A3], g[c + layout.C_A5]
    v_phi = (
        -a1 * x[3] * x[5]
        + g[c + layout.C_F1] * x[1]
        + _step(phi_d - x[0], x[1] - dphi_d, ddphi_d, g[0], g[1])
    )
    v_theta = (
        -a3 * x[1] * x[5]
        + g[c + layout.C_F2] * x[3]
        + _step(theta_d - x[2], x[3] - dtheta_d, ddtheta_d, g[2], g[3])
    )
    v_psi = (
        -a5 * x[1] * x[3]
        + g[c + layout.C_F3] * x[5]
        + _step(ref[6] - x[4], x[5] - ref[7], ref[8], g[4], g[5])
    )
    u4 = v_psi * (
        1.0 / g[c + layout.C_BZ]
    )  # loop-invariant reciprocal: hoisted, one division per run
    u2, u3 = roll_pitch_inputs(v_phi, v_theta, u1, u4, x[1], x[3], g, c)
    out_x = u_x if position else 0.0
    out_y = u_y if position else 0.0
    return (u1, u2, u3, u4, out_x, out_y), ZERO_MEMORY
