"""``simulate``: one run or a batch of runs of a controller on the quadrotor model.

:func:`simulate` checks its arguments into a :class:`_Job`, lays the job out as the arrays the
compiled loop reads and writes (:func:`_prepare`), runs the loop over blocks of runs on threads
(:func:`_run`) and wraps what it recorded into a :class:`SimResult` (:func:`_wrap`). Importing
this module does not import numba: the loop is compiled (or loaded from the on-disk cache) the
first time a job runs.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from quadtrack import codes, dynamics, layout, plants
from quadtrack._validate import positive, whole_multiple
from quadtrack.controllers.base import BoundController, Controller, FunctionController
from quadtrack.disturbances import Disturbance, MeasurementNoise, lane_table
from quadtrack.engine.result import SimResult
from quadtrack.engine.tableau import ButcherTableau, scheme
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.layout import MEMORY_SIZE
from quadtrack.params import QuadrotorParams
from quadtrack.references import Reference, Trajectory


def _whole_multiple(name: str, value: float, dt: float) -> int:
    count = whole_multiple(value, dt)
    if count is None:
        raise ParameterError(f"{name} must be a whole multiple of dt={dt:g} s, got {value:g} s")
    return count


def _controller(controller: Controller | Callable[..., Any]) -> Controller:
    if hasattr(controller, "bind"):
        return controller  # type: ignore[return-value]
    if callable(controller):
        return FunctionController(controller)
    raise ConfigurationError(
        "controller must be a controller object (with .bind) or a control function, got "
        f"{type(controller).__name__}"
    )


def _per_run(name: str, value: Any, n_runs: int) -> list[Any]:
    if isinstance(value, Sequence) and not isinstance(value, str | bytes):
        if len(value) != n_runs:
            raise ConfigurationError(f"{name} has {len(value)} entries for n_runs={n_runs}")
        return list(value)
    return [value] * n_runs


# The compiled loop counts steps, samples and delays in int64: a larger count would overflow.
INT64_MAX = int(np.iinfo(np.int64).max)


def _count(name: str, value: object, least: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise ParameterError(f"{name} must be an integer >= {least}, got {value!r}")
    if value > INT64_MAX:
        raise ParameterError(
            f"{name} must be <= {INT64_MAX} (the engine counts in 64-bit integers), got {value}"
        )
    return value


@dataclass(frozen=True)
class _Job:
    """A simulation with every argument checked: what :func:`simulate` was asked to do."""

    controller: BoundController
    vehicles: list[QuadrotorParams]
    initial_state: np.ndarray  # (n_runs, 12)
    reference: Reference | Trajectory
    design: QuadrotorParams  # the controller's vehicle: a trajectory's nominal attitude is for it
    disturbances: list[Disturbance]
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


def simulate(
    controller: Controller | Callable[..., Any],
    *,
    params: QuadrotorParams | Sequence[QuadrotorParams] | None = None,
    initial_state: object = None,
    reference: Reference | Trajectory | None = None,
    duration: float = 10.0,
    dt: float = 1e-3,
    n_runs: int | None = None,
    plant: str = "euler",
    variant: str = "coupled",
    integrator: str = "rk4",
    control_period: float | None = None,
    measurement_delay: int | Sequence[int] = 0,
    disturbance: Disturbance | Sequence[Disturbance] | None = None,
    noise: MeasurementNoise | None = None,
    seed: int = 0,
    first_run: int = 0,
    record_every: int = 1,
    envelope_deg: float = 90.0,
    runaway: float = 1e4,
    gains: object = None,
    threads: int | None = None,
    nominal: QuadrotorParams | None = None,
    block: int | None = None,
) -> SimResult:
    """Simulate a controller on the quadrotor model with a fixed-step Runge-Kutta scheme.

    Parameters
    ----------
    controller : controller object or callable
        A controller from :mod:`quadtrack.controllers` (anything with ``bind``), or a control
        function ``(t, state, reference, gains, memory) -> inputs`` (see
        :mod:`quadtrack.controllers.base`): numba-compiled for the fast path, plain Python for
        prototyping.
    params : QuadrotorParams or sequence of them, optional
        The vehicle, or one per run. Default: ``QuadrotorParams.preset("paper")``.
    initial_state : array_like, shape (12,) or (n_runs, 12), optional
        Initial state in eq. (5) order [rad, rad/s, m, m/s]. Default: at rest at the origin.
    reference : Reference or Trajectory, optional
        Reference for (phi, theta, psi, z, x, y): segments per channel, or a path whose roll and
        pitch channels are its nominal attitude for the controller's vehicle (``nominal`` if
        given, else the first vehicle). Default: all zero.
    duration : float
        Simulated time [s]; a whole multiple of ``dt``.
    dt : float
        Integration step [s].
    n_runs : int, optional
        Number of runs. ``None`` infers it from ``initial_state`` or ``params`` and returns a
        single-run result when there is one; an explicit ``n_runs`` always returns a batch.
    plant : {"euler", "rigid-body"}
        What is simulated (:mod:`quadtrack.plants`): the paper's Euler-angle model, or a rigid
        body with quaternion attitude, body rates and motor lag (``tau_m`` of the vehicle).
        Controllers see either through the same 12 measured states.
    variant : {"coupled", "paper-literal"}
        Model variant of the Euler plant (``quadtrack.dynamics``); the rigid body is coupled.
    integrator : {"rk4", "rk2", "euler"}
        Butcher tableau.
    control_period : float, optional
        ``None``: continuous control (the law runs at every integrator stage, as a Simulink
        continuous model). Otherwise the law runs every ``control_period`` seconds (a whole
        multiple of ``dt``) and its command is held in between.
    measurement_delay : int or sequence of int
        The law sees the measurement taken this many control periods earlier (sampled control
        only); or one delay per run.
    disturbance : Disturbance or sequence of them, optional
        Additive accelerations, evaluated at every stage; or one per run, differing only in
        amplitudes, phases and biases (:func:`quadtrack.disturbances.lane_table`).
    noise : MeasurementNoise, optional
        Noise on the measured state; run ``k`` draws from ``(seed, first_run + k)``.
    seed : int
        Seed of the noise streams.
    first_run : int
        Index of this batch's first run in a larger campaign (Monte Carlo chunks), so that a
        run's noise depends on its campaign index only, never on how the campaign is split.
    record_every : int
        Record one sample every this many steps.
    envelope_deg : float
        ``|phi|`` or ``|theta|`` at or beyond this ends a run as left-envelope [deg], in (0, 90].
    runaway : float
        Any plant state beyond this in magnitude (in its SI unit: rad, rad/s, m, m/s) ends a run
        as unstable: an unstable loop is reported when it runs away, not when it overflows.
    gains : array_like, optional
        Gain vector passed to a bare control function.
    threads : int, optional
        Threads for a batch; default ``numba.get_num_threads()`` (``NUMBA_NUM_THREADS``).
    nominal : QuadrotorParams, optional
        The vehicle the controller is designed for (its model-based terms and gains). Default:
        ``params``, or its first entry for a batch of different vehicles (the usual Monte
        Carlo setting: one controller, perturbed vehicles).
    block : {None, 1, 16}
        Vehicles per compiled block: ``None`` takes 1 for a single run and 16
        (``codes.BLOCK``) for a batch. Vector and scalar code round differently in the last
        bits; ``block=16`` makes a lone run bit-identical to the same run inside any batch
        (how ``quadtrack run --mc-run`` replays a Monte Carlo case).

    Returns
    -------
    SimResult
    """
    job = _check(
        controller, params=params, initial_state=initial_state, reference=reference,
        duration=duration, dt=dt, n_runs=n_runs, variant=variant, integrator=integrator,
        control_period=control_period, disturbance=disturbance, noise=noise, seed=seed,
        plant=plant, measurement_delay=measurement_delay,
        first_run=first_run, record_every=record_every, envelope_deg=envelope_deg,
        runaway=runaway, gains=gains, threads=threads, nominal=nominal, block=block,
    )  # fmt: skip
    layout = _prepare(job)
    _run(job, layout)
    result = _wrap(job, layout)
    return result if job.batch else result.run(0)


def _check(controller: Controller | Callable[..., Any], **kw: Any) -> _Job:
    """Validate :func:`simulate`'s arguments (one-line errors naming the argument) and bind the
    controller to its design vehicle."""
    dt = positive("simulate", "dt", kw["dt"])
    duration = positive("simulate", "duration", kw["duration"])
    n_steps = _whole_multiple("duration", duration, dt)
    period = kw["control_period"]
    hold = 0 if period is None else _whole_multiple("control_period", period, dt)
    record_every = _count("record_every", kw["record_every"], 1)
    envelope_deg = positive("simulate", "envelope_deg", kw["envelope_deg"])
    if envelope_deg > 90.0:
        raise ParameterError(f"envelope_deg must be <= 90, got {envelope_deg:g}")
    runaway = positive("simulate", "runaway", kw["runaway"])
    variant = kw["variant"]
    dynamics.check_variant(variant)
    plant = kw["plant"]
    plants.check_plant(plant, variant)
    tableau = scheme(kw["integrator"])
    threads = kw["threads"]
    if threads is None:
        from quadtrack.kernels import default_threads

        threads = default_threads()
    threads = _count("threads", threads, 1)
    first_run = _count("first_run", kw["first_run"], 0)
    seed = kw["seed"]  # a NumPy integer is a seed as well (metadata keeps a plain int)
    seed = _count("seed", int(seed) if isinstance(seed, np.integer) else seed, 0)

    initial_state, params, disturbance = kw["initial_state"], kw["params"], kw["disturbance"]
    x0 = np.zeros(dynamics.N_STATES) if initial_state is None else np.asarray(initial_state, float)
    if x0.shape[-1:] != (dynamics.N_STATES,) or x0.ndim > 2:
        raise ConfigurationError(
            f"initial_state must have shape (12,) or (n_runs, 12), got shape {x0.shape}"
        )
    if not np.all(np.isfinite(x0)):
        raise ParameterError("initial_state must be finite")
    many_params = isinstance(params, Sequence) and not isinstance(params, QuadrotorParams)
    many_disturbances = isinstance(disturbance, Sequence)
    n_runs = kw["n_runs"]
    batch = n_runs is not None or x0.ndim == 2 or many_params or many_disturbances
    if n_runs is None:
        if x0.ndim == 2:
            n_runs = x0.shape[0]
        elif many_params:
            n_runs = len(params)
        elif many_disturbances:
            n_runs = len(disturbance)
        else:
            n_runs = 1
    n_runs = _count("n_runs", n_runs, 1)
    x0 = np.broadcast_to(x0, (n_runs, dynamics.N_STATES))
    if x0.shape[0] != n_runs:
        raise ConfigurationError(f"initial_state has {x0.shape[0]} rows for n_runs={n_runs}")
    vehicles = _per_run(
        "params", QuadrotorParams.preset("paper") if params is None else params, n_runs
    )
    for k, p in enumerate(vehicles):
        if not isinstance(p, QuadrotorParams):
            raise ConfigurationError(
                f"params[{k}] must be a QuadrotorParams, got {type(p).__name__}"
            )
    plants.check_motors(plant, vehicles, dt, tableau.name)
    delays = np.array(
        [_count("measurement_delay", k, 0) for k in _per_run(
            "measurement_delay", kw["measurement_delay"], n_runs)], dtype=np.int64
    )  # fmt: skip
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
    reference = kw["reference"] or Reference()
    if not isinstance(reference, Reference | Trajectory):
        raise ConfigurationError(
            f"reference must be a Reference or a Trajectory, got {type(reference).__name__}"
        )
    disturbances = _per_run("disturbance", disturbance or Disturbance(), n_runs)
    for k, d in enumerate(disturbances):
        if not isinstance(d, Disturbance):
            raise ConfigurationError(
                f"disturbance[{k}] must be a Disturbance, got {type(d).__name__}"
            )

    law_source: Controller | Callable[..., Any] = controller
    if kw["gains"] is not None:
        if hasattr(controller, "bind") or not callable(controller):
            raise ConfigurationError("gains= is only for a bare control function")
        gain_vector = tuple(np.asarray(kw["gains"], float).ravel())
        law_source = FunctionController(controller, gain_vector)
    nominal = kw["nominal"]
    if nominal is not None and not isinstance(nominal, QuadrotorParams):
        raise ConfigurationError(f"nominal must be a QuadrotorParams, got {type(nominal).__name__}")
    design = vehicles[0] if nominal is None else nominal
    bound_ctrl = _controller(law_source).bind(design, variant).for_plant(plant)

    n_rec = n_steps // record_every + 1
    plant_rows = plants.own_state_width(plant)
    out_bytes = n_runs * n_rec * (12 + 6 + 4 + MEMORY_SIZE + plant_rows) * 8
    out_bytes += (n_steps + 1) * codes.MAX_STAGES * 18 * 8  # the reference at every stage
    noise_bytes = n_runs * n_steps * 12 * 8 if kw["noise"] is not None else 0
    if out_bytes + noise_bytes > codes.MAX_OUTPUT_BYTES:
        raise ParameterError(
            f"this job would record {(out_bytes + noise_bytes) / 2**30:.1f} GiB "
            f"({n_runs} runs x {n_rec} samples); raise record_every or split the batch "
            f"(limit {codes.MAX_OUTPUT_BYTES / 2**30:.0f} GiB)"
        )
    block = kw["block"]
    if block not in (None, 1, codes.BLOCK):
        raise ParameterError(f"block must be None, 1 or {codes.BLOCK}, got {block!r}")
    if block is None:
        block = 1 if n_runs == 1 else codes.BLOCK
    if not bound_ctrl.compiled:
        block, threads = 1, 1  # the Python twin of the loop, one lane at a time
    return _Job(
        controller=bound_ctrl, vehicles=vehicles, initial_state=x0,
        reference=reference, design=design, disturbances=disturbances, noise=kw["noise"],
        plant=plant, variant=variant, tableau=tableau, dt=dt, duration=duration,
        n_steps=n_steps, control_period=period, hold=hold, delays=delays,
        record_every=record_every,
        envelope=math.radians(envelope_deg), runaway=runaway, seed=seed,
        first_run=first_run, threads=threads, block=block, batch=batch,
    )  # fmt: skip


@dataclass
class _Layout:
    """A job as the compiled loop sees it: runs padded to whole blocks (the last run repeated;
    the padding is dropped in :func:`_wrap`), inputs and the output arrays it fills."""

    n_pad: int
    data: tuple[Any, ...]
    out: tuple[np.ndarray, ...]
    own_vehicles: bool
    disturbed: bool


def _padded(array: np.ndarray, axis: int, pad: int) -> np.ndarray:
    if pad == 0:
        # Writeable as well as contiguous: numba compiles a loop per array type, and a
        # read-only view (a broadcast initial state) would cost a second compile.
        return np.require(array, requirements=["C", "W"])
    last = np.take(array, [-1], axis=axis)
    return np.ascontiguousarray(np.concatenate([array, np.repeat(last, pad, axis)], axis))


def _stage_reference(
    reference: Reference | Trajectory, design: QuadrotorParams, stage_times: np.ndarray
) -> np.ndarray:
    """The reference at every stage time, ``(n_steps + 1, MAX_STAGES, 18)``.

    Evaluated once per distinct time: RK4's two middle stages share a time, and a step's last
    stage is the next step's first, so half the evaluations would repeat.
    """
    unique, inverse = np.unique(stage_times.ravel(), return_inverse=True)
    values = reference.evaluate(unique, design).reshape(-1, 18)
    return np.ascontiguousarray(values[inverse].reshape(-1, codes.MAX_STAGES, 18))


# A trajectory's stage table costs about as much as a short run (the flatness map at every
# stage time); Monte Carlo chunks, tuning trials and repeated runs reuse it. Frozen, hashable
# trajectories and vehicles make the key; the loop only reads the table.
@lru_cache(maxsize=8)
def _trajectory_stages(
    reference: Trajectory, design: QuadrotorParams, nodes: tuple[float, ...], dt: float, n: int
) -> np.ndarray:
    stage_times = (np.arange(n + 1)[:, None] + np.asarray(nodes)[None, :]) * dt
    return _stage_reference(reference, design, stage_times)


def _prepare(job: _Job) -> _Layout:
    """Lay ``job`` out as the arrays of the compiled loop (:mod:`quadtrack.engine.kernel`)."""
    n_runs, n_rec, ctrl = job.n_runs, job.n_samples, job.controller
    n_pad = -(-n_runs // job.block) * job.block
    pad = n_pad - n_runs
    own_vehicles = any(p != job.vehicles[0] for p in job.vehicles[1:])
    if own_vehicles:
        coef = np.stack([layout.coefficients(p) for p in job.vehicles], axis=1)
        coef = _padded(coef, 1, pad)
    else:
        coef = layout.coefficients(job.vehicles[0])[:, None]
    x0 = job.initial_state
    m0 = np.stack([np.asarray(ctrl.initial_memory(x0[k]), float) for k in range(n_runs)], 1)
    start = plants.initial_state(job.plant, x0, job.vehicles)
    # Stage times (n + c) dt, not t + c dt: the last stage's time then equals the next step's t
    # exactly. The reference and the disturbances' sines at every stage time are the same for
    # every run, so they are computed once here, not per block in the loop.
    nodes = np.full(codes.MAX_STAGES, job.tableau.c[-1])
    nodes[: job.tableau.stages] = job.tableau.c
    stage_times = (np.arange(job.n_steps + 1)[:, None] + nodes[None, :]) * job.dt
    if isinstance(job.reference, Trajectory):
        key = (job.reference, job.design, tuple(nodes), job.dt, job.n_steps)
        ref_stages = _trajectory_stages(*key)
    else:
        ref_stages = _stage_reference(job.reference, job.design, stage_times)
    dist_terms, dist_lanes = lane_table(job.disturbances)
    angle = stage_times[:, :, None] * dist_terms[None, None, :, 2]
    dist_trig = np.ascontiguousarray(np.stack([np.sin(angle), np.cos(angle)], axis=-1))
    if not any(d.sinusoids or d.bias for d in job.disturbances):
        dist_lanes = dist_lanes[:0]  # no disturbance: the loop skips it
    if job.noise is None:
        noise = np.zeros((0, 1, dynamics.N_STATES))
    else:
        draws = [job.noise.samples(job.n_steps, job.dt, job.seed, job.first_run + k)
                 for k in range(n_runs)]  # fmt: skip
        noise = _padded(np.stack(draws), 0, pad)
    data = (
        _padded(start.T, 1, pad), _padded(m0, 1, pad), coef,
        tuple(float(g) for g in ctrl.gains), ref_stages, dist_terms, dist_trig,
        _padded(dist_lanes, 1, pad), noise, job.n_steps, job.dt, job.hold, stage_times,
        job.envelope, job.runaway, job.record_every, _padded(job.delays, 0, pad),
        int(job.delays.max()) + 1,
    )  # fmt: skip
    # The loop writes every sample of every lane, so the outputs need no fill: their pages are
    # first touched by the loop's threads, in parallel.
    rec_x = np.empty((n_pad, n_rec, dynamics.N_STATES))
    rec_u = np.empty((n_pad, n_rec, dynamics.N_COMMANDS))
    rec_w = np.empty((n_pad, n_rec, 4))
    if ctrl.memory_size > 0:
        rec_m = np.empty((n_pad, n_rec, MEMORY_SIZE))
    else:
        # A law without memory leaves its initial memory as it is: the loop skips these samples,
        # and np.zeros maps zero pages that are never touched (a third of the output).
        rec_m = np.zeros((n_pad, n_rec, MEMORY_SIZE))
        if np.any(m0):
            rec_m[:] = _padded(m0, 1, pad).T[:, None, :]
    # The plant's own state where it differs from the measured one (a zero-width page else).
    rec_p = np.empty((n_pad, n_rec, plants.own_state_width(job.plant)))
    out = (
        rec_x, rec_u, rec_w, rec_m, rec_p,
        np.zeros(n_pad, dtype=np.int64),  # status
        np.zeros(n_pad),  # t_end
        np.zeros((n_pad, dynamics.N_STATES)),  # final state
        np.zeros(n_pad, dtype=np.int64),  # event bits
        np.full((n_pad, codes.N_EVENTS), np.nan),  # event times
        np.full((n_pad, codes.N_EVENTS, dynamics.N_STATES), np.nan),  # event states
    )  # fmt: skip
    return _Layout(n_pad, data, out, own_vehicles, dist_lanes.shape[0] > 0)


def _entry(job: _Job, layout: _Layout) -> Callable[..., Any]:
    """The compiled loop for this job (:func:`quadtrack.engine.kernel.loop`), compiled or
    loaded from the cache now, before the threads start."""
    from quadtrack import compile_cache
    from quadtrack.engine import kernel
    from quadtrack.kernels.plants import PLANTS

    ctrl = job.controller
    entry = kernel.loop(
        ctrl.law,
        PLANTS[job.plant, job.variant],
        kernel.INTEGRATORS[job.tableau.name],
        "sampled" if job.hold > 0 else "continuous",
        memory=ctrl.memory_size > 0,
        noisy=job.noise is not None,
        own_vehicles=layout.own_vehicles,
        disturbed=layout.disturbed,
        lanes=job.block,
    )
    if ctrl.compiled:
        compile_cache.ensure(entry, (layout.data, layout.out, 0, 0), ctrl.name)
    return entry  # type: ignore[no-any-return]


def _run(job: _Job, layout: _Layout) -> None:
    """Run the compiled loop over all blocks, in chunks across ``job.threads`` threads."""
    entry = _entry(job, layout)
    n_blocks = layout.n_pad // job.block
    if job.threads <= 1 or n_blocks == 1:
        entry(layout.data, layout.out, 0, n_blocks)
        return
    # Several chunks per thread even out blocks that finish early (diverged runs).
    n_chunks = min(n_blocks, 4 * job.threads)
    edges = np.linspace(0, n_blocks, n_chunks + 1).astype(int)
    with ThreadPoolExecutor(max_workers=job.threads) as pool:
        futures = [
            pool.submit(entry, layout.data, layout.out, int(a), int(b))
            for a, b in itertools.pairwise(edges)
        ]
        for future in futures:
            future.result()


def _wrap(job: _Job, layout: _Layout) -> SimResult:
    """The recorded arrays as a :class:`SimResult`, padding dropped and samples after a run
    ended blanked."""
    n = job.n_runs
    rec_x, rec_u, rec_w, rec_m, rec_p, status, t_end, x_end, events, event_t, event_x = (
        a[:n] for a in layout.out
    )
    t = np.arange(job.n_samples) * (job.record_every * job.dt)
    # Samples after a run ended are the frozen last good state: blank them.
    first_after = np.searchsorted(t, t_end + 0.5 * job.dt, side="right")
    for ended in np.flatnonzero(first_after < job.n_samples):
        for arr in (rec_x, rec_u, rec_w, rec_m, rec_p):
            arr[ended, first_after[ended] :] = np.nan
    ctrl = job.controller
    n_cmd = dynamics.N_COMMANDS if job.variant == "paper-literal" else dynamics.N_INPUTS
    metadata = {
        "controller": ctrl.name,
        "plant": job.plant,
        "variant": job.variant,
        "integrator": job.tableau.name,
        "dt": job.dt,
        "duration": job.duration,
        "control_period": job.control_period,
        "measurement_delay": (
            int(job.delays[0]) if np.all(job.delays == job.delays[0]) else job.delays.tolist()
        ),
        "record_every": job.record_every,
        "seed": job.seed,
        "first_run": job.first_run,
        "compiled": ctrl.compiled,
        "gains": ctrl.gains.tolist(),
        # The vehicle flown, where every run flew the same one (figures read its geometry).
        "params": (
            dataclasses.asdict(job.vehicles[0])
            if all(v == job.vehicles[0] for v in job.vehicles)
            else None
        ),
        **ctrl.description,
    }
    return SimResult(
        t=t,
        state=rec_x,
        inputs=rec_u[..., :n_cmd],
        rotor_speeds=rec_w,
        memory=rec_m,
        plant_state=rec_p if rec_p.shape[-1] else None,
        reference=job.reference.evaluate(t, job.design),
        status=status,
        t_end=t_end,
        final_state=x_end,
        envelope=job.envelope,
        events=events,
        event_time=event_t,
        event_state=event_x,
        runaway=job.runaway,
        metadata=metadata,
    )
