"""What an environment asks of the vehicle: its starts, its target, its reward and its limits.

A :class:`Task` is plain data; :mod:`quadtrack.gym.envs` flies it. Every quantity is SI, angles
in radians. The reward of a step (100 Hz by default) is, term by term (:class:`Reward`)::

    r = alive - position |p - p_target| - velocity |v| - rate |omega| - effort |a - a_hover|

with ``p`` the position [m], ``v`` the velocity [m/s], ``omega`` the body rates [rad/s] and
``a`` the normalised action, ``a_hover = (0, 0, 0, 0)`` the action that holds the vehicle up
(zero thrust offset, zero rates). An episode ends *terminated* when the vehicle hits the
ground, tilts to the envelope or diverges (the stepper's statuses: crashed, left the
envelope, diverged or unstable), flies further than ``max_distance`` from the target, or is
sent a NaN action; *truncated* at ``duration``. A task's ground (:mod:`quadtrack.ground`) is
at ``z = 0`` with a safe speed of 0 by default: every touch is a crash, since the tasks fly
in the air and a policy that could sit on the ground would earn the alive reward there.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from quadtrack._validate import positive
from quadtrack.errors import ConfigurationError
from quadtrack.ground import Ground


@dataclass(frozen=True)
class Reward:
    """Weights of the reward's terms (module docstring)."""

    alive: float = 1.0  # per step alive [-]
    position: float = 0.5  # per metre from the target [1/m]
    velocity: float = 0.1  # per m/s [s/m]
    rate: float = 0.05  # per rad/s of body rate [s/rad]
    effort: float = 0.05  # per unit of normalised action away from hover [-]


@dataclass(frozen=True)
class ActionScale:
    """How a normalised CTBR action ``a`` in [-1, 1]^4 becomes a command.

    Thrust piecewise linear in ``a[0]``: ``-1`` no thrust, ``0`` the design vehicle's weight
    ``m g`` (hover), ``1`` ``thrust_to_weight`` times it (``U1 = m g (1 + a[0])`` below hover,
    ``m g (1 + a[0] (thrust_to_weight - 1))`` above); body rates ``a[1:3]`` times
    ``max_rate_roll_pitch`` (p, q) and ``a[3]`` times ``max_rate_yaw`` (r).
    """

    thrust_to_weight: float = 2.0  # most thrust over the weight [-]
    max_rate_roll_pitch: float = 5.0  # [rad/s]
    max_rate_yaw: float = 2.0  # [rad/s]

    def __post_init__(self) -> None:
        for name in ("thrust_to_weight", "max_rate_roll_pitch", "max_rate_yaw"):
            object.__setattr__(self, name, positive("ActionScale", name, getattr(self, name)))


# The tasks' ground: the plane z = 0, where any touch ends the episode (module docstring).
ANY_TOUCH_CRASHES = Ground(height=0.0, safe_speed=0.0)


@dataclass(frozen=True)
class Task:
    """Starts, target and limits of an environment.

    Starts are drawn uniformly, per environment, within ``±`` each spread about the target:
    position [m], velocity [m/s], roll/pitch/yaw [rad], Euler-angle rates [rad/s].
    """

    name: str
    target: tuple[float, float, float] = (0.0, 0.0, 1.0)  # (x, y, z) [m]
    position_spread: float = 0.5  # [m]
    velocity_spread: float = 0.2  # [m/s]
    tilt_spread: float = np.radians(15.0)  # roll and pitch [rad]
    yaw_spread: float = np.radians(30.0)  # [rad]
    rate_spread: float = 0.5  # [rad/s]
    duration: float = 5.0  # episode length [s]
    max_distance: float = 3.0  # from the target [m]
    envelope_deg: float = 80.0  # |roll| or |pitch| that ends an episode [deg]
    ground: Ground = ANY_TOUCH_CRASHES  # the ground the vehicle crashes into
    reward: Reward = field(default_factory=Reward)
    # A path to follow (quadtrack.Trajectory), else None: the target is held. With a path the
    # target moves along it, the observation is relative to it and carries its acceleration.
    reference: Any = None

    def starts(self, rng: np.random.Generator, count: int = 1) -> np.ndarray:
        """``count`` starts in eq. (5) order, ``(count, 12)``, drawn from ``rng`` (12 uniform
        draws each, always: ``count`` at once are the ``count`` drawn one by one)."""
        centre, half_width = self.box
        start: np.ndarray = centre + rng.uniform(-1.0, 1.0, (count, 12)) * half_width
        return start

    @functools.cached_property
    def box(self) -> tuple[np.ndarray, np.ndarray]:
        """Centre and half-widths of the starts, eq. (5) order."""
        centre = np.zeros(12)
        centre[[8, 10, 6]] = self.target
        angles = (self.tilt_spread, self.tilt_spread, self.yaw_spread)
        half_width = np.empty(12)
        half_width[[0, 2, 4]] = angles
        half_width[[1, 3, 5]] = self.rate_spread
        half_width[[8, 10, 6]] = self.position_spread
        half_width[[9, 11, 7]] = self.velocity_spread
        return centre, half_width


def tracking(path: str) -> Task:
    """Follow the path of a built-in scenario (``"figure8"``, ``"helix"``, ...) or of a
    scenario file, from a start near its first point, for the scenario's duration."""
    from quadtrack.references import Trajectory
    from quadtrack.scenarios import load

    scenario = load(path)
    if not isinstance(scenario.reference, Trajectory):
        raise ConfigurationError(
            f"path: scenario {path!r} has per-channel segments, not a path; Track-v0 follows "
            "a path (figure8, helix, waypoints, figure8-fast or a file with [path])"
        )
    start = scenario.reference.evaluate(np.zeros(1), scenario.params)[0, [4, 5, 3], 0]
    return Task(
        f"track:{path}", target=(float(start[0]), float(start[1]), float(start[2])),
        position_spread=0.2,
        velocity_spread=0.2, tilt_spread=np.radians(10.0), duration=scenario.duration,
        reference=scenario.reference,
    )  # fmt: skip


TASKS = {
    "hover": Task("hover"),
    # Scenario I-style recovery: thrown at up to 60 degrees of tilt and 3 rad/s, caught in 5 s.
    "recover": Task(
        "recover",
        position_spread=0.2,
        velocity_spread=1.0,
        tilt_spread=np.radians(60.0),
        rate_spread=3.0,
        max_distance=5.0,
    ),
}
