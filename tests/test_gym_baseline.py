"""A Python controller flying the Gymnasium environments (quadtrack.gym.ControllerPolicy): the
MPC as the baseline of a learned policy."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("osqp")

from quadtrack import dynamics
from quadtrack.errors import ConfigurationError
from quadtrack.gym import ControllerPolicy, QuadrotorVectorEnv


def _env(n: int, **options: object) -> QuadrotorVectorEnv:
    return QuadrotorVectorEnv(n, action="rotor-speeds", **options)  # type: ignore[arg-type]


def test_the_actions_realise_the_controllers_commands_through_the_environment() -> None:
    env = _env(6)
    policy = ControllerPolicy(env)
    p, rng = policy.design, np.random.default_rng(0)
    weight = p.m * p.g
    commands = np.column_stack([weight * rng.uniform(0.6, 1.4, 6), 0.01 * rng.normal(size=(6, 3))])
    speeds, nan = np.empty((6, 4)), np.empty(6, dtype=bool)
    env._rotor_commands(policy.actions(commands).astype(float), speeds, nan)
    # float32 actions: 6e-8 of an action, 3e-8 of a rotor speed
    np.testing.assert_allclose(speeds, dynamics.mix(commands, p), rtol=1e-6)
    assert not nan.any()
    # The design vehicle's rotor limit is the action's range: the top speed is action 1.
    assert policy.actions(np.array([[4 * p.b * p.omega_max**2, 0, 0, 0]]))[0] == pytest.approx(1)


def test_the_mpc_holds_every_hover_environment_for_its_episode() -> None:
    env = _env(16)
    policy = ControllerPolicy(env)
    env.reset(seed=3)
    for _ in range(env.max_steps):
        obs, _, terminated, truncated, _ = env.step(policy())
        assert not terminated.any()
    assert truncated.all()
    assert np.linalg.norm(obs[:, 0:3], axis=1).max() < 0.01  # [m] from the target


@pytest.mark.parametrize(
    ("options", "controller", "match"),
    [
        ({"action": "ctbr"}, "mpc", "action='rotor-speeds', got action='ctbr'"),
        ({"task": "track"}, "mpc", "holds its target"),
        ({}, "lqr", "a Python controller sampled at the environment's 100 Hz"),
    ],
)
def test_an_environment_the_policy_cannot_fly_is_refused(
    options: dict[str, object], controller: str, match: str
) -> None:
    env = QuadrotorVectorEnv(2, **{"action": "rotor-speeds", **options})  # type: ignore[arg-type]
    with pytest.raises(ConfigurationError, match=match):
        ControllerPolicy(env, controller)
