"""References: what the controllers are asked to follow.

Two kinds, each evaluated to the six channels (φ, θ, ψ, z, x, y) × (value, rate,
acceleration) that the laws receive:

* :class:`Reference` (:mod:`.segments`): per channel, steps, ramps and minimum-jerk segments;
* :class:`Trajectory` (:mod:`.trajectory`): a path in space (:class:`Helix`, :class:`Lemniscate`,
  :class:`Waypoints`, :mod:`.paths`) with a :class:`Yaw` profile and an optional
  :class:`Takeoff`, whose roll and pitch channels carry the path's nominal attitude.
"""

from quadtrack.references.paths import Helix, Lemniscate, Path, Waypoints
from quadtrack.references.segments import CHANNELS, SHAPES, Reference, Segment
from quadtrack.references.trajectory import YAW_MODES, Takeoff, Trajectory, Yaw

__all__ = [
    "CHANNELS",
    "SHAPES",
    "YAW_MODES",
    "Helix",
    "Lemniscate",
    "Path",
    "Reference",
    "Segment",
    "Takeoff",
    "Trajectory",
    "Waypoints",
    "Yaw",
]
