"""Numeric codes shared by the compiled loop and the results: statuses, events, block size."""

# Termination codes (a run ends on the first one) and event bits (recorded, the run goes on).
# CONTROLLER_NAN: the next state is not finite because the law's command was not (from a state
# inside the runaway bound); DIVERGED: it is not finite otherwise.
RUNNING, COMPLETED, DIVERGED, LEFT_ENVELOPE, UNSTABLE, CRASHED, CONTROLLER_NAN = range(7)
THRUST_SINGULAR, TILT_DOMAIN, ROTOR_LIMIT, EULER_SINGULAR = 1, 2, 4, 8
N_EVENTS = 4
# cos(phi) cos(theta) below this makes U1 = m (g + ...) / (cos phi cos theta) ten times the
# thrust the same vertical acceleration needs level; the controllers floor the divisor here.
THRUST_COS_FLOOR = 0.1
# The rigid body's measured Euler-angle rates divide by cos(theta); below this (|theta| within
# 6e-5 deg of 90 deg) the divisor is floored and the EULER_SINGULAR event noted.
EULER_COS_FLOOR = 1e-6
# Vehicles per compiled block of a batch: the work buffer (~20 KB) stays in L1.
BLOCK = 16
# Stages of the largest integrator (RK4); the loop holds per-stage values in this many slots.
MAX_STAGES = 4
# Refuse jobs whose recorded output would not fit comfortably in memory [bytes].
MAX_OUTPUT_BYTES = 8 * 2**30
