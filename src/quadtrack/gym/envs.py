"""Gymnasium environments on the stepper: a native vector environment and a single one.

:class:`QuadrotorVectorEnv` flies ``num_envs`` vehicles on one :class:`quadtrack.Stepper`
(collective thrust and body rates, the rate loop compiled inside the step): one compiled call
per :meth:`~QuadrotorVectorEnv.step` for every environment, and NumPy over the batch for
observations, rewards and ends, so no Python runs per environment per step (only per
environment that starts a new episode). Autoreset is Gymnasium's default ``NEXT_STEP``: the
step after an environment's episode ended starts its next one (its action is ignored, its
reward 0, neither terminated nor truncated). :class:`QuadrotorEnv` is one environment, the
same vehicle and streams as environment 0 of a vector.

Seeding: ``reset(seed=s)`` gives environment ``k`` the stream
``SeedSequence(s).spawn(...)[k]``, which does not depend on ``num_envs``; each episode's start
is drawn from its environment's own stream.

Domain randomisation (``randomize=``): environment ``k`` flies, in its episode ``e``, the
vehicle of run ``e`` of a Monte Carlo campaign (:func:`quadtrack.randomize.perturb`) whose seed
comes from the first child of its stream, ``SeedSequence(s).spawn(...)[k].spawn(1)[0]``: the
vehicle does not depend on ``num_envs`` either, and the starts are those an environment without
randomisation draws. Only the spread's vehicle fields are used: the task draws the starts
(``Spread.initial`` is not added to them), and the environments have no disturbance and no
measurement delay to spread. The actions stay scaled to the nominal vehicle (``vehicle=``:
hover thrust is its ``m g``) and the rate loop keeps its inertia, as a flight controller knows
only its airframe's nominal model.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from quadtrack import codes
from quadtrack._validate import positive, whole_multiple
from quadtrack.engine.stepper import RateLoop, Stepper
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.gym.tasks import TASKS, ActionScale, Task, tracking
from quadtrack.kernels.observations import ctbr_commands, hover_observations
from quadtrack.params import QuadrotorParams
from quadtrack.randomize import DEFAULT_SPREAD, Spread, check_reach, perturb
from quadtrack.wind import Wind

RUNAWAY = 100.0  # any state beyond this [SI] ends the episode: the observation stays bounded
OBSERVATION_BOUND = 10.0 * RUNAWAY
N_OBS = 13
STARTS_AHEAD = 16  # starts each environment's stream draws at a time
# What an action commands: collective thrust and body rates, or each rotor's speed.
ACTIONS = ("ctbr", "rotor-speeds")


def _observation_space(width: int) -> spaces.Box:
    """Position error (3) [m], velocity error (3) [m/s], roll and pitch [rad], sin and cos of
    yaw, body rates (3) [rad/s]; on a path its acceleration (3) [m/s^2] after them."""
    high = np.full(width, OBSERVATION_BOUND, dtype=np.float32)
    high[6:8] = np.pi
    high[8:10] = 1.0
    return spaces.Box(-high, high, dtype=np.float32)


def vehicle_spread(randomize: object) -> Spread | None:
    """The vehicle spread ``randomize=`` names: a :class:`~quadtrack.randomize.Spread`,
    ``"montecarlo"`` (:data:`~quadtrack.randomize.DEFAULT_SPREAD`), a scenario's name or file
    (its ``[montecarlo]`` spread), or None; only its vehicle fields (module docstring)."""
    if randomize is None:
        return None
    if isinstance(randomize, Spread):
        spread = randomize
    elif isinstance(randomize, str | Path):
        from quadtrack.scenarios import load

        spread = DEFAULT_SPREAD if randomize == "montecarlo" else load(randomize).spread
    else:
        raise ConfigurationError(
            "randomize: expected a quadtrack.randomize.Spread, 'montecarlo' or a scenario's "
            f"name or file, got {type(randomize).__name__} {randomize!r}"
        )
    return Spread(vehicle=spread.vehicle)


def checked_wind(wind: object) -> Wind | None:
    """The air every environment flies in: a :class:`~quadtrack.wind.Wind`, or None (still)."""
    if wind is not None and not isinstance(wind, Wind):
        raise ConfigurationError(f"wind must be a quadtrack.wind.Wind, got {wind!r}")
    return wind


class QuadrotorVectorEnv(VectorEnv):  # type: ignore[misc]
    """``num_envs`` quadrotors flying a :class:`~quadtrack.gym.tasks.Task` (module docstring).

    Parameters
    ----------
    num_envs : int
    task : str or Task
        ``"hover"``, ``"recover"`` (:data:`quadtrack.gym.tasks.TASKS`) or a task of your own.
    vehicle : str or QuadrotorParams
        A preset name or a vehicle.
    plant : {"rigid-body", "euler"}
    control_rate : float
        Actions per second [Hz]; ``1 / (control_rate dt)`` integration steps each.
    dt : float
        Integration step [s].
    integrator : {"rk4", "rk2", "euler"}
    action_scale : ActionScale, optional
    rate_loop : RateLoop, optional
        The inner body-rate loop's gains.
    threads : int, optional
    randomize : Spread or str, optional
        Domain randomisation: each episode flies a vehicle drawn from this spread about
        ``vehicle`` (:func:`vehicle_spread`; module docstring). Default: none, ``vehicle``
        always.
    action : {"ctbr", "rotor-speeds"}
        What an action commands: collective thrust and body rates through the rate loop, or
        each rotor's speed (:data:`ACTIONS`; ``docs/gym.md``).
    wind : Wind, optional
        The air every environment flies in (:mod:`quadtrack.wind`), each episode's time from
        its start; its turbulence is drawn per episode from the environment's own stream, so
        that it does not depend on ``num_envs``. Default: still air.
    """

    # Gymnasium declares metadata an instance attribute with a class-level default.
    metadata: dict[str, Any] = {  # noqa: RUF012
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": [],
    }

    def __init__(
        self,
        num_envs: int = 1,
        *,
        task: str | Task = "hover",
        path: str = "figure8",
        vehicle: str | QuadrotorParams = "paper",
        plant: str = "rigid-body",
        control_rate: float = 100.0,
        dt: float = 1e-3,
        integrator: str = "rk4",
        action_scale: ActionScale | None = None,
        rate_loop: RateLoop | None = None,
        threads: int | None = None,
        randomize: Spread | str | Path | None = None,
        action: str = "ctbr",
        wind: Wind | None = None,
    ) -> None:
        if action not in ACTIONS:
            raise ConfigurationError(f"unknown action {action!r}; allowed: {', '.join(ACTIONS)}")
        self.action = action
        if isinstance(task, str) and task not in (*TASKS, "track"):
            allowed = ", ".join((*TASKS, "track"))
            raise ConfigurationError(f"unknown task {task!r}; allowed: {allowed}")
        if task == "track":
            task = tracking(path)
        self.task = TASKS[task] if isinstance(task, str) else task
        self.params = QuadrotorParams.preset(vehicle) if isinstance(vehicle, str) else vehicle
        period = 1.0 / positive("QuadrotorVectorEnv", "control_rate", control_rate)
        substeps = whole_multiple(period, dt)
        if substeps is None:
            raise ParameterError(
                f"control_rate: 1 / {control_rate:g} Hz must be a whole multiple of dt={dt:g} s"
            )
        self.substeps = substeps
        self.spread = vehicle_spread(randomize)
        self.max_steps = max(1, round(self.task.duration * control_rate))
        self.wind = checked_wind(wind)
        self.stepper = Stepper(
            num_envs, params=self.params, plant=plant, integrator=integrator, dt=dt,
            command=action, rate_loop=rate_loop, envelope_deg=self.task.envelope_deg,
            runaway=RUNAWAY, ground=self.task.ground, wind=wind,
            # An episode, and the step that ends it before the autoreset.
            horizon=(self.max_steps + 1) * period, threads=threads,
            own_vehicles=self.spread is not None,
        )  # fmt: skip
        self.num_envs = self.stepper.n_vehicles
        if self.spread is not None:  # its extreme vehicles must hover and be integrable
            check_reach(self.spread, self.params, plant=plant, dt=dt,
                        integrator=self.stepper.integrator, initial_state=np.zeros(12),
                        measurement_delay=0, control_samples=0)  # fmt: skip
        self.scale = ActionScale() if action_scale is None else action_scale
        tracks = self.task.reference is not None
        self._width = N_OBS + (3 if tracks else 0)
        self.single_observation_space = _observation_space(self._width)
        self.single_action_space = spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        # The target and its velocity per environment, where they do not move.
        self._target = np.tile(np.asarray(self.task.target, dtype=float), (self.num_envs, 1))
        self._still = np.zeros((self.num_envs, 3))
        # A path's (x, y, z) (value, rate, acceleration) at every control sample of an episode.
        self._path = None
        if tracks:
            times = np.arange(self.max_steps + 1) * (self.substeps * dt)
            path = self.task.reference.evaluate(times, self.params)[:, [4, 5, 3], :]
            self._path = np.ascontiguousarray(path)
        w, k = self.task.reward, self.scale
        self._weights = (w.alive, w.position, w.velocity, w.rate, w.effort)
        weight = self.params.m * self.params.g
        self._scale = (weight, k.thrust_to_weight, k.max_rate_roll_pitch, k.max_rate_yaw)
        self._generators: list[np.random.Generator] = []
        self._campaigns: list[int] = []  # each environment's campaign seed (randomize)
        self._episodes = np.zeros(self.num_envs, dtype=np.int64)  # since the seed
        self._mass = np.full(self.num_envs, self.params.m)  # of the vehicle flown [kg]
        self._episode_steps = np.zeros(self.num_envs, dtype=np.int64)
        self._ended = np.zeros(self.num_envs, dtype=bool)  # to start again at the next step
        # Starts drawn ahead from each environment's stream, and the next one to use.
        self._start_buffer = np.empty((self.num_envs, STARTS_AHEAD, 12))
        self._start_next = np.full(self.num_envs, STARTS_AHEAD)

    # ---- episodes -------------------------------------------------------------------------

    def _start(self, index: np.ndarray) -> None:
        """Start a new episode of the environments ``index``, from their own streams."""
        starts = self._draw_starts(index)
        mask = np.zeros(self.num_envs, dtype=bool)
        mask[index] = True
        if self.spread is not None:
            drawn = [perturb(self.spread, self._campaigns[k], int(self._episodes[k]),
                             self.params, np.zeros(12), None)[0] for k in index]  # fmt: skip
            self.stepper.set_vehicles(mask, drawn)
            self._mass[index] = [p.m for p in drawn]
        self._episodes[index] += 1
        runs = None
        if self.wind is not None:  # each episode's turbulence from its environment's stream
            campaigns = np.array([self._campaigns[k] for k in index], dtype=np.uint64)
            runs = campaigns + self._episodes[index].astype(np.uint64)  # modulo 2**64
        self.stepper.reset(mask, starts, runs)
        self._episode_steps[index] = 0
        self._ended[index] = False

    def _draw_starts(self, index: np.ndarray) -> np.ndarray:
        """The next start of each environment of ``index``, from its own stream; each stream
        draws :data:`STARTS_AHEAD` at a time (the same numbers, one Generator call where a
        reset of a few environments per step cost one each)."""
        empty = index[self._start_next[index] == STARTS_AHEAD]
        for k in empty.tolist():
            self._start_buffer[k] = self.task.starts(self._generators[k], STARTS_AHEAD)
        self._start_next[empty] = 0
        starts: np.ndarray = self._start_buffer[index, self._start_next[index]]
        self._start_next[index] += 1
        return starts

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start every environment's episode; a ``seed`` gives each its stream anew."""
        if seed is not None or not self._generators:
            streams = np.random.SeedSequence(seed).spawn(self.num_envs)
            self._generators = [np.random.default_rng(s) for s in streams]
            # A child of each stream, so that the starts are those drawn without randomize.
            self._campaigns = [int(s.spawn(1)[0].generate_state(1, np.uint64)[0]) for s in streams]
            self._episodes[:] = 0
            self._start_next[:] = STARTS_AHEAD  # nothing drawn from the new streams yet
        self._start(np.arange(self.num_envs))
        return self._observe(self.stepper.state, np.zeros((self.num_envs, 4)))[0], self._info()

    def _info(self) -> dict[str, Any]:
        """``info["mass"]``: the mass of each environment's vehicle [kg], with randomize."""
        if self.spread is None:
            return {}
        return {"mass": self._mass.copy(), "_mass": np.ones(self.num_envs, bool)}

    # ---- steps ----------------------------------------------------------------------------

    def _observe(
        self, x: np.ndarray, actions: np.ndarray, index: np.ndarray | slice = slice(None)
    ) -> tuple[np.ndarray, ...]:
        """Observations (float32), rewards and distances to the target of the measured states
        ``x`` (eq. 5 order) of environments ``index``, reached with the normalised
        ``actions``."""
        n = x.shape[0]
        obs = np.empty((n, self._width), dtype=np.float32)
        reward, distance = np.empty(n), np.empty(n)
        target, velocity = self._target[index], self._still[index]
        if self._path is not None:  # the path at each environment's own time
            sample = np.minimum(self.stepper.steps[index] // self.substeps, self.max_steps)
            ref = self._path[sample]
            target = np.ascontiguousarray(ref[:, :, 0])
            velocity = np.ascontiguousarray(ref[:, :, 1])
            obs[:, N_OBS:] = ref[:, :, 2]  # its acceleration: the feed-forward
        hover_observations(x, target, velocity, actions, self._weights, obs, reward, distance)
        return obs, reward, distance

    def _rotor_commands(self, a: np.ndarray, commands: np.ndarray, nan: np.ndarray) -> None:
        """Rotor speeds [rad/s] of the normalised actions ``a`` (clipped in place; a NaN entry
        counts as 0 and sets ``nan``): each rotor's thrust, ``Omega^2``, scaled about the
        nominal hover as the collective thrust of a CTBR action is."""
        nan[:] = np.isnan(a).any(axis=1)
        np.clip(np.nan_to_num(a, nan=0.0), -1.0, 1.0, out=a)
        gain = np.where(a > 0.0, self.scale.thrust_to_weight - 1.0, 1.0)
        np.sqrt(self.params.hover_rotor_speed**2 * (1.0 + a * gain), out=commands)

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Hold each environment's action for one control period (clipped to [-1, 1]; a NaN
        action ends its environment's episode, with a message in ``info["message"]``)."""
        a = np.array(actions, dtype=float)
        if a.shape != (self.num_envs, 4):
            raise ConfigurationError(f"actions must have shape ({self.num_envs}, 4), got {a.shape}")
        commands, nan = np.empty((self.num_envs, 4)), np.empty(self.num_envs, dtype=bool)
        if self.action == "ctbr":
            ctbr_commands(a, self._scale, commands, nan)  # clips a in place
        else:
            self._rotor_commands(a, commands, nan)
        nan &= ~self._ended
        self.stepper.step(commands, self.substeps)
        x = self.stepper._state_view()  # read before any reset below rewrites it
        obs, reward, distance = self._observe(x, a)
        self._episode_steps += 1
        status = self.stepper.status
        far = distance > self.task.max_distance
        terminated = (status != codes.RUNNING) | far | nan  # crashed into the ground as well
        truncated = (self._episode_steps >= self.max_steps) & ~terminated
        info: dict[str, Any] = {"status": status, "_status": np.ones(self.num_envs, bool),
                                "events": self.stepper.events,
                                "_events": np.ones(self.num_envs, bool)}  # fmt: skip
        if nan.any():
            info["message"] = np.where(nan, "NaN action: the episode ended", "").astype(object)
            info["_message"] = nan
        again = np.flatnonzero(self._ended)
        if again.size:  # NEXT_STEP autoreset: these start over, this step is their first obs
            self._start(again)
            start = self.stepper._state_view()[again]  # a copy of theirs only
            obs[again] = self._observe(start, np.zeros((again.size, 4)), again)[0]
            reward[again] = 0.0
            terminated[again] = truncated[again] = False
        info.update(self._info())
        self._ended = terminated | truncated
        return obs, reward, terminated, truncated, info

    def close(self, **kwargs: Any) -> None:
        """Stop the stepper's threads."""
        self.stepper.close()


class QuadrotorEnv(gym.Env):  # type: ignore[misc]
    """One quadrotor flying a task: environment 0 of a :class:`QuadrotorVectorEnv` (the same
    arguments, ``num_envs`` aside)."""

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012

    def __init__(self, **kwargs: Any) -> None:
        self._vector = QuadrotorVectorEnv(1, threads=1, **kwargs)
        self.observation_space = self._vector.single_observation_space
        self.action_space = self._vector.single_action_space

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode (``seed``: the stream of environment 0 of a vector so seeded)."""
        super().reset(seed=seed)
        obs, info = self._vector.reset(seed=seed)
        self._np_random = self._vector._generators[0]
        return obs[0], {k: v[0] for k, v in info.items() if not k.startswith("_")}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One control period with ``action`` held (see :meth:`QuadrotorVectorEnv.step`)."""
        obs, reward, terminated, truncated, info = self._vector.step(np.asarray(action)[None])
        one = {k: v[0] for k, v in info.items() if not k.startswith("_")}
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), one

    def close(self) -> None:
        """Stop the stepper."""
        self._vector.close()
