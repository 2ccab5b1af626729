"""The ground: a horizontal floor the vehicle rests on, or crashes into.

The model's ``z`` is altitude, up (eq. 5: ``ddz = cos(phi) cos(theta) U1 / m - g - ...``), so
the ground is the plane ``z = height`` and the vehicle is below it where ``z < height``. The
engine checks the ground once per integration step, on the step's end state:

* below the ground and moving faster than ``safe_speed`` (the length of the velocity, all
  three components: a quadrotor that touches down sliding tips over as surely as one that
  drops) ends the run as ``crashed``, at its last state above the ground, within one step of
  the touchdown;
* below the ground at ``safe_speed`` or slower, it is put back on the ground and its downward
  speed removed (``z = height``, ``dz = max(dz, 0)``): an inelastic contact, vertical only.
  The floor pushes nothing else: there is no friction, no torque from the legs, and the
  vehicle turns and slides as it would in the air (a slide faster than ``safe_speed`` is a
  crash at the next touch). It rests where thrust is below its weight and lifts off where it
  is above.

The default ``safe_speed`` of 0.5 m/s is an autopilot's touchdown speed: ArduCopter lands at
0.5 m/s (``LAND_SPEED``), PX4 at 0.7 m/s (``MPC_LAND_SPEED``); the gentler of the two.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from quadtrack._validate import finite, non_negative

# (height, safe speed) of no ground at all: nothing is below -inf, so the engine's ground
# check never fires and every state is kept as it is, bit for bit.
NO_GROUND = (-math.inf, math.inf)


@dataclass(frozen=True)
class Ground:
    """A ground plane at ``z = height`` and the speed a vehicle may touch it at."""

    height: float = 0.0  # [m], earth frame, z up
    safe_speed: float = 0.5  # the fastest touchdown that is not a crash [m/s]

    def __post_init__(self) -> None:
        object.__setattr__(self, "height", finite("Ground", "height", self.height))
        object.__setattr__(
            self, "safe_speed", non_negative("Ground", "safe_speed", self.safe_speed)
        )

    def describe(self) -> str:
        """One line: where the ground is and how fast it may be touched."""
        return (
            f"ground at z = {self.height:g} m; a touch faster than {self.safe_speed:g} m/s is a "
            "crash"
        )

    def as_dict(self) -> dict[str, float]:
        """The ground as a result's metadata records it."""
        return {"height": self.height, "safe_speed": self.safe_speed}


def limits(ground: Ground | None) -> tuple[float, float]:
    """``(height, safe_speed)`` the compiled step reads; :data:`NO_GROUND` for none."""
    return NO_GROUND if ground is None else (ground.height, ground.safe_speed)


def from_metadata(recorded: Any) -> Ground | None:
    """The ground a result's metadata records (:meth:`Ground.as_dict`), None for none."""
    if not isinstance(recorded, dict):
        return None
    try:
        return Ground(**recorded)
    except (TypeError, ValueError):
        return None
