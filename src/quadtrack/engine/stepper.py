"""``Stepper``: N vehicles advanced a few integration steps at a time, control back in Python.

``simulate`` hands a whole run to the compiled loop, the law compiled inside it. A controller
that is not a numba function (an MPC, an estimator, a policy network) or a reinforcement-learning
environment needs the plant advanced ``K`` steps with the commands held and control returned in
between; :class:`Stepper` does that for a batch of vehicles, in one compiled call per
:meth:`Stepper.step` (no Python per vehicle or per step), with the passes ``simulate``'s sampled
mode runs (:mod:`quadtrack.engine.stepper_loop`): the same commands from the same state give
the same states, bit for bit.

Command levels (``command=``), each ``(n_vehicles, 4)`` per call:

- ``"inputs"``: ``(U1, U2, U3, U4)`` [N, N, N, N m];
- ``"rotor-speeds"``: ``(Omega1 .. Omega4)`` [rad/s], mixed with each vehicle's ``b``, ``d``;
- ``"ctbr"``: collective thrust ``U1`` [N] and body rates ``(p, q, r)`` [rad/s], tracked by an
  inner rate loop at every integration step (:class:`RateLoop`), the interface PX4, Betaflight
  and the Crazyflie firmware expose.

A vehicle ends (its :attr:`~Stepper.status` leaves ``RUNNING``) as a ``simulate`` run does:
diverged, crashed into the ground (where there is one: ``ground=``), left the envelope, ran
away, or was driven to a non-finite state by a command that was not finite
(``CONTROLLER_NAN``); it then keeps its last good state and time until :meth:`~Stepper.reset`.
A vehicle that touches the ground slowly rests on it (:mod:`quadtrack.ground`).

Wind (``wind=``, :mod:`quadtrack.wind`) and disturbances (``disturbance=``,
:mod:`quadtrack.disturbances`) act as in ``simulate``, at each vehicle's own time since its
reset (:mod:`quadtrack.engine.stepper_forces`): steady wind, gusts and a disturbance as given,
and Dryden turbulence drawn for ``horizon`` seconds at every reset, vehicle ``g``'s ``e``-th
start from the stream ``(seed, first_run + g + e n_vehicles)`` unless :meth:`~Stepper.reset`
names the streams (``runs=``). A first start is therefore run ``first_run + g`` of
``simulate``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadtrack import codes, layout, plants
from quadtrack._validate import positive
from quadtrack.disturbances import Disturbance
from quadtrack.engine import rows
from quadtrack.engine.helpers import Helpers
from quadtrack.engine.job import (  # the checks simulate makes
    _disturbances,
    _ground,
    _run_limits,
    _threads_and_streams,
    _vehicles,
    _winds,
    one_vehicle,
)
from quadtrack.engine.stepper_forces import StepperForces
from quadtrack.engine.tableau import scheme
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.ground import Ground, limits
from quadtrack.params import QuadrotorParams
from quadtrack.wind import Wind

COMMAND_LEVELS = ("inputs", "rotor-speeds", "ctbr")


@dataclass(frozen=True)
class RateLoop:
    """Gains of the ``ctbr`` level's inner rate loop.

    Torque ``tau = I k (omega_c - omega) + omega x (I omega)`` with ``I`` the design vehicle's
    inertia (``nominal``, the first vehicle by default, as a flight controller is tuned for its
    airframe): each body rate then follows its command at first order with time constant
    ``1/k`` on a rigid body without drag, rotor inertia or motor lag.
    """

    k_roll_pitch: float = 20.0  # rate bandwidth of p and q [1/s]
    k_yaw: float = 10.0  # rate bandwidth of r [1/s]

    def __post_init__(self) -> None:
        for name in ("k_roll_pitch", "k_yaw"):
            object.__setattr__(self, name, positive("RateLoop", name, getattr(self, name)))

    def packed(self, params: QuadrotorParams) -> tuple[float, ...]:
        """The gain tuple :func:`quadtrack.engine.stepper_loop.rate_loop` reads."""
        k, kz = self.k_roll_pitch, self.k_yaw
        return (k, k, kz, params.Ix, params.Iy, params.Iz, 1.0 / params.l)


def _count(name: str, value: object, least: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < least:
        raise ParameterError(f"Stepper: {name} must be an integer >= {least}, got {value!r}")
    return int(value)


class Stepper:
    """N vehicles on a plant, advanced ``substeps`` integration steps per :meth:`step`.

    Parameters
    ----------
    n_vehicles : int
        Vehicles in the batch.
    params : QuadrotorParams or sequence of them, optional
        The vehicle, or one per vehicle. Default: ``QuadrotorParams.preset("paper")``.
    plant : {"euler", "rigid-body"}
        The Euler plant in its coupled variant, or the rigid body (:mod:`quadtrack.plants`).
    integrator : {"rk4", "rk2", "euler"}
    dt : float
        Integration step [s].
    command : {"inputs", "rotor-speeds", "ctbr"}
        What :meth:`step` receives (module docstring).
    rate_loop : RateLoop, optional
        The ``ctbr`` level's gains (default ``RateLoop()``).
    nominal : QuadrotorParams, optional
        The vehicle the rate loop is tuned for (default: the first vehicle).
    initial_state : array_like, shape (12,) or (n_vehicles, 12), optional
        Eq. (5) states to start from [rad, rad/s, m, m/s]; default at rest at the origin.
    envelope_deg, runaway : float
        Where a vehicle ends: ``|phi|`` or ``|theta|`` [deg], in (0, 90]; any plant state [SI].
    ground : Ground, optional
        The ground the vehicles rest on or crash into (:mod:`quadtrack.ground`); default none.
    wind : Wind or sequence of Wind, optional
        The air each vehicle flies in (one for all, or one per vehicle); default still air.
    disturbance : Disturbance or sequence of Disturbance, optional
        Accelerations added to each vehicle's dynamics at its own time (one for all, or one
        per vehicle, with sinusoids at the same frequencies); default none.
    seed, first_run : int
        Where the vehicles' turbulence streams start (module docstring), as ``simulate``'s.
    horizon : float, optional
        How long a vehicle flies after a reset [s], for which its turbulence and the
        disturbance's sines are tabulated; needed where there are any, and a vehicle may then
        not step more than one step past it.
    threads : int, optional
        Threads per call (default ``numba.get_num_threads()``).
    own_vehicles : bool
        Give every vehicle its own coefficients in the compiled loop even where they are all
        the same, so that :meth:`set_vehicles` may change them (a loop that shares one
        vehicle's coefficients reads them as constants, a little faster).
    """

    def __init__(
        self,
        n_vehicles: int,
        *,
        params: QuadrotorParams | Sequence[QuadrotorParams] | None = None,
        plant: str = "euler",
        integrator: str = "rk4",
        dt: float = 1e-3,
        command: str = "inputs",
        rate_loop: RateLoop | None = None,
        nominal: QuadrotorParams | None = None,
        initial_state: object = None,
        envelope_deg: float = 90.0,
        runaway: float = 1e4,
        ground: Ground | None = None,
        wind: Wind | Sequence[Wind] | None = None,
        disturbance: Disturbance | Sequence[Disturbance] | None = None,
        seed: int = 0,
        first_run: int = 0,
        horizon: float | None = None,
        threads: int | None = None,
        own_vehicles: bool = False,
    ) -> None:
        self.n_vehicles = _count("n_vehicles", n_vehicles, 1)
        plants.check_plant(plant, "coupled")
        if command not in COMMAND_LEVELS:
            raise ConfigurationError(
                f"unknown command level {command!r}; allowed: {', '.join(COMMAND_LEVELS)}"
            )
        self.plant, self.command, self.dt = plant, command, positive("Stepper", "dt", dt)
        self.integrator = scheme(integrator).name
        vehicles = _vehicles(params, self.n_vehicles)
        plants.check_motors(plant, vehicles, self.dt, self.integrator)
        self.vehicles = vehicles
        self.envelope, self.runaway = _run_limits(envelope_deg, runaway)
        self.ground = _ground(ground)
        self.rate_loop = RateLoop() if rate_loop is None else rate_loop
        self.nominal = vehicles[0] if nominal is None else nominal
        self.threads, self.first_run, self.seed = _threads_and_streams(threads, first_run, seed)
        self.horizon = None if horizon is None else positive("Stepper", "horizon", horizon)
        self.winds = _winds(wind, self.n_vehicles, self.horizon or math.inf)
        self.disturbances = _disturbances(disturbance, self.n_vehicles)
        self._lay_out(vehicles, own_vehicles)
        self.reset(states=initial_state)

    # ---- layout ---------------------------------------------------------------------------

    def _lay_out(self, vehicles: list[QuadrotorParams], own_vehicles: bool) -> None:
        from quadtrack.engine import kernel, stepper_loop
        from quadtrack.kernels.plants import PLANTS

        B = codes.BLOCK
        self._n_blocks = -(-self.n_vehicles // B)
        n_pad = self._n_blocks * B
        own = own_vehicles or not one_vehicle(vehicles)
        if own:
            coef = np.stack([layout.coefficients(p) for p in vehicles], axis=1)
            coef = np.concatenate([coef, np.repeat(coef[:, -1:], n_pad - self.n_vehicles, 1)], 1)
        else:
            coef = np.repeat(layout.coefficients(vehicles[0])[:, None], n_pad, axis=1)
        forces = StepperForces(
            self.winds, self.disturbances, n_pad, integrator=self.integrator, dt=self.dt,
            horizon=self.horizon, seed=self.seed, first_run=self.first_run,
        )  # fmt: skip
        self._forces, self.windy, self.disturbed = forces, forces.windy, forces.disturbed
        self._n_rows = rows.DL_ROW + forces.lanes.shape[0]
        self._work = np.zeros((self._n_blocks, self._n_rows * B))
        # Every vehicle's coefficients sit in its buffer (the command pass mixes with them),
        # whether or not the loop reads them there (own) or as loop constants (shared).
        view = self._rows()
        view[:, rows.C_ROW : rows.C_ROW + rows.NC, :] = coef.reshape(
            rows.NC, self._n_blocks, B
        ).transpose(1, 0, 2)
        # Each vehicle's disturbance coefficients, as simulate's (none where undisturbed).
        lanes = forces.lanes.reshape(-1, self._n_blocks, B).transpose(1, 0, 2)
        view[:, rows.DL_ROW :, :] = lanes
        self._vehicles = np.ascontiguousarray(coef if own else coef[:, :1])
        self._width = 12 if self.plant == "euler" else len(plants.RIGID_BODY_STATE_NAMES)
        self._status = np.zeros(n_pad, dtype=np.int64)
        self._seen = np.zeros(n_pad, dtype=np.int64)
        self._steps = np.zeros(n_pad, dtype=np.int64)
        self._event_t = np.full((n_pad, codes.N_EVENTS), np.nan)
        self._event_x = np.full((n_pad, codes.N_EVENTS, rows.NX), np.nan)
        self._scratch = (np.zeros(n_pad), np.zeros((n_pad, rows.NX)))  # the loop's end records
        self._commands = np.zeros((n_pad, 4))
        # Measured states, what the rotors realise and the wind, as the compiled passes leave
        # them.
        self._published = (
            np.zeros((n_pad, rows.NX)), np.zeros((n_pad, rows.NA)), np.zeros((n_pad, 3)),
        )  # fmt: skip
        plant = PLANTS[self.plant, "coupled"]
        integrator = kernel.INTEGRATORS[self.integrator]
        choices = {"own_vehicles": own, "disturbed": self.disturbed, "windy": self.windy}
        self._step_entry, self._reset_entry = (
            stepper_loop.entry_point(what, self.command, plant, integrator, lanes=B, **choices)
            for what in ("step", "reset")
        )
        gains = self.rate_loop.packed(self.nominal)
        self._control = (
            0, self.dt, self.envelope, self.runaway, limits(self.ground), self._width, gains,
        )  # fmt: skip
        # Every block does the same work: one chunk of blocks per thread, the calling thread's
        # first.
        edges = np.linspace(0, self._n_blocks, min(self._n_blocks, self.threads) + 1)
        self._chunks = list(itertools.pairwise(edges.astype(int).tolist()))
        self._helpers = Helpers(len(self._chunks) - 1) if len(self._chunks) > 1 else None
        # What a reset hands its entry: the lanes' start states and which lanes start.
        self._reset_states = np.zeros((self._n_blocks * codes.BLOCK, self._width))
        self._reset_mask = np.zeros(self._n_blocks * codes.BLOCK, bool)

    def _rows(self) -> np.ndarray:
        """The work buffers as ``(block, row, lane)`` (a view)."""
        return self._work.reshape(self._n_blocks, self._n_rows, codes.BLOCK)

    def _lanes(self, first: int, width: int) -> np.ndarray:
        """Rows ``[first, first + width)`` of every vehicle, ``(n_vehicles, width)`` (a copy)."""
        block = self._rows()[:, first : first + width, :]
        return block.transpose(0, 2, 1).reshape(-1, width)[: self.n_vehicles].copy()

    def _run(self, entry: Callable[..., Any], *args: Any) -> None:
        """``entry(*args, first_block, last_block)`` over every block, a chunk per thread."""
        if self._helpers is None:
            entry(*args, 0, self._n_blocks)
            return
        self._helpers.run(entry, [(*args, a, b) for a, b in self._chunks])

    # ---- stepping -------------------------------------------------------------------------

    def step(self, commands: object, substeps: int = 1) -> None:
        """Advance every running vehicle ``substeps`` integration steps, its command held.

        Parameters
        ----------
        commands : array_like, shape (n_vehicles, 4)
            One command per vehicle, at the stepper's level (module docstring).
        substeps : int
            Integration steps (>= 0). With 0 the command is applied (its realised inputs,
            rotor speeds and events) and nothing is integrated.
        """
        u = np.asarray(commands, dtype=float)
        if u.shape != (self.n_vehicles, 4):
            raise ConfigurationError(
                f"Stepper.step: commands must have shape ({self.n_vehicles}, 4), got {u.shape}"
            )
        self._commands[: self.n_vehicles] = u
        count = _count("substeps", substeps, 0)
        n = self.n_vehicles
        self._forces.check_step(self._steps[:n], self._status[:n], count)
        control = (count, *self._control[1:])
        buffers = (self._work, self._status, self._seen, self._steps, self._event_t,
                   self._event_x, *self._scratch, self._published)  # fmt: skip
        forces = self._forces.tables
        self._run(self._step_entry, self._vehicles, self._commands, control, forces, buffers)

    def reset(self, mask: object = None, states: object = None, runs: object = None) -> None:
        """Start vehicles again: state, time, status, events and turbulence.

        Parameters
        ----------
        mask : array_like of bool, shape (n_vehicles,), optional
            Which vehicles (default: all). The others are left exactly as they are.
        states : array_like, shape (12,) or (n_selected, 12) or (n_vehicles, 12), optional
            Eq. (5) states to start from (default: at rest at the origin).
        runs : array_like of int, shape (n_selected,), optional
            The turbulence stream of each selected vehicle, ``(seed, run)`` (default: the
            module docstring's); the same stream replays the same turbulence.
        """
        n = self.n_vehicles
        chosen = np.ones(n, bool) if mask is None else np.asarray(mask)
        if chosen.shape != (n,) or chosen.dtype != bool:
            raise ConfigurationError(
                f"Stepper.reset: mask must be booleans of shape ({n},), got "
                f"{chosen.dtype} of shape {chosen.shape}"
            )
        index = np.flatnonzero(chosen)
        x0 = np.zeros(rows.NX) if states is None else np.asarray(states, dtype=float)
        if x0.shape not in ((rows.NX,), (index.size, rows.NX), (n, rows.NX)):
            raise ConfigurationError(
                f"Stepper.reset: states must have shape (12,), ({index.size}, 12) or "
                f"({n}, 12), got {x0.shape}"
            )
        if not np.all(np.isfinite(x0)):
            raise ParameterError("Stepper.reset: states must be finite")
        if x0.ndim == 2 and x0.shape[0] == n and n != index.size:
            x0 = x0[index]
        x0 = np.broadcast_to(x0, (index.size, rows.NX))
        self._forces.start(index, runs)
        self._steps[index] = 0
        # The entry reads the lanes reset only: the rows of the others are left as they were.
        start, padded = self._reset_states, self._reset_mask
        start[index] = plants.initial_state(self.plant, x0, [self.vehicles[k] for k in index])
        padded[index] = True
        if index.size:  # one thread, over the blocks that hold the vehicles reset
            blocks = index[[0, -1]] // codes.BLOCK
            clock = (self._steps, self.dt, self._forces.tables)
            self._reset_entry(
                self._work, padded, start, clock, self._published, blocks[0], blocks[1] + 1
            )
        padded[index] = False
        self._status[index] = codes.RUNNING
        self._seen[index] = 0
        self._event_t[index] = np.nan
        self._event_x[index] = np.nan

    def set_vehicles(
        self, mask: object, params: QuadrotorParams | Sequence[QuadrotorParams]
    ) -> None:
        """Fly other vehicles in the lanes ``mask`` from the next :meth:`reset` or :meth:`step`.

        Their coefficients (mass, inertia, rotor constants, drag, motors) change; their state,
        time and status do not: :meth:`reset` them to start them anew (a rigid-body start
        spins the rotors at the new vehicle's hover speed). The ``ctbr`` rate loop keeps the
        gains and the inertia of :attr:`nominal`, as a flight controller knows only its
        airframe's nominal model.

        Parameters
        ----------
        mask : array_like of bool, shape (n_vehicles,)
            Which vehicles change.
        params : QuadrotorParams or sequence of them
            One vehicle for all of them, or one per selected vehicle.

        Raises
        ------
        ConfigurationError
            On a stepper of several vehicles, all the same, built without
            ``own_vehicles=True`` (its compiled loop shares one vehicle's coefficients).
        """
        if self._vehicles.shape[1] == 1 and self.n_vehicles > 1:
            raise ConfigurationError(
                "Stepper.set_vehicles: this stepper shares one vehicle's coefficients; "
                "build it with own_vehicles=True"
            )
        n = self.n_vehicles
        chosen = np.asarray(mask)
        if chosen.shape != (n,) or chosen.dtype != bool:
            raise ConfigurationError(
                f"Stepper.set_vehicles: mask must be booleans of shape ({n},), got "
                f"{chosen.dtype} of shape {chosen.shape}"
            )
        index = np.flatnonzero(chosen)
        new = [params] * index.size if isinstance(params, QuadrotorParams) else list(params)
        if len(new) != index.size:
            raise ConfigurationError(
                f"Stepper.set_vehicles: params must be one vehicle or {index.size} (one per "
                f"selected vehicle), got {len(new)}"
            )
        vehicles = list(self.vehicles)
        for k, p in zip(index.tolist(), new, strict=True):
            vehicles[k] = p
        plants.check_motors(self.plant, vehicles, self.dt, self.integrator)
        if not new:
            return
        coef = np.stack([layout.coefficients(p) for p in new], axis=1)
        self._vehicles[:, index] = coef
        B = codes.BLOCK
        self._rows()[index // B, rows.C_ROW : rows.C_ROW + rows.NC, index % B] = coef.T
        self.vehicles = vehicles

    # ---- what the vehicles are doing ------------------------------------------------------

    @property
    def state(self) -> np.ndarray:
        """Measured states in eq. (5) order, ``(n_vehicles, 12)`` [rad, rad/s, m, m/s]."""
        return self._published[0][: self.n_vehicles].copy()

    @property
    def plant_state(self) -> np.ndarray:
        """The plant's own states, ``(n_vehicles, width)`` (12 for the Euler plant, the rigid
        body's 18 of :data:`quadtrack.plants.RIGID_BODY_STATE_NAMES`)."""
        return self._lanes(rows.X_ROW, self._width)

    @property
    def applied(self) -> np.ndarray:
        """``U1 .. U4`` the rotors realised at the last step, ``(n_vehicles, 4)``."""
        return self._published[1][: self.n_vehicles, :4].copy()

    def _state_view(self) -> np.ndarray:
        """:attr:`state` as a view of what the stepper keeps, valid until its next step or
        reset (a copy costs a gym environment's step a few percent at 4096 vehicles)."""
        view: np.ndarray = self._published[0][: self.n_vehicles]
        return view

    def _inputs_view(self) -> np.ndarray:
        """``U1 .. U4`` and the rotor speeds at the last step, ``(n_vehicles, 8)``: a view of
        what the stepper keeps, valid until its next step (:attr:`applied` and
        :attr:`rotor_speeds` are copies)."""
        view: np.ndarray = self._published[1][: self.n_vehicles]
        return view

    @property
    def wind(self) -> np.ndarray:
        """The wind at each vehicle's time, ``(n_vehicles, 3)`` [m/s], earth frame: the air its
        next step starts in (zeros in still air)."""
        return self._published[2][: self.n_vehicles].copy()

    @property
    def rotor_speeds(self) -> np.ndarray:
        """Rotor speeds at the last step, ``(n_vehicles, 4)`` [rad/s]."""
        return self._published[1][: self.n_vehicles, 4:].copy()

    @property
    def time(self) -> np.ndarray:
        """Each vehicle's time since its reset, ``(n_vehicles,)`` [s]: its steps times dt."""
        return self._steps[: self.n_vehicles] * self.dt

    @property
    def steps(self) -> np.ndarray:
        """Integration steps each vehicle made since its reset, ``(n_vehicles,)``."""
        return self._steps[: self.n_vehicles].copy()

    @property
    def status(self) -> np.ndarray:
        """Each vehicle's status code, ``(n_vehicles,)``: ``quadtrack.codes.RUNNING`` (0) or
        how it ended (:class:`quadtrack.Status`)."""
        return self._status[: self.n_vehicles].copy()

    @property
    def events(self) -> np.ndarray:
        """Event bits each vehicle met since its reset (:mod:`quadtrack.codes`)."""
        return self._seen[: self.n_vehicles].copy()

    @property
    def event_time(self) -> np.ndarray:
        """When each vehicle first met each event, ``(n_vehicles, 4)`` [s]; NaN if never."""
        return self._event_t[: self.n_vehicles].copy()

    @property
    def event_state(self) -> np.ndarray:
        """The measured state at each first event, ``(n_vehicles, 4, 12)``; NaN if never."""
        return self._event_x[: self.n_vehicles].copy()

    def hover_command(self) -> np.ndarray:
        """The command that holds each vehicle level at hover, ``(n_vehicles, 4)``, at this
        stepper's level."""
        weight = np.array([p.m * p.g for p in self.vehicles])
        if self.command == "rotor-speeds":
            speed = np.array([p.hover_rotor_speed for p in self.vehicles])
            return np.repeat(speed[:, None], 4, axis=1)
        return np.column_stack([weight, np.zeros((self.n_vehicles, 3))])

    def close(self) -> None:
        """Stop the stepper's threads."""
        if self._helpers is not None:
            self._helpers.close()
            self._helpers = None

    def __del__(self) -> None:
        helpers = getattr(self, "_helpers", None)
        if helpers is not None:
            helpers.close(wait=False)
