"""Gymnasium environments on quadtrack's compiled engine (the ``gym`` extra).

Importing this package registers, with Gymnasium:

- ``quadtrack/Hover-v0``: hold a point from a random start near it;
- ``quadtrack/Recover-v0``: catch the vehicle thrown at up to 60 degrees of tilt and 3 rad/s
  (Scenario I-style recovery) and bring it back to the point;
- ``quadtrack/Track-v0``: follow a path (``path=``: a built-in scenario's, ``"figure8"`` by
  default, or a scenario file's), observed relative to the path with its acceleration;

each as a single environment (``gymnasium.make``) and as a native vector environment
(``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``).
``docs/gym.md`` gives the spaces, the reward, the ends and an example;
:class:`ControllerPolicy` flies an environment with a Python controller (an MPC): the baseline
a learned policy is measured against.
"""

from __future__ import annotations

from quadtrack._extras import require

gymnasium = require("gymnasium", "gym")

from quadtrack.gym.baseline import ControllerPolicy  # noqa: E402
from quadtrack.gym.envs import QuadrotorEnv, QuadrotorVectorEnv  # noqa: E402
from quadtrack.gym.tasks import TASKS, ActionScale, Reward, Task, tracking  # noqa: E402

IDS = {
    "quadtrack/Hover-v0": "hover",
    "quadtrack/Recover-v0": "recover",
    "quadtrack/Track-v0": "track",
}

for _id, _task in IDS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(
            id=_id,
            entry_point="quadtrack.gym.envs:QuadrotorEnv",
            vector_entry_point="quadtrack.gym.envs:QuadrotorVectorEnv",
            kwargs={"task": _task},
        )

__all__ = [
    "IDS", "TASKS", "ActionScale", "ControllerPolicy", "QuadrotorEnv", "QuadrotorVectorEnv",
    "Reward", "Task", "tracking",
]  # fmt: skip
