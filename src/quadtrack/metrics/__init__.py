"""What a run measured: step, segment, tracking and integral metrics.

Every metric is named here; each lives in the module of its kind:

* :mod:`quadtrack.metrics.steps`: :func:`step_info` of a step response (its definitions), the
  same for many runs at once, and the six regulated signals;
* :mod:`quadtrack.metrics.segments`: a recorded reference cut at its transitions, each a step
  of its own, and the reductions over segments, signals and runs;
* :mod:`quadtrack.metrics.tracking`: how closely a run followed a path;
* :mod:`quadtrack.metrics.integrals`: IAE, ISE, ITAE, control effort and chattering.
"""

from quadtrack.metrics.integrals import (
    batch_effort,
    chattering_index,
    control_effort,
    integral_errors,
)
from quadtrack.metrics.segments import (
    batch_segments,
    commanded_signals,
    measured_until,
    reference_segments,
    regulation_metrics,
    signal_segments,
    worst_of,
    worst_signal,
)
from quadtrack.metrics.steps import (
    MIN_STEP,
    SIGNAL_CHANNEL,
    SIGNAL_INDEX,
    StepInfo,
    batch_step_metrics,
    moves,
    step_info,
)
from quadtrack.metrics.tracking import (
    attitude_error,
    batch_tracking,
    rotation,
    tracking_metrics,
)

__all__ = [
    "MIN_STEP",
    "SIGNAL_CHANNEL",
    "SIGNAL_INDEX",
    "StepInfo",
    "attitude_error",
    "batch_effort",
    "batch_segments",
    "batch_step_metrics",
    "batch_tracking",
    "chattering_index",
    "commanded_signals",
    "control_effort",
    "integral_errors",
    "measured_until",
    "moves",
    "reference_segments",
    "regulation_metrics",
    "rotation",
    "signal_segments",
    "step_info",
    "tracking_metrics",
    "worst_of",
    "worst_signal",
]
