"""The PD law (:mod:`quadtrack.controllers.pd`), compiled."""

from __future__ import annotations

from quadtrack.kernels import inline
from quadtrack.kernels.trig import sincos
from quadtrack.layout import ZERO_MEMORY


@inline
def pd_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]  # pragma: no cover
    """The PD law (signature of :mod:`quadtrack.controllers.base`)."""
    kp, kd, kpz, kdz, floor_c, m, g, ix_l, iy_l, iz = (
        gains[0], gains[1], gains[2], gains[3], gains[4],
        gains[5], gains[6], gains[7], gains[8], gains[9],
    )  # fmt: skip
    u2 = ix_l * (kp * (ref[0] - x[0]) + kd * (ref[1] - x[1]))
    u3 = iy_l * (kp * (ref[3] - x[2]) + kd * (ref[4] - x[3]))
    u4 = iz * (kp * (ref[6] - x[4]) + kd * (ref[7] - x[5]))
    _, c_phi = sincos(x[0])
    _, c_theta = sincos(x[2])
    tilt = max(c_phi * c_theta, floor_c)
    u1 = max(m * (g + kpz * (ref[9] - x[6]) + kdz * (ref[10] - x[7])) / tilt, 0.0)
    return (u1, u2, u3, u4, 0.0, 0.0), ZERO_MEMORY
