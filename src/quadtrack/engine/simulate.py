"""``simulate``: one run or a batch of runs of a controller on the quadrotor model.

:func:`simulate` checks its arguments into a :class:`~quadtrack.engine.job.Job`
(:func:`~quadtrack.engine.job.check_job`), lays the job out as the arrays the compiled loop
reads and writes (:func:`_prepare`), runs the loop over blocks of runs on threads (:func:`_run`)
and wraps what it recorded into a :class:`SimResult` (:func:`_wrap`). Importing this module
does not import numba: the loop is compiled (or loaded from the on-disk cache) the first time a
job runs.

What the arguments of :func:`simulate` set, at length:

- **Control.** Continuous (``control_period=None``): the law runs at every integrator stage, as
  a Simulink continuous model. Sampled: the law runs every ``control_period`` seconds and its
  command is held in between; ``measurement_delay`` makes it see the measurement taken that
  many control periods earlier.
- **Python controllers.** A vectorised controller (:mod:`quadtrack.controllers.vectorized`)
  is called at its ``sample_rate`` once for every run of the batch, and the runs are
  integrated between samples in compiled code (:mod:`quadtrack.engine.vectorized`).
- **Plants.** ``"euler"`` is the paper's Euler-angle model, in its ``variant``
  (:mod:`quadtrack.dynamics`); ``"rigid-body"`` a rigid body with quaternion attitude, body
  rates and motor lag (``tau_m`` of the vehicle), always coupled (:mod:`quadtrack.plants`).
  Controllers see either through the same 12 measured states.
- **Batches.** One controller flies every run, designed for ``nominal``: by default ``params``,
  or its first entry for a batch of different vehicles (the usual Monte Carlo setting: one
  controller, perturbed vehicles). Per-run disturbances differ only in amplitudes, phases and
  biases (:func:`quadtrack.disturbances.lane_table`). Run ``k`` draws its noise from
  ``(seed, first_run + k)``: its campaign index, so that a run's noise never depends on how a
  campaign is split into batches (Monte Carlo chunks).
- **Blocks.** The loop runs ``block`` vehicles at a time (1 for a single run, ``codes.BLOCK``
  = 16 for a batch, by default). Vector and scalar code round differently in the last bits;
  ``block=16`` makes a lone run bit-identical to the same run inside any batch (how
  ``quadtrack run --mc-run`` replays a Monte Carlo case).
- **Ends.** A run ends as left-envelope when ``|phi|`` or ``|theta|`` reaches
  ``envelope_deg``, and as unstable when any plant state passes ``runaway`` in magnitude (in
  its SI unit): an unstable loop is reported when it runs away, not when it overflows.
- **Ground.** None by default (the paper's model has none). With a :class:`Ground`, a run that
  goes below it faster than its ``safe_speed`` ends as crashed, and one that touches it at a
  safe speed rests on it (:mod:`quadtrack.ground`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import itertools
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from quadtrack import codes, dynamics, layout, plants
from quadtrack.controllers.base import Controller
from quadtrack.controllers.vectorized import VectorizedController, is_vectorized
from quadtrack.disturbances import Disturbance, MeasurementNoise, lane_table
from quadtrack.engine import contract, vectorized
from quadtrack.engine.job import Job, check_job, one_vehicle
from quadtrack.engine.result import SimResult
from quadtrack.ground import Ground, limits
from quadtrack.layout import MEMORY_SIZE
from quadtrack.params import QuadrotorParams
from quadtrack.references import Reference, Trajectory
from quadtrack.wind import Wind, any_wind, lane_rows, turbulence_table


def simulate(
    controller: Controller | VectorizedController | Callable[..., Any],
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
    wind: Wind | Sequence[Wind] | None = None,
    noise: MeasurementNoise | None = None,
    seed: int = 0,
    first_run: int = 0,
    record_every: int = 1,
    envelope_deg: float = 90.0,
    runaway: float = 1e4,
    ground: Ground | None = None,
    gains: object = None,
    threads: int | None = None,
    nominal: QuadrotorParams | None = None,
    block: int | None = None,
) -> SimResult:
    """Simulate a controller on the quadrotor model with a fixed-step Runge-Kutta scheme.

    Parameters
    ----------
    controller : controller object or callable
        A controller (with ``bind``), a control law (:mod:`quadtrack.controllers.base`), or a
        vectorised Python controller for the batch (:mod:`quadtrack.controllers.vectorized`).
    params : QuadrotorParams or sequence of them, optional
        The vehicle, or one per run. Default: ``QuadrotorParams.preset("paper")``.
    initial_state : array_like, shape (12,) or (n_runs, 12), optional
        Initial state in eq. (5) order [rad, rad/s, m, m/s]. Default: at rest at the origin.
    reference : Reference or Trajectory, optional
        Segments per channel of (phi, theta, psi, z, x, y), or a path. Default: all zero.
    duration, dt : float
        Simulated time, a whole multiple of ``dt``, and the integration step [s].
    n_runs : int, optional
        ``None`` infers it from ``initial_state``, ``params``, ``disturbance`` or ``wind`` and
        returns a single-run result for one run; an explicit ``n_runs`` always returns a batch.
    plant : {"euler", "rigid-body"}
    variant : {"coupled", "paper-literal"}
    integrator : {"rk4", "rk2", "euler"}
    control_period : float, optional
        ``None``: continuous control; else the law's period [s], a whole multiple of ``dt``.
    measurement_delay : int or sequence of int
        The measurement's delay [control periods] (sampled control only), or one per run.
    disturbance, wind : Disturbance, Wind, or sequences of them (one per run), optional
        Additive accelerations; the air's velocity the drag acts on. Default: none, still air.
    noise, ground : MeasurementNoise, Ground, optional
        Noise on the measured state; the ground to rest on or crash into. Default: none.
    seed, first_run, record_every : int
        Run ``k`` draws its noise and turbulence from ``(seed, first_run + k)``; one sample is
        recorded every ``record_every`` steps.
    envelope_deg, runaway : float
        Where a run ends: ``|phi|`` or ``|theta|`` [deg], in (0, 90]; any plant state [SI].
    gains : array_like, optional
        Gain vector passed to a bare control function.
    threads : int, optional
        Threads for a batch; default ``numba.get_num_threads()`` (``NUMBA_NUM_THREADS``).
    nominal : QuadrotorParams, optional
        The vehicle the controller and a path's nominal attitude are designed for.
    block : {None, 1, 16}
        Vehicles per compiled block. The module's notes say more on each argument.

    Returns
    -------
    SimResult
    """
    if is_vectorized(controller):  # locals() holds the arguments only, so far
        return _vectorized(controller, locals())  # type: ignore[arg-type]
    job = check_job(**locals())
    result = _wrap(job, _run(job, _prepare(job)))
    return result if job.batch else result.run(0)


def _vectorized(controller: VectorizedController, arguments: dict[str, Any]) -> SimResult:
    """:func:`simulate` with a vectorised Python controller (:mod:`.vectorized`)."""
    job, out, seconds = vectorized.run(controller, arguments)
    result = _wrap(job, _Layout(job.n_runs, (), out, False, False, False))
    result.metadata.update(vectorized.metadata(controller, seconds))
    return result if job.batch else result.run(0)


@dataclass
class _Layout:
    """A job as the compiled loop sees it: runs padded to whole blocks (the last run repeated;
    the padding is dropped in :func:`_wrap`), inputs and the output arrays it fills."""

    n_pad: int
    data: tuple[Any, ...]
    out: tuple[np.ndarray, ...]
    own_vehicles: bool
    disturbed: bool
    windy: bool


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


def _prepare(job: Job) -> _Layout:
    """Lay ``job`` out as the arrays of the compiled loop (:mod:`quadtrack.engine.kernel`)."""
    n_runs, n_rec, ctrl = job.n_runs, job.n_samples, job.controller
    n_pad = -(-n_runs // job.block) * job.block
    pad = n_pad - n_runs
    own_vehicles = not one_vehicle(job.vehicles)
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
        runs = range(job.first_run, job.first_run + n_runs)
        noise = _padded(job.noise.batch(job.n_steps, job.dt, job.seed, runs), 0, pad)
    windy = any_wind(job.winds)
    wind_rows, n_gusts = lane_rows(job.winds)
    turbulence, period = turbulence_table(job.winds, job.duration, job.seed, job.first_run)
    data = (
        _padded(start.T, 1, pad), _padded(m0, 1, pad), coef,
        tuple(float(g) for g in ctrl.gains), ref_stages, dist_terms, dist_trig,
        _padded(dist_lanes, 1, pad), noise, job.n_steps, job.dt, job.hold, stage_times,
        job.envelope, job.runaway, limits(job.ground), job.record_every,
        _padded(job.delays, 0, pad), int(job.delays.max()) + 1, _padded(wind_rows, 1, pad), n_gusts,
        np.ascontiguousarray(_padded(turbulence, 0, pad).transpose(1, 2, 0)), 1.0 / period,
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
    rec_a = np.empty((n_pad, n_rec, 3 if windy else 0))  # the wind, where there is one
    out = (
        rec_x, rec_u, rec_w, rec_m, rec_p, rec_a,
        np.zeros(n_pad, dtype=np.int64),  # status
        np.zeros(n_pad),  # t_end
        np.zeros((n_pad, dynamics.N_STATES)),  # final state
        np.zeros(n_pad, dtype=np.int64),  # event bits
        np.full((n_pad, codes.N_EVENTS), np.nan),  # event times
        np.full((n_pad, codes.N_EVENTS, dynamics.N_STATES), np.nan),  # event states
    )  # fmt: skip
    return _Layout(n_pad, data, out, own_vehicles, dist_lanes.shape[0] > 0, windy)


def _entry(job: Job, layout: _Layout) -> Callable[..., Any]:
    """The compiled loop for this job (:func:`quadtrack.engine.kernel.loop`), compiled or
    loaded from the cache now, before the threads start."""
    from quadtrack import compile_cache
    from quadtrack.engine import kernel
    from quadtrack.kernels.plants import PLANTS

    ctrl = job.controller
    user = contract.is_user_law(ctrl.law)
    if user:  # a clear refusal of a law that breaks the contract, before numba's
        contract.check_law(ctrl.law, job.initial_state[0], layout.data)
    entry = kernel.loop(
        ctrl.law,
        PLANTS[job.plant, job.variant],
        kernel.INTEGRATORS[job.tableau.name],
        "sampled" if job.hold > 0 else "continuous",
        memory=ctrl.memory_size > 0,
        noisy=job.noise is not None,
        own_vehicles=layout.own_vehicles,
        disturbed=layout.disturbed,
        windy=layout.windy,
        lanes=job.block,
    )
    if ctrl.compiled:
        with contract.compiling(ctrl.law) if user else contextlib.nullcontext():
            compile_cache.ensure(entry, (layout.data, layout.out, 0, 0), _kernel_words(job, layout))
    return entry  # type: ignore[no-any-return]


def _kernel_words(job: Job, layout: _Layout) -> str:
    """The loop ``job`` compiles, for its compile message: the law and what makes this loop one
    of its own (``"smc-bs kernel (rigid-body, sampled)"``), so that loops compiled side by side
    are told apart."""
    features = [
        job.plant if job.plant != "euler" else "",
        job.variant if job.variant != "coupled" else "",
        "sampled" if job.hold > 0 else "",
        "noise" if job.noise is not None else "",
        "disturbances" if layout.disturbed else "",
        "wind" if layout.windy else "",
        "vehicles of their own" if layout.own_vehicles else "",
    ]
    named = ", ".join(f for f in features if f)
    return f"{job.controller.name} kernel" + (f" ({named})" if named else "")


def _run(job: Job, layout: _Layout) -> _Layout:
    """Run the compiled loop over all blocks, in chunks across ``job.threads`` threads, and
    return ``layout``, its outputs filled."""
    entry = _entry(job, layout)
    n_blocks = layout.n_pad // job.block
    if job.threads <= 1 or n_blocks == 1:
        # A plain-Python law runs here, on NumPy scalars: where it returns NaN, that is the
        # run's status (CONTROLLER_NAN), not a warning per step, as in compiled code.
        with np.errstate(all="ignore"):
            entry(layout.data, layout.out, 0, n_blocks)
        return layout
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
    return layout


def _wrap(job: Job, layout: _Layout) -> SimResult:
    """The recorded arrays as a :class:`SimResult`, padding dropped and samples after a run
    ended blanked."""
    n = job.n_runs
    rec_x, rec_u, rec_w, rec_m, rec_p, rec_a, status, t_end, x_end, events, event_t, event_x = (
        a[:n] for a in layout.out
    )
    t = np.arange(job.n_samples) * (job.record_every * job.dt)
    # Samples after a run ended are the frozen last good state: blank them.
    first_after = np.searchsorted(t, t_end + 0.5 * job.dt, side="right")
    for ended in np.flatnonzero(first_after < job.n_samples):
        for arr in (rec_x, rec_u, rec_w, rec_m, rec_p, rec_a):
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
        "ground": None if job.ground is None else job.ground.as_dict(),
        "seed": job.seed,
        "first_run": job.first_run,
        "compiled": ctrl.compiled,
        "gains": ctrl.gains.tolist(),
        # The vehicle flown, where every run flew the same one (figures read its geometry).
        "params": (dataclasses.asdict(job.vehicles[0]) if one_vehicle(job.vehicles) else None),
        **ctrl.description,
    }
    return SimResult(
        t=t,
        state=rec_x,
        inputs=rec_u[..., :n_cmd],
        rotor_speeds=rec_w,
        memory=rec_m,
        plant_state=rec_p if rec_p.shape[-1] else None,
        wind=rec_a if rec_a.shape[-1] else None,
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
