"""The Gymnasium environments: the checker, seeding, a hover policy, clipping and NaN actions,
domain randomisation."""

from __future__ import annotations

import importlib.util
import runpy
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import quadtrack.gym  # noqa: E402
from quadtrack import codes  # noqa: E402
from quadtrack import errors as qt_errors  # noqa: E402
from quadtrack.errors import ConfigurationError  # noqa: E402
from quadtrack.gym import QuadrotorVectorEnv, Task  # noqa: E402
from quadtrack.randomize import FieldSpread, Spread  # noqa: E402
from quadtrack.scenarios import builtin_text  # noqa: E402
from quadtrack.wind import Dryden, Wind  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def hover_policy(obs: np.ndarray, g: float = 9.8, feedforward: bool = False) -> np.ndarray:
    """CTBR from a position PD (2 s^-2, 2.5 s^-1, plus a path's acceleration with
    ``feedforward``) through small-angle tilt commands and an attitude loop (8 s^-1),
    normalised as :class:`quadtrack.gym.ActionScale` (defaults)."""
    e, v = obs[:, 0:3].astype(float), obs[:, 3:6].astype(float)
    accel = -2.0 * e - 2.5 * v + (obs[:, 13:16] if feedforward else 0.0)
    s_psi, c_psi = obs[:, 8], obs[:, 9]
    roll = (accel[:, 0] * s_psi - accel[:, 1] * c_psi) / g
    pitch = (accel[:, 0] * c_psi + accel[:, 1] * s_psi) / g
    thrust = (1.0 + accel[:, 2] / g) / (np.cos(obs[:, 6]) * np.cos(obs[:, 7]))  # weights
    a = np.empty((len(obs), 4))
    a[:, 0] = thrust - 1.0  # thrust_to_weight 2: one weight per unit either side of hover
    a[:, 1] = 8.0 * (roll - obs[:, 6]) / 5.0
    a[:, 2] = 8.0 * (pitch - obs[:, 7]) / 5.0
    a[:, 3] = -2.0 * np.arctan2(s_psi, c_psi) / 2.0
    return np.clip(a, -1.0, 1.0).astype(np.float32)


@pytest.mark.parametrize("name", sorted(quadtrack.gym.IDS))
def test_the_single_environment_passes_the_checker_without_a_warning(name: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(name)
        check_env(env.unwrapped)
        env.reset(seed=1)
        env.step(env.action_space.sample())
    env.close()


def test_make_vec_gives_the_native_vector_environment() -> None:
    env = gym.make_vec("quadtrack/Hover-v0", num_envs=40, vectorization_mode="vector_entry_point")
    assert isinstance(env, QuadrotorVectorEnv) and env.num_envs == 40
    assert env.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs, _ = env.reset(seed=0)
    assert obs.shape == (40, 13) and obs.dtype == np.float32
    assert env.single_action_space.dtype == np.float32
    assert env.observation_space.contains(obs)
    env.close()


def _first_observations(n_envs: int, k: int, actions: np.ndarray) -> np.ndarray:
    """Environment ``k``'s first observations, of a vector of ``n_envs`` seeded 11, each
    environment ``j`` sent ``actions[j]``."""
    return _first_flights(n_envs, k, actions)[0]


def _first_flights(
    n_envs: int, k: int, actions: np.ndarray, randomize: object = None, **options: Any
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_first_observations` and, with ``randomize``, the mass of environment ``k``'s
    vehicle at each [kg] (NaN without); ``options`` for the environment."""
    env = QuadrotorVectorEnv(n_envs, randomize=randomize, **options)  # type: ignore[arg-type]
    obs, info = env.reset(seed=11)
    seen, masses = [obs[k]], [info["mass"][k] if info else np.nan]
    for t in range(actions.shape[1] - 1):
        obs, *_, info = env.step(actions[:n_envs, t])
        seen.append(obs[k])
        masses.append(info["mass"][k] if "mass" in info else np.nan)
    env.close()
    return np.array(seen), np.array(masses)


def test_an_environments_stream_does_not_depend_on_the_number_of_environments() -> None:
    # Random actions crash many episodes: the autoreset starts come from the streams too.
    actions = np.random.default_rng(5).uniform(-1, 1, (64, 100, 4)).astype(np.float32)
    for k, n in ((0, 1), (5, 8), (37, 40)):
        alone = _first_observations(n, k, actions)
        among = _first_observations(64, k, actions)
        assert np.array_equal(alone, among), (k, n)
    single = gym.make("quadtrack/Hover-v0").unwrapped
    obs, _ = single.reset(seed=11)
    first = [obs]
    for t in range(99):
        first.append(single.step(actions[0, t])[0])
    assert np.array_equal(np.array(first), _first_observations(1, 0, actions))


def test_an_environments_turbulence_does_not_depend_on_the_number_of_environments() -> None:
    # Random actions crash episodes early: later episodes draw their turbulence anew.
    wind = Wind(steady=(3.0, 0.0, 0.0), dryden=Dryden.low_altitude(2.0, 6.0))
    actions = np.random.default_rng(6).uniform(-1, 1, (40, 100, 4)).astype(np.float32)
    for k, n in ((0, 1), (37, 40)):
        alone = _first_flights(n, k, actions, wind=wind)[0]
        among = _first_flights(40, k, actions, wind=wind)[0]
        assert np.array_equal(alone, among), (k, n)
    still = _first_flights(1, 0, actions)[0]
    assert np.abs(still - alone).max() > 1e-3  # the wind moved the vehicle


def test_each_episode_flies_turbulence_of_its_own() -> None:
    wind = Wind(steady=(3.0, 0.0, 0.0), dryden=Dryden.low_altitude(2.0, 6.0))
    env = QuadrotorVectorEnv(1, wind=wind)
    env.reset(seed=3)
    env.step(np.zeros((1, 4), np.float32))
    first = env.stepper.wind
    env.reset()  # the next episode of the same stream
    env.step(np.zeros((1, 4), np.float32))
    assert not np.array_equal(first, env.stepper.wind)
    env.reset(seed=3)
    env.step(np.zeros((1, 4), np.float32))
    assert np.array_equal(first, env.stepper.wind)
    env.close()


def test_each_episode_starts_from_its_streams_next_twelve_draws() -> None:
    # Starts are drawn STARTS_AHEAD at a time: the same numbers as one start per episode.
    from quadtrack.gym.envs import STARTS_AHEAD

    env = gym.make_vec(  # the Euler plant starts exactly at the start drawn
        "quadtrack/Hover-v0", num_envs=3, plant="euler", vectorization_mode="vector_entry_point"
    )
    vector = env.unwrapped
    env.reset(seed=7)
    episodes = STARTS_AHEAD + 3  # past the first refill
    seen = [vector.stepper.state[1].copy()]
    for _ in range(episodes - 1):
        vector._start(np.array([1]))
        seen.append(vector.stepper.state[1].copy())
    stream = np.random.default_rng(np.random.SeedSequence(7).spawn(3)[1])
    centre, half_width = vector.task.box
    expected = [centre + stream.uniform(-1.0, 1.0, 12) * half_width for _ in range(episodes)]
    assert np.array_equal(np.array(seen), np.array(expected))
    env.close()


def test_an_environments_drawn_vehicles_do_not_depend_on_the_number_of_environments() -> None:
    # Full roll rate tips every vehicle over within 0.3 s: each autoreset draws a vehicle.
    actions = np.random.default_rng(5).uniform(-1, 1, (64, 100, 4)).astype(np.float32)
    actions[:, :, 1] = 1.0
    nominal = QuadrotorVectorEnv(1).params.m
    for k, n in ((0, 1), (5, 8)):
        alone, alone_masses = _first_flights(n, k, actions, "montecarlo")
        among, among_masses = _first_flights(64, k, actions, "montecarlo")
        assert np.array_equal(alone, among), (k, n)
        assert np.array_equal(alone_masses, among_masses), (k, n)
        masses = np.unique(alone_masses)
        assert masses.size >= 3, masses  # a vehicle of its own each episode
        assert np.all(np.abs(masses / nominal - 1.0) <= 0.1)  # the +-10 % of DEFAULT_SPREAD
        # The starts are those drawn without randomisation: the vehicle has a stream apart.
        plain = _first_observations(n, k, actions)
        assert np.array_equal(alone[0], plain[0])
        assert not np.array_equal(alone, plain)  # other vehicles fly


def test_a_spread_of_nothing_flies_the_environments_bit_for_bit_as_none() -> None:
    # Every lane its own coefficients (the stepper's own_vehicles loop), the nominal ones.
    actions = np.random.default_rng(7).uniform(-1, 1, (16, 100, 4)).astype(np.float32)
    for k in (0, 9):
        got, masses = _first_flights(16, k, actions, Spread())
        assert np.array_equal(got, _first_observations(16, k, actions))
        assert np.all(masses == QuadrotorVectorEnv(1).params.m)


STILL = Task("still", position_spread=0.0, velocity_spread=0.0, tilt_spread=0.0,
             yaw_spread=0.0, rate_spread=0.0)  # fmt: skip


def test_each_environment_flies_the_vehicle_it_drew() -> None:
    # From rest, level at the target, the hover action holds the nominal weight m0 g: a
    # vehicle of mass m with vertical drag K4 l accelerates at a = g (m0 / m - 1) less its
    # drag k = K4 l / m, so z - z0 = (a / k) (t - (1 - exp(-k t)) / k) exactly.
    env = QuadrotorVectorEnv(8, task=STILL, plant="euler", randomize="montecarlo")
    _, info = env.reset(seed=0)
    steps = 30
    for _ in range(steps):
        obs, *_, step_info = env.step(np.zeros((8, 4), np.float32))
    vehicles = env.stepper.vehicles
    m0, g, t = env.params.m, env.params.g, steps / 100.0
    m = np.array([p.m for p in vehicles])
    assert np.array_equal(info["mass"], m) and np.array_equal(step_info["mass"], m)
    k = np.array([p.K4 * p.l for p in vehicles]) / m
    a = g * (m0 / m - 1.0)
    np.testing.assert_allclose(obs[:, 2], a / k * (t - (1.0 - np.exp(-k * t)) / k), rtol=1e-6)
    assert np.any(m > m0) and np.any(m < m0)
    assert np.all(np.sign(obs[:, 2]) == np.sign(m0 - m))  # the heavier sink, the lighter rise
    plain = QuadrotorVectorEnv(2, task=STILL, plant="euler")
    plain.reset(seed=0)
    for _ in range(steps):
        held, *_ = plain.step(np.zeros((2, 4), np.float32))
    assert np.all(held[:, 2] == 0.0)  # the nominal vehicle hovers


def test_a_scenario_files_montecarlo_spread_draws_the_vehicles(tmp_path: Path) -> None:
    path = tmp_path / "narrow.toml"
    path.write_text(builtin_text("I") + "\n[montecarlo]\nvehicle = { m = 2.0 }\n")
    env = QuadrotorVectorEnv(64, randomize=str(path))
    _, info = env.reset(seed=3)
    spread = np.abs(info["mass"] / env.params.m - 1.0)
    assert 0.015 < spread.max() <= 0.02  # +-2 %, most of it reached by 64 draws
    assert all(p.Ix == env.params.Ix for p in env.stepper.vehicles)  # m alone moves
    env.close()


@pytest.mark.parametrize("value", [3, ["montecarlo"], Spread])
def test_a_bad_randomize_is_refused_in_one_line(value: object) -> None:
    with pytest.raises(ConfigurationError, match=r"^randomize: expected a") as error:
        QuadrotorVectorEnv(2, randomize=value)  # type: ignore[arg-type]
    assert "\n" not in str(error.value)


def test_a_spread_whose_extreme_vehicle_cannot_hover_is_refused() -> None:
    with pytest.raises(qt_errors.ParameterError, match=r"^montecarlo\.vehicle: .* cannot hover"):
        # px4-sih-1kg's rotors lift twice its weight: 1.5 times the mass on rotors of half
        # the thrust constant cannot hover.
        spread = Spread(vehicle={"m": FieldSpread(50.0), "b": FieldSpread(50.0)})
        QuadrotorVectorEnv(2, vehicle="px4-sih-1kg", randomize=spread)


def test_the_single_environment_with_randomize_passes_the_checker() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make("quadtrack/Hover-v0", randomize="montecarlo")
        check_env(env.unwrapped)
        _, info = env.reset(seed=1)
        assert isinstance(info["mass"], float)
        env.step(env.action_space.sample())
    env.close()


@pytest.mark.parametrize("name", ["quadtrack/Hover-v0", "quadtrack/Recover-v0"])
def test_a_hover_policy_keeps_every_environment_alive_for_the_episode(name: str) -> None:
    env = gym.make_vec(name, num_envs=64, vectorization_mode="vector_entry_point")
    obs, _ = env.reset(seed=2)
    for t in range(env.max_steps):
        obs, reward, terminated, truncated, _ = env.step(hover_policy(obs))
        assert not terminated.any(), t
        assert truncated.all() == (t == env.max_steps - 1)
    assert np.all(np.linalg.norm(obs[:, 0:3], axis=1) < 0.01)  # at the target, in 5 s
    assert np.all(reward > 0.99)
    env.close()


def test_actions_are_clipped_and_a_nan_ends_only_its_environment() -> None:
    env = QuadrotorVectorEnv(3)
    other = QuadrotorVectorEnv(3)
    env.reset(seed=4)
    other.reset(seed=4)
    wild = np.array([[5.0, -3.0, 2.0, -9.0], [0.1, 0.0, 0.0, 0.0], [np.nan, 0.0, 0.0, 0.0]])
    obs, _, terminated, _, info = env.step(wild.astype(np.float32))
    clipped, *_ = other.step(np.clip(np.nan_to_num(wild), -1, 1).astype(np.float32))
    assert np.array_equal(obs[:2], clipped[:2])
    assert list(terminated) == [False, False, True]
    assert info["_message"].tolist() == [False, False, True]
    assert info["message"][2] == "NaN action: the episode ended"
    obs, reward, terminated, truncated, _ = env.step(np.zeros((3, 4), np.float32))
    assert reward[2] == 0.0 and not terminated[2] and not truncated[2]  # its next episode
    assert np.all(np.isfinite(obs))


def test_rotor_speed_actions_scale_each_rotors_thrust_about_hover() -> None:
    """a = 0: the hover speed; a = 1: thrust_to_weight times the hover thrust (Omega^2);
    a = -1: stopped; clipped beyond; a NaN ends only its environment. The paper's vehicle has
    neither rotor limits nor motor lag: the rotors turn at the commanded speed."""
    env = QuadrotorVectorEnv(3, action="rotor-speeds")
    env.reset(seed=5)
    hover = env.params.hover_rotor_speed
    t2w = env.scale.thrust_to_weight
    actions = np.array([[0.0, 1.0, -1.0, 0.5], [7.0, -0.25, 0.0, 0.0], [np.nan, 0, 0, 0]])
    _, _, terminated, _, info = env.step(actions.astype(np.float32))
    expected = np.array([
        [hover, hover * np.sqrt(t2w), 0.0, hover * np.sqrt(1.0 + 0.5 * (t2w - 1.0))],
        [hover * np.sqrt(t2w), hover * np.sqrt(0.75), hover, hover],
        [hover, hover, hover, hover],
    ])  # fmt: skip
    np.testing.assert_allclose(env.stepper.rotor_speeds, expected, rtol=1e-15)
    assert list(terminated) == [False, False, True] and info["_message"][2]
    env.close()


def test_hover_actions_hold_a_level_vehicle_at_its_point() -> None:
    """Zero rotor-speed actions are the hover speeds: a level vehicle at rest stays there."""
    env = QuadrotorVectorEnv(2, action="rotor-speeds")
    env.reset(seed=6)
    start = np.zeros((2, 12))
    start[:, 6] = 1.0
    env.stepper.reset(np.ones(2, bool), start)
    for _ in range(100):
        env.step(np.zeros((2, 4), np.float32))
    np.testing.assert_allclose(env.stepper.state, start, atol=1e-9)
    env.close()


def test_the_single_environment_with_rotor_speed_actions_passes_the_checker() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make("quadtrack/Hover-v0", action="rotor-speeds")
        check_env(env.unwrapped)
    env.close()


def test_leaving_the_envelope_terminates_with_the_stepper_status() -> None:
    env = QuadrotorVectorEnv(2)
    env.reset(seed=0)
    spin = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]], np.float32)
    for _ in range(60):
        _, _, terminated, _, info = env.step(spin)
        if terminated[0]:
            break
    assert terminated.tolist() == [True, False]
    assert info["status"][0] == codes.LEFT_ENVELOPE


def test_hitting_the_ground_terminates_as_a_crash() -> None:
    # No thrust (action -1) from about 1 m: a fall of about 0.45 s; hovering (action 0) at
    # about 1 m, the other environment flies on.
    env = QuadrotorVectorEnv(2)
    env.reset(seed=0)
    drop = np.array([[-1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]], np.float32)
    steps = 0
    while steps < 100:
        _, _, terminated, _, info = env.step(drop)
        steps += 1
        if terminated[0]:
            break
    assert terminated.tolist() == [True, False] and 30 <= steps <= 80
    assert info["status"].tolist() == [codes.CRASHED, codes.RUNNING]


def _tracking_error(feedforward: bool) -> float:
    """Largest position error from 5 s on of the policy along the figure-8 path."""
    env = gym.make_vec("quadtrack/Track-v0", num_envs=16, vectorization_mode="vector_entry_point")
    obs, _ = env.reset(seed=6)
    assert obs.shape == (16, 16)
    worst = 0.0
    for t in range(env.max_steps):
        obs, _, terminated, truncated, _ = env.step(hover_policy(obs, feedforward=feedforward))
        assert not terminated.any(), t
        if t >= 500:
            worst = max(worst, float(np.abs(obs[:, 0:3]).max()))
    assert truncated.all()
    env.close()
    return worst


def test_track_observes_the_path_and_its_feed_forward() -> None:
    # The path's acceleration in the observation is what the policy needs to keep up: with it
    # the error is that of the attitude loop's lag, without it the PD's steady lag behind
    # a moving target.
    with_ff, without = _tracking_error(True), _tracking_error(False)
    assert with_ff < 0.03
    assert without > 2.0 * with_ff


def test_the_training_example_runs(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    curve = tmp_path / "curve.csv"
    figure = tmp_path / "curve.png"
    argv = ["train_hover.py", "--generations", "2", "--population", "4", "--episodes", "2",
            "--held-out", "8", "--curve", str(curve), "--figure", str(figure)]  # fmt: skip
    monkeypatch.setattr(sys, "argv", argv)
    runpy.run_path(str(ROOT / "examples" / "train_hover.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "held-out starts:" in out
    if importlib.util.find_spec("osqp") is not None:  # the baseline: the MPC holds all 8
        assert "mpc on the same starts: 100.0% success" in out
    assert len(curve.read_text().splitlines()) == 3
    assert figure.read_bytes().startswith(b"\x89PNG")
