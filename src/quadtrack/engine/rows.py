"""The compiled loop's work buffer: what each row holds, at offsets fixed at compile time.

Runs (vehicles) are processed in blocks of ``B`` lanes held in structure-of-arrays layout in one
work buffer: row ``r`` of lane ``j`` is ``w[r * B + j]``
(:func:`quadtrack.kernels.lanes.at`). The rows below are module constants, which numba folds
into the compiled loop.
"""

from __future__ import annotations

from quadtrack.codes import MAX_STAGES
from quadtrack.layout import N_COEFFICIENTS

NX = 12  # measured states (eq. 5 order): what controllers see and the engine records
NP = 18  # rows for the plant's state: the widest plant's (the rigid body)
NM = 12  # controller memory slots (continuous states integrated with the plant)
NU = 6  # command width: U1..U4, u_x, u_y
NA = 8  # what the rotors realise: applied U1..U4 and the rotor speeds
NC = N_COEFFICIENTS  # vehicle coefficients (quadtrack.layout.coefficients)
ZERO_COMMAND = (0.0,) * NU
ZERO_RATE = (0.0,) * NM
ZERO_NOISE = (0.0,) * NX
ZERO_DISTURBANCE = (0.0,) * 6
ZERO_AIR = (0.0,) * 3  # still air

# Rows of the work buffer, all at offsets fixed at compile time.
X_ROW = 0  # plant state at t_n, then memory
XN_ROW = X_ROW + NP + NM  # plant state at t_n+1, then memory
NZ_ROW = XN_ROW + NP + NM  # measurement noise held over the step
HU_ROW = NZ_ROW + NX  # command at t_n (held through the period in sampled mode)
HM_ROW = HU_ROW + NU  # memory rate at t_n (likewise)
HA_ROW = HM_ROW + NM  # what the rotors realise of the command at t_n
C_ROW = HA_ROW + NA  # the lane's vehicle coefficients
EV_ROW = C_ROW + NC  # event bits of the last command
FLAG_ROW = EV_ROW + 1  # _health of the next state
YM_ROW = FLAG_ROW + 1  # what the state at t_n measures, where the plant keeps it apart
YMN_ROW = YM_ROW + NX  # the same of the state at t_n+1
D_ROW = YMN_ROW + NX  # disturbance accelerations at each stage time
AIR_ROW = D_ROW + 6 * MAX_STAGES  # the wind at each stage time (steps.air_rows)
# 0, or NaN when a command the law returned for the step was not finite (the held one in
# sampled mode; of a failed step only in continuous mode, steps.replay_stages): tells a law's
# NaN from a diverged plant. Last of the fixed rows: the rows the step reads keep their places.
CF_ROW = AIR_ROW + 3 * MAX_STAGES
DL_ROW = CF_ROW + 1  # per-lane disturbance coefficients (steps.disturbance_rows)
