"""A Python controller (an MPC) flying the vector environment: the baseline of a learned policy.

:class:`ControllerPolicy` turns a vectorised controller's commands (U1..U4 for every
environment at once, :mod:`quadtrack.controllers.vectorized`) into the environment's
rotor-speed actions: the speeds that realise the commands through the nominal vehicle's mixer
(:func:`quadtrack.dynamics.mix`), each squared speed normalised about hover as the environment
reads it back. The controller is designed for the nominal vehicle with its rotors limited to
what the actions can ask (``thrust_to_weight`` times the hover thrust per rotor), so that an
MPC's rotor constraints are the action's range and no command is cut by the clipping of the
actions. It sees the true state (the environment has no sensor model) and the task's target
held (Hover, Recover; a path's moving target is not a single reference for the batch).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from quadtrack import controllers, dynamics
from quadtrack.controllers.vectorized import is_vectorized
from quadtrack.errors import ConfigurationError
from quadtrack.gym.envs import QuadrotorVectorEnv
from quadtrack.references import Reference


class ControllerPolicy:
    """Rotor-speed actions of every environment of ``env`` from a Python controller.

    Parameters
    ----------
    env : QuadrotorVectorEnv
        Made with ``action="rotor-speeds"``, on a task that holds its target.
    controller : str or vectorised controller
        A registered Python controller's name (``"mpc"``, ``"nmpc"``, ``"mpc-path"``), built
        at the environment's control rate with ``options``, or a controller object whose
        ``sample_rate`` is that rate.
    **options
        Options of a named controller (:data:`quadtrack.controllers.REGISTRY`).
    """

    def __init__(self, env: QuadrotorVectorEnv, controller: str | Any = "mpc", **options: Any):
        if env.action != "rotor-speeds":
            raise ConfigurationError(
                f"a controller flies an environment made with action='rotor-speeds', got "
                f"action={env.action!r}"
            )
        if env.task.reference is not None:
            raise ConfigurationError(
                "a controller flies a task that holds its target (hover, recover): a path's "
                "target moves per environment"
            )
        rate = 1.0 / (env.substeps * env.stepper.dt)
        if isinstance(controller, str):
            entry = controllers.resolve(controller)
            if "sample_rate" in entry.options:
                options.setdefault("sample_rate", rate)
            controller = entry.make(None, **options)
        if not is_vectorized(controller) or not math.isclose(controller.sample_rate, rate):
            raise ConfigurationError(
                f"the controller must be a Python controller sampled at the environment's "
                f"{rate:g} Hz, got {getattr(controller, 'sample_rate', None)!r}"
            )
        self.env, self.controller = env, controller
        hover, t2w = env.params.hover_rotor_speed, env.scale.thrust_to_weight
        self.design = dataclasses.replace(env.params, omega_max=hover * math.sqrt(t2w))
        self._hover_square, self._gain_up = hover**2, t2w - 1.0
        x, y, z = env.task.target
        held = Reference.constant(x=x, y=y, z=z)  # the reference a controller is given: 18 numbers
        self._reference = held.evaluate(0.0).reshape(18)
        controller.start(self.design, env.num_envs)

    def __call__(self) -> np.ndarray:
        """The actions ``(num_envs, 4)`` for the environments' present states."""
        env = self.env
        t = float(env.stepper.time.max())
        return self.actions(self.controller(t, env.stepper.state, self._reference))

    def actions(self, commands: np.ndarray) -> np.ndarray:
        """The rotor-speed actions ``(n, 4)`` (float32, in [-1, 1]) that realise
        ``commands`` ``(n, 4)`` (U1..U4 [N, N, N, N m]) on the design vehicle: the inverse of
        the environment's reading of an action, ``Omega^2 = Omega_hover^2 (1 + a gain)``
        (``gain`` ``thrust_to_weight - 1`` above hover, 1 below)."""
        relative = dynamics.mix(commands, self.design) ** 2 / self._hover_square - 1.0
        actions = np.where(relative > 0.0, relative / self._gain_up, relative)
        return np.clip(actions, -1.0, 1.0).astype(np.float32)
