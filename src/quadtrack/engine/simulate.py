"""``simulate``: one run or a batch of runs of a controller on the quadrotor model."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numba
import numpy as np

from quadtrack import dynamics
from quadtrack._validate import positive, whole_multiple
from quadtrack.controllers.base import MEMORY_SIZE, BoundController, Controller, FunctionController
from quadtrack.disturbances import Disturbance, MeasurementNoise, lane_table
from quadtrack.engine import kernel
from quadtrack.engine.result import SimResult
from quadtrack.engine.tableau import scheme
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.params import QuadrotorParams
from quadtrack.references import Reference

# Refuse jobs whose recorded output would not fit comfortably in memory.
MAX_OUTPUT_BYTES = 8 * 2**30


def _run_blocks(
    run: Callable[..., Any], args: tuple[Any, ...], n_blocks: int, threads: int
) -> None:
    """Run the kernel over all blocks, split into chunks across ``threads`` threads."""
    if threads <= 1 or n_blocks == 1:
        run(*args, 0, n_blocks)
        return
    # Several chunks per thread even out blocks that finish early (diverged runs).
    n_chunks = min(n_blocks, 4 * threads)
    edges = np.linspace(0, n_blocks, n_chunks + 1).astype(int)
    with ThreadPoolExecutor(max_workers=threads) as pool:
        futures = [pool.submit(run, *args, int(a), int(b)) for a, b in itertools.pairwise(edges)]
        for future in futures:
            future.result()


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


def simulate(
    controller: Controller | Callable[..., Any],
    *,
    params: QuadrotorParams | Sequence[QuadrotorParams] | None = None,
    initial_state: object = None,
    reference: Reference | None = None,
    duration: float = 10.0,
    dt: float = 1e-3,
    n_runs: int | None = None,
    variant: str = "coupled",
    integrator: str = "rk4",
    control_period: float | None = None,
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
    reference : Reference, optional
        Reference for (phi, theta, psi, z, x, y). Default: all zero.
    duration : float
        Simulated time [s]; a whole multiple of ``dt``.
    dt : float
        Integration step [s].
    n_runs : int, optional
        Number of runs. ``None`` infers it from ``initial_state`` or ``params`` and returns a
        single-run result when there is one; an explicit ``n_runs`` always returns a batch.
    variant : {"coupled", "paper-literal"}
        Model variant (``quadtrack.dynamics``).
    integrator : {"rk4", "rk2", "euler"}
        Butcher tableau.
    control_period : float, optional
        ``None``: continuous control (the law runs at every integrator stage, as a Simulink
        continuous model). Otherwise the law runs every ``control_period`` seconds (a whole
        multiple of ``dt``) and its command is held in between.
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
        (``kernel.BLOCK``) for a batch. Vector and scalar code round differently in the last
        bits; ``block=16`` makes a lone run bit-identical to the same run inside any batch
        (how ``quadtrack run --mc-run`` replays a Monte Carlo case).

    Returns
    -------
    SimResult
    """
    dt = positive("simulate", "dt", dt)
    duration = positive("simulate", "duration", duration)
    n_steps = _whole_multiple("duration", duration, dt)
    hold = 0 if control_period is None else _whole_multiple("control_period", control_period, dt)
    if isinstance(record_every, bool) or not isinstance(record_every, int) or record_every < 1:
        raise ParameterError(f"record_every must be an integer >= 1, got {record_every!r}")
    envelope_deg = positive("simulate", "envelope_deg", envelope_deg)
    if envelope_deg > 90.0:
        raise ParameterError(f"envelope_deg must be <= 90, got {envelope_deg:g}")
    bound = math.radians(envelope_deg)
    runaway = positive("simulate", "runaway", runaway)
    dynamics.check_variant(variant)
    tableau = scheme(integrator)
    threads = numba.get_num_threads() if threads is None else threads
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ParameterError(f"threads must be an integer >= 1, got {threads!r}")

    x0 = np.zeros(dynamics.N_STATES) if initial_state is None else np.asarray(initial_state, float)
    if x0.shape[-1:] != (dynamics.N_STATES,) or x0.ndim > 2:
        raise ConfigurationError(
            f"initial_state must have shape (12,) or (n_runs, 12), got shape {x0.shape}"
        )
    if not np.all(np.isfinite(x0)):
        raise ParameterError("initial_state must be finite")
    many_params = isinstance(params, Sequence) and not isinstance(params, QuadrotorParams)
    many_disturbances = isinstance(disturbance, Sequence)
    batch = n_runs is not None or x0.ndim == 2 or many_params or many_disturbances
    if n_runs is None:
        if x0.ndim == 2:
            n_runs = x0.shape[0]
        elif many_params:
            n_runs = len(params)  # type: ignore[arg-type]
        elif many_disturbances:
            n_runs = len(disturbance)  # type: ignore[arg-type]
        else:
            n_runs = 1
    if isinstance(n_runs, bool) or not isinstance(n_runs, int) or n_runs < 1:
        raise ParameterError(f"n_runs must be an integer >= 1, got {n_runs!r}")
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

    law_source: Controller | Callable[..., Any] = controller
    if gains is not None:
        if hasattr(controller, "bind") or not callable(controller):
            raise ConfigurationError("gains= is only for a bare control function")
        law_source = FunctionController(controller, tuple(np.asarray(gains, float).ravel()))
    if nominal is not None and not isinstance(nominal, QuadrotorParams):
        raise ConfigurationError(f"nominal must be a QuadrotorParams, got {type(nominal).__name__}")
    design = vehicles[0] if nominal is None else nominal
    bound_ctrl: BoundController = _controller(law_source).bind(design, variant)

    n_rec = n_steps // record_every + 1
    n_cmd = dynamics.N_COMMANDS if variant == "paper-literal" else dynamics.N_INPUTS
    out_bytes = n_runs * n_rec * (12 + 6 + 4 + MEMORY_SIZE) * 8
    noise_bytes = n_runs * n_steps * 12 * 8 if noise is not None else 0
    if out_bytes + noise_bytes > MAX_OUTPUT_BYTES:
        raise ParameterError(
            f"this job would record {(out_bytes + noise_bytes) / 2**30:.1f} GiB "
            f"({n_runs} runs x {n_rec} samples); raise record_every or split the batch "
            f"(limit {MAX_OUTPUT_BYTES / 2**30:.0f} GiB)"
        )

    coef = np.ascontiguousarray(
        np.stack([dynamics.coefficients(p, variant) for p in vehicles], axis=1)
    )
    m0 = np.ascontiguousarray(
        np.stack([np.asarray(bound_ctrl.initial_memory(x0[k]), float) for k in range(n_runs)], 1)
    )
    ref_table, ref_counts = (reference or Reference()).table()
    disturbances = _per_run("disturbance", disturbance or Disturbance(), n_runs)
    for k, d in enumerate(disturbances):
        if not isinstance(d, Disturbance):
            raise ConfigurationError(
                f"disturbance[{k}] must be a Disturbance, got {type(d).__name__}"
            )
    dist_terms, dist_lanes = lane_table(disturbances)
    if isinstance(first_run, bool) or not isinstance(first_run, int) or first_run < 0:
        raise ParameterError(f"first_run must be an integer >= 0, got {first_run!r}")
    if noise is None:
        noise_arr = np.zeros((0, 1, dynamics.N_STATES))
    else:
        noise_arr = np.stack(
            [noise.samples(n_steps, dt, seed, first_run + k) for k in range(n_runs)]
        )

    if block not in (None, 1, kernel.BLOCK):
        raise ParameterError(f"block must be None, 1 or {kernel.BLOCK}, got {block!r}")
    if block is None:
        block = 1 if n_runs == 1 else kernel.BLOCK
    if bound_ctrl.compiled:
        run = kernel.single_kernel if block == 1 else kernel.batch_kernel
    else:
        run, block = kernel.single_kernel.py_func, 1  # type: ignore[attr-defined]  # uncompiled
    # Pad to whole blocks by repeating the last run; the padding is dropped afterwards.
    n_pad = -(-n_runs // block) * block
    pad = n_pad - n_runs

    def padded(array: np.ndarray, axis: int) -> np.ndarray:
        if pad == 0:
            return np.ascontiguousarray(array)
        last = np.take(array, [-1], axis=axis)
        return np.ascontiguousarray(np.concatenate([array, np.repeat(last, pad, axis)], axis))

    # The kernel writes every sample of every lane, so the outputs need no fill: their pages
    # are first touched by the kernel's threads, in parallel.
    rec_x = np.empty((n_pad, n_rec, dynamics.N_STATES))
    rec_u = np.empty((n_pad, n_rec, dynamics.N_COMMANDS))
    rec_w = np.empty((n_pad, n_rec, 4))
    if bound_ctrl.memory_size > 0:
        rec_m = np.empty((n_pad, n_rec, MEMORY_SIZE))
    else:
        # A law without memory leaves its initial memory as it is: the kernel skips these
        # samples, and np.zeros maps zero pages that are never touched (a third of the output).
        rec_m = np.zeros((n_pad, n_rec, MEMORY_SIZE))
        if np.any(m0):
            rec_m[:] = padded(m0, 1).T[:, None, :]
    status = np.zeros(n_pad, dtype=np.int64)
    t_end = np.zeros(n_pad)
    x_end = np.zeros((n_pad, dynamics.N_STATES))
    events = np.zeros(n_pad, dtype=np.int64)
    event_t = np.full((n_pad, kernel.N_EVENTS), np.nan)
    event_x = np.full((n_pad, kernel.N_EVENTS, dynamics.N_STATES), np.nan)
    args = (
        bound_ctrl.law, padded(x0.T, 1), padded(m0, 1), padded(coef, 1),
        tuple(float(g) for g in bound_ctrl.gains), ref_table, ref_counts,
        dist_terms, padded(dist_lanes, 1), noise_arr if noise is None else padded(noise_arr, 0),
        n_steps, dt, hold, tableau.a, tableau.b, tableau.c, bound, runaway, record_every,
        rec_x, rec_u, rec_w, rec_m, status, t_end, x_end, events, event_t, event_x,
        bound_ctrl.memory_size,
    )  # fmt: skip
    _run_blocks(run, args, n_pad // block, threads if bound_ctrl.compiled else 1)
    rec_x, rec_u, rec_w, rec_m = rec_x[:n_runs], rec_u[:n_runs], rec_w[:n_runs], rec_m[:n_runs]
    status, t_end, x_end = status[:n_runs], t_end[:n_runs], x_end[:n_runs]
    events, event_t, event_x = events[:n_runs], event_t[:n_runs], event_x[:n_runs]

    t = np.arange(n_rec) * (record_every * dt)
    # Samples after a run ended are the frozen last good state: blank them.
    first_after = np.searchsorted(t, t_end + 0.5 * dt, side="right")
    for ended in np.flatnonzero(first_after < n_rec):
        for arr in (rec_x, rec_u, rec_w, rec_m):
            arr[ended, first_after[ended] :] = np.nan
    metadata = {
        "controller": bound_ctrl.name,
        "variant": variant,
        "integrator": tableau.name,
        "dt": dt,
        "duration": duration,
        "control_period": control_period,
        "record_every": record_every,
        "seed": seed,
        "first_run": first_run,
        "compiled": bound_ctrl.compiled,
        "gains": bound_ctrl.gains.tolist(),
        **bound_ctrl.description,
    }
    result = SimResult(
        t=t,
        state=rec_x,
        inputs=rec_u[..., :n_cmd],
        rotor_speeds=rec_w,
        memory=rec_m,
        reference=(reference or Reference()).evaluate(t),
        status=status,
        t_end=t_end,
        final_state=x_end,
        envelope=bound,
        events=events,
        event_time=event_t,
        event_state=event_x,
        runaway=runaway,
        metadata=metadata,
    )
    return result if batch else result.run(0)
