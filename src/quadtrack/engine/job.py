"""What :func:`~quadtrack.engine.simulate.simulate` was asked to do, every argument checked.

:func:`check_job` takes ``simulate``'s arguments in the order a user reads them (the time grid,
the model, the runs, the controller, the size of what would be recorded) and refuses the first
bad one with a one-line message that names it; what passes is a :class:`Job`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadtrack import codes, dynamics, plants
from quadtrack._validate import INT64_MAX, positive, whole_multiple
from quadtrack.controllers.base import BoundController, Controller, FunctionController
from quadtrack.disturbances import Disturbance, MeasurementNoise
from quadtrack.engine.tableau import ButcherTableau, scheme
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.ground import Ground
from quadtrack.layout import MEMORY_SIZE
from quadtrack.params import QuadrotorParams
from quadtrack.references import Reference, Trajectory
from quadtrack.wind import Wind, any_wind


@dataclass(frozen=True)
class Job:
    """A simulation with every argument checked: what
    :func:`~quadtrack.engine.simulate.simulate` was asked to do."""

    controller: BoundController
    vehicles: list[QuadrotorParams]
    initial_state: np.ndarray  # (n_runs, 12)
    reference: Reference | Trajectory
    design: QuadrotorParams  # the controller's vehicle: a trajectory's nominal attitude is for it
    disturbances: list[Disturbance]
    winds: list[Wind]
    noise: MeasurementNoise | None
    plant: str
    variant: str
    tableau: ButcherTableau
    dt: float
    duration: float
    n_steps: int
    control_period: float | None
    hold: int  # steps per control period; 0: continuous control
    delays: np.ndarray  # measurement delay of each run [control periods]
    record_every: int
    envelope: float  # [rad]
    runaway: float
    ground: Ground | None  # None: no ground
    seed: int
    first_run: int
    threads: int
    block: int
    batch: bool  # return a batch result (else the single run)

    @property
    def n_runs(self) -> int:
        return int(self.initial_state.shape[0])

    @property
    def n_samples(self) -> int:
        return self.n_steps // self.record_every + 1


def check_job(controller: Controller | Callable[..., Any], **kw: Any) -> Job:
    """Validate the arguments of :func:`~quadtrack.engine.simulate.simulate` (one-line errors
    naming the argument) and bind the controller to its design vehicle.

    Parameters
    ----------
    controller : controller object or callable
        ``simulate``'s ``controller``.
    **kw
        ``simulate``'s keyword arguments, every one of them.

    Returns
    -------
    Job
    """
    dt = positive("simulate", "dt", kw["dt"])
    duration = positive("simulate", "duration", kw["duration"])
    n_steps = _whole_multiple("duration", duration, dt)
    period = kw["control_period"]
    hold = 0 if period is None else _whole_multiple("control_period", period, dt)
    record_every = _count("record_every", kw["record_every"], 1)
    envelope, runaway = _run_limits(kw["envelope_deg"], kw["runaway"])
    ground = _ground(kw["ground"])
    variant, plant = kw["variant"], kw["plant"]
    dynamics.check_variant(variant)
    plants.check_plant(plant, variant)
    tableau = scheme(kw["integrator"])
    threads, first_run, seed = _threads_and_streams(kw["threads"], kw["first_run"], kw["seed"])
    x0, batch = _initial_states(
        kw["initial_state"], kw["params"], (kw["disturbance"], kw["wind"]), kw["n_runs"]
    )
    n_runs = x0.shape[0]
    vehicles = _vehicles(kw["params"], n_runs)
    plants.check_motors(plant, vehicles, dt, tableau.name)
    delays = _delays(kw["measurement_delay"], n_runs, n_steps, hold)
    reference = kw["reference"] or Reference()
    if not isinstance(reference, Reference | Trajectory):
        raise ConfigurationError(
            f"reference must be a Reference or a Trajectory, got {type(reference).__name__}"
        )
    disturbances = _disturbances(kw["disturbance"], n_runs)
    winds = _winds(kw["wind"], n_runs, duration)
    bound_ctrl, design = _bind(controller, kw["gains"], kw["nominal"], vehicles, variant, plant)
    _check_output_size(
        n_runs, n_steps, record_every, plant, noisy=kw["noise"] is not None,
        windy=any_wind(winds),
    )  # fmt: skip
    block, threads = _block(kw["block"], n_runs, threads, compiled=bound_ctrl.compiled)
    return Job(
        controller=bound_ctrl, vehicles=vehicles, initial_state=x0,
        reference=reference, design=design, disturbances=disturbances, winds=winds,
        noise=kw["noise"],
        plant=plant, variant=variant, tableau=tableau, dt=dt, duration=duration,
        n_steps=n_steps, control_period=period, hold=hold, delays=delays,
        record_every=record_every, envelope=envelope, runaway=runaway, ground=ground, seed=seed,
        first_run=first_run, threads=threads, block=block, batch=batch,
    )  # fmt: skip


def _whole_multiple(name: str, value: float, dt: float) -> int:
    count = whole_multiple(value, dt)
    if count is None:
        raise ParameterError(f"{name} must be a whole multiple of dt={dt:g} s, got {value:g} s")
    return count


def _count(name: str, value: object, least: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise ParameterError(f"{name} must be an integer >= {least}, got {value!r}")
    if value > INT64_MAX:
        raise ParameterError(
            f"{name} must be <= {INT64_MAX} (the engine counts in 64-bit integers), got {value}"
        )
    return value


def _per_run(name: str, value: Any, n_runs: int) -> list[Any]:
    if isinstance(value, Sequence) and not isinstance(value, str | bytes):
        if len(value) != n_runs:
            raise ConfigurationError(f"{name} has {len(value)} entries for n_runs={n_runs}")
        return list(value)
    return [value] * n_runs


def _run_limits(envelope_deg: object, runaway: object) -> tuple[float, float]:
    """The attitude envelope [rad] (given in degrees, in (0, 90]) and the runaway bound that
    end a run."""
    degrees = positive("simulate", "envelope_deg", envelope_deg)
    if degrees > 90.0:
        raise ParameterError(f"envelope_deg must be <= 90, got {degrees:g}")
    return math.radians(degrees), positive("simulate", "runaway", runaway)


def _ground(ground: object) -> Ground | None:
    """The ground (:mod:`quadtrack.ground`), or None for none."""
    if ground is not None and not isinstance(ground, Ground):
        raise ConfigurationError(
            f"ground must be a Ground or None (no ground), got {type(ground).__name__}"
        )
    return ground


def _threads_and_streams(threads: object, first_run: object, seed: object) -> tuple[int, int, int]:
    """The batch's threads (default: numba's thread count), and the first run's index and the
    seed from which the runs' noise streams are drawn."""
    if threads is None:
        from quadtrack.kernels import default_threads

        threads = default_threads()
    threads = _count("threads", threads, 1)
    first_run = _count("first_run", first_run, 0)
    # A NumPy integer is a seed as well (metadata keeps a plain int).
    seed = _count("seed", int(seed) if isinstance(seed, np.integer) else seed, 0)
    return threads, first_run, seed


def _initial_states(
    initial_state: object, params: Any, forces: tuple[Any, Any], n_runs: object
) -> tuple[np.ndarray, bool]:
    """The initial state of every run, ``(n_runs, 12)``, and whether the caller asked for a
    batch: an explicit ``n_runs``, or a batch of initial states, vehicles, disturbances or
    winds (``forces``; whose length then gives ``n_runs``)."""
    x0 = np.zeros(dynamics.N_STATES) if initial_state is None else np.asarray(initial_state, float)
    if x0.shape[-1:] != (dynamics.N_STATES,) or x0.ndim > 2:
        raise ConfigurationError(
            f"initial_state must have shape (12,) or (n_runs, 12), got shape {x0.shape}"
        )
    if not np.all(np.isfinite(x0)):
        raise ParameterError("initial_state must be finite")
    many_params = isinstance(params, Sequence) and not isinstance(params, QuadrotorParams)
    many = [f for f in forces if isinstance(f, Sequence)]
    batch = n_runs is not None or x0.ndim == 2 or many_params or bool(many)
    if n_runs is None:
        if x0.ndim == 2:
            n_runs = x0.shape[0]
        elif many_params:
            n_runs = len(params)
        elif many:
            n_runs = len(many[0])
        else:
            n_runs = 1
    count = _count("n_runs", n_runs, 1)
    if x0.ndim == 2 and x0.shape[0] not in (1, count):  # one row is every run's
        raise ConfigurationError(f"initial_state has {x0.shape[0]} rows for n_runs={count}")
    return np.broadcast_to(x0, (count, dynamics.N_STATES)), batch


def _vehicles(params: object, n_runs: int) -> list[QuadrotorParams]:
    """The vehicle of every run (default: the paper's)."""
    vehicles = _per_run(
        "params", QuadrotorParams.preset("paper") if params is None else params, n_runs
    )
    for k, p in enumerate(vehicles):
        if not isinstance(p, QuadrotorParams):
            raise ConfigurationError(
                f"params[{k}] must be a QuadrotorParams, got {type(p).__name__}"
            )
    return vehicles


def one_vehicle(vehicles: list[QuadrotorParams]) -> bool:
    """Whether every run flies the same vehicle (equal fields). A batch often repeats one
    object: ``is`` is tried before the field compare."""
    first = vehicles[0]
    return all(p is first or p == first for p in vehicles[1:])


def _delays(delay: object, n_runs: int, n_steps: int, hold: int) -> np.ndarray:
    """The measurement delay of every run [control periods], at most the run's control
    periods, and none under continuous control (``hold == 0``)."""
    delays = np.array(
        [_count("measurement_delay", k, 0) for k in _per_run("measurement_delay", delay, n_runs)],
        dtype=np.int64,
    )
    samples = n_steps // hold + 1 if hold else 0
    if hold and delays.max() > samples:
        raise ParameterError(
            f"measurement_delay must be at most {samples} (the control periods of the run), "
            f"got {int(delays.max())}"
        )
    if hold == 0 and np.any(delays):
        raise ConfigurationError(
            "measurement_delay needs sampled control: set control_period (the delay counts "
            "control periods)"
        )
    return delays


def _disturbances(disturbance: object, n_runs: int) -> list[Disturbance]:
    """The disturbance of every run (default: none)."""
    disturbances = _per_run("disturbance", disturbance or Disturbance(), n_runs)
    for k, d in enumerate(disturbances):
        if not isinstance(d, Disturbance):
            raise ConfigurationError(
                f"disturbance[{k}] must be a Disturbance, got {type(d).__name__}"
            )
    return disturbances


def _winds(wind: object, n_runs: int, duration: float) -> list[Wind]:
    """The wind of every run (default: still air); every gust starts within the run."""
    winds = _per_run("wind", wind or Wind(), n_runs)
    for k, w in enumerate(winds):
        if not isinstance(w, Wind):
            raise ConfigurationError(f"wind[{k}] must be a Wind, got {type(w).__name__}")
        for q, gust in enumerate(w.gusts):
            if gust.start >= duration:
                raise ParameterError(
                    f"wind.gust[{q}].start must be before the run's end ({duration:g} s), got "
                    f"{gust.start:g} s"
                )
    return winds


def _bind(
    controller: Controller | Callable[..., Any],
    gains: object,
    nominal: object,
    vehicles: list[QuadrotorParams],
    variant: str,
    plant: str,
) -> tuple[BoundController, QuadrotorParams]:
    """The controller (a bare control function with its ``gains``) bound to its design vehicle
    (``nominal``, default: the first vehicle) for the plant, and that vehicle."""
    law_source: Controller | Callable[..., Any] = controller
    if gains is not None:
        if hasattr(controller, "bind") or not callable(controller):
            raise ConfigurationError("gains= is only for a bare control function")
        gain_vector = tuple(np.asarray(gains, float).ravel())
        law_source = FunctionController(controller, gain_vector)
    if nominal is not None and not isinstance(nominal, QuadrotorParams):
        raise ConfigurationError(f"nominal must be a QuadrotorParams, got {type(nominal).__name__}")
    design = vehicles[0] if nominal is None else nominal
    return _controller(law_source).bind(design, variant).for_plant(plant), design


def _controller(controller: Controller | Callable[..., Any]) -> Controller:
    if hasattr(controller, "bind"):
        return controller  # type: ignore[return-value]
    if callable(controller):
        return FunctionController(controller)
    raise ConfigurationError(
        "controller must be a controller object (with .bind) or a control function, got "
        f"{type(controller).__name__}"
    )


def _check_output_size(
    n_runs: int, n_steps: int, record_every: int, plant: str, *, noisy: bool, windy: bool
) -> None:
    """Refuse a job whose recorded arrays (and noise draws) would pass
    :data:`quadtrack.codes.MAX_OUTPUT_BYTES`."""
    n_rec = n_steps // record_every + 1
    plant_rows = plants.own_state_width(plant)
    wind_rows = 3 if windy else 0
    out_bytes = n_runs * n_rec * (12 + 6 + 4 + MEMORY_SIZE + plant_rows + wind_rows) * 8
    out_bytes += (n_steps + 1) * codes.MAX_STAGES * 18 * 8  # the reference at every stage
    noise_bytes = n_runs * n_steps * 12 * 8 if noisy else 0
    if out_bytes + noise_bytes > codes.MAX_OUTPUT_BYTES:
        raise ParameterError(
            f"this job would record {(out_bytes + noise_bytes) / 2**30:.1f} GiB "
            f"({n_runs} runs x {n_rec} samples); raise record_every or split the batch "
            f"(limit {codes.MAX_OUTPUT_BYTES / 2**30:.0f} GiB)"
        )


def _block(block: object, n_runs: int, threads: int, *, compiled: bool) -> tuple[int, int]:
    """Vehicles per compiled block (default: 1 for a single run, ``codes.BLOCK`` for a batch)
    and threads; a Python law runs one lane at a time on one thread."""
    if block not in (None, 1, codes.BLOCK):
        raise ParameterError(f"block must be None, 1 or {codes.BLOCK}, got {block!r}")
    if block is None:
        block = 1 if n_runs == 1 else codes.BLOCK
    if not compiled:
        block, threads = 1, 1  # the Python twin of the loop, one lane at a time
    return block, threads  # type: ignore[return-value]
