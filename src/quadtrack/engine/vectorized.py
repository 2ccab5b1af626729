"""A plain-Python vectorised controller flown by ``simulate``, the runs integrated in between.

:func:`run` calls the controller (:mod:`quadtrack.controllers.vectorized`) once per sample for
every run at once, and advances the batch to the next sample, or the next recorded step, in one
compiled call (:class:`~quadtrack.engine.stepper.Stepper`, the passes of ``simulate``'s sampled
mode). It records what ``simulate``'s loop records, so the result is a :class:`SimResult` like
any other. The controller measures what a compiled law would (the run's noise and measurement
delay), and the runs fly in their wind and disturbances as a compiled law's do; the
paper-literal variant's thrust-direction commands, which a vectorised controller does not
return, are refused.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from quadtrack import codes, plants
from quadtrack.controllers.vectorized import VectorizedController
from quadtrack.engine.job import Job, check_job
from quadtrack.engine.stepper import Stepper
from quadtrack.errors import ConfigurationError, ParameterError


def _period(controller: VectorizedController, control_period: object) -> float:
    """The controller's sample period [s], which ``control_period`` may repeat."""
    rate = getattr(controller, "sample_rate", None)
    if isinstance(rate, bool) or not isinstance(rate, int | float) or not rate > 0.0:
        raise ParameterError(
            f"controller {controller.name!r}: sample_rate must be a number > 0 [Hz], got {rate!r}"
        )
    period = 1.0 / float(rate)
    if control_period is not None and not math.isclose(float(control_period), period):  # type: ignore[arg-type]
        raise ConfigurationError(
            f"control_period={control_period} s contradicts the controller's sample_rate "
            f"{rate} Hz; leave control_period out"
        )
    return period


def _refuse_unsupported(kw: dict[str, Any]) -> None:
    """What a vectorised controller cannot have: gains to bind, thrust-direction commands."""
    if kw["gains"] is not None:
        raise ConfigurationError("gains= is not available with a vectorised Python controller")
    if kw["variant"] != "coupled":
        raise ConfigurationError(
            f"variant {kw['variant']!r} needs a compiled law (its thrust direction commands); "
            "a vectorised Python controller flies variant 'coupled'"
        )


def _commands(controller: VectorizedController, t: float, x: np.ndarray, ref: np.ndarray) -> Any:
    u = np.asarray(controller(t, x, ref), dtype=float)
    if u.shape != (x.shape[0], 4):
        raise ConfigurationError(
            f"controller {controller.name!r} returned commands of shape {u.shape} at t = {t:g} "
            f"s; expected ({x.shape[0]}, 4) (U1..U4 per run)"
        )
    return u


def run(
    controller: VectorizedController, arguments: dict[str, Any]
) -> tuple[Job, tuple[Any, ...], np.ndarray]:
    """Fly ``controller`` on the job ``simulate``'s ``arguments`` describe.

    Returns
    -------
    Job
        The checked job (its ``control_period`` the controller's sample period).
    tuple of ndarray
        What ``simulate``'s loop fills (:func:`quadtrack.engine.simulate._prepare`'s ``out``).
    ndarray
        The wall time of each call of the controller [s], for the whole batch.
    """
    kw = {k: v for k, v in arguments.items() if k != "controller"}
    kw["control_period"] = _period(controller, kw["control_period"])
    _refuse_unsupported(kw)
    job = check_job(controller, **kw)
    from quadtrack.kernels import default_threads

    threads = default_threads() if kw["threads"] is None else int(kw["threads"])
    stepper = Stepper(
        job.n_runs, params=job.vehicles, plant=job.plant, integrator=job.tableau.name,
        dt=job.dt, initial_state=job.initial_state, envelope_deg=kw["envelope_deg"],
        runaway=job.runaway, ground=job.ground, wind=job.winds,
        disturbance=job.disturbances, seed=job.seed,
        first_run=job.first_run, horizon=job.duration, threads=threads,
    )  # fmt: skip
    seconds: list[float] = []
    try:
        out = _fly(controller, job, stepper, seconds)
    finally:
        stepper.close()
    return job, out, np.array(seconds)


def _fly(
    controller: VectorizedController, job: Job, stepper: Stepper, seconds: list[float]
) -> tuple[Any, ...]:
    """Sample, hold, integrate and record to the end of the run."""
    n, n_rec, hold, every, last = job.n_runs, job.n_samples, job.hold, job.record_every, job.n_steps
    # The controller runs at every sample and, as in simulate's loop, at the last step.
    samples = sorted({*range(0, last + 1, hold), last})
    refs = job.reference.evaluate(np.array(samples) * job.dt, job.design).reshape(-1, 18)
    sample_of = {step: k for k, step in enumerate(samples)}
    # Recorded time-first, so that each sample is one contiguous write (a run-first page
    # per run and sample cost a third of the run), and handed over run-first as views.
    rec_x = np.empty((n_rec, n, 12))
    rec_u = np.zeros((n_rec, n, 6))
    rec_w = np.empty((n_rec, n, 4))
    rec_p = np.empty((n_rec, n, plants.own_state_width(job.plant)))
    rec_a = np.empty((n_rec, n, 3 if stepper.windy else 0))  # the wind, where there is one
    sensor = _Sensor(job, samples)
    controller.start(job.design, n)
    # One compiled call from each sample or recorded step to the next.
    marks = sorted({*samples, *range(0, last + 1, every)})
    u = stepper.hover_command()
    for step, following in zip(marks, [*marks[1:], last], strict=True):
        x = stepper.state
        if step in sample_of:
            measured = sensor.measure(step, sample_of[step], x)
            started = time.perf_counter()
            u = _commands(controller, step * job.dt, measured, refs[sample_of[step]])
            seconds.append(time.perf_counter() - started)
        rec = step // every if step % every == 0 else -1
        if rec >= 0:
            rec_x[rec] = x
            if rec_p.shape[2]:
                rec_p[rec] = stepper.plant_state
            if rec_a.shape[2]:
                rec_a[rec] = stepper.wind
        stepper.step(u, following - step)  # 0 at the last step: the command applied only
        if rec >= 0:  # what the rotors realised of the command over this step
            realised = stepper._inputs_view()  # a view: copied here, before the next step
            rec_u[rec, :, :4] = realised[:, :4]
            rec_w[rec] = realised[:, 4:]
    status = stepper.status
    ended = status != codes.RUNNING
    status[~ended] = codes.COMPLETED
    t_end = np.where(ended, stepper.time, job.n_steps * job.dt)
    run_first = (a.transpose(1, 0, 2) for a in (rec_x, rec_u, rec_w, rec_p, rec_a))
    rec_x, rec_u, rec_w, rec_p, rec_a = run_first
    return (
        rec_x, rec_u, rec_w, np.zeros((n, n_rec, 12)), rec_p, rec_a, status,
        t_end, stepper.state, stepper.events, stepper.event_time, stepper.event_state,
    )  # fmt: skip


# Controller events a result keeps in full; beyond, it keeps their count.
MAX_CONTROLLER_EVENTS = 100


class _Sensor:
    """What the controller measures at a sample, as the compiled loop's sampled command pass
    measures it (:func:`quadtrack.engine.steps.sampled_command`): the state plus the run's
    noise at that step, through a ring of the last ``max delay + 1`` samples from which run
    ``k`` reads the one ``delays[k]`` samples older (before one exists, the first)."""

    def __init__(self, job: Job, samples: list[int]) -> None:
        self.hold, self.delays = job.hold, job.delays
        self.noise = None
        if job.noise is not None:  # each run's stream, (seed, first_run + k), at its samples
            at = np.minimum(samples, job.n_steps - 1)
            runs = range(job.first_run, job.first_run + job.n_runs)
            drawn = job.noise.batch(job.n_steps, job.dt, job.seed, runs)
            self.noise = np.ascontiguousarray(drawn[:, at].transpose(1, 0, 2))
        self.ring = np.empty((int(job.delays.max()) + 1, job.n_runs, 12))
        self.runs = np.arange(job.n_runs)

    def measure(self, step: int, sample: int, x: np.ndarray) -> np.ndarray:
        """The measured states ``(n_runs, 12)`` at integration step ``step``, the controller's
        ``sample``-th call, the true states being ``x``."""
        measured = x if self.noise is None else x + self.noise[sample]
        if self.ring.shape[0] == 1:
            return measured
        index = step // self.hold
        if index == 0:
            self.ring[:] = measured
        else:
            self.ring[index % self.ring.shape[0]] = measured
        delayed: np.ndarray = self.ring[(index - self.delays) % self.ring.shape[0], self.runs]
        return delayed


def metadata(controller: VectorizedController, seconds: np.ndarray) -> dict[str, Any]:
    """What a result records of a vectorised controller: its name and rate, its compute time
    (:func:`compute_time`) and, for one that keeps ``events`` (dataclasses, as an MPC's
    fallbacks), the first :data:`MAX_CONTROLLER_EVENTS` of them and their count."""
    found = {"controller": controller.name, "compiled": False,
             "sample_rate": float(controller.sample_rate),
             "compute": compute_time(seconds, 1.0 / float(controller.sample_rate))}  # fmt: skip
    events = getattr(controller, "events", None)
    if isinstance(events, list):
        kept = [dataclasses.asdict(e) for e in events[:MAX_CONTROLLER_EVENTS]
                if dataclasses.is_dataclass(e) and not isinstance(e, type)]  # fmt: skip
        found["controller_events"] = {"count": len(events), "first": kept}
    return found


def compute_time(seconds: np.ndarray, period: float) -> dict[str, Any]:
    """The wall time of a controller's calls against its sample period.

    Parameters
    ----------
    seconds : ndarray
        Each call's wall time [s], for every run of the batch at once.
    period : float
        The sample period [s]: a call that takes longer could not run in real time.

    Returns
    -------
    dict
        ``calls``; ``total_s``, ``median_s``, ``p99_s``, ``max_s`` [s]; ``period_s``;
        ``real_time``: whether every call took at most the period.
    """
    return {
        "calls": int(seconds.size),
        "total_s": float(seconds.sum()),
        "median_s": float(np.median(seconds)),
        "p99_s": float(np.percentile(seconds, 99, method="inverted_cdf")),  # an observed call
        "max_s": float(seconds.max()),
        "period_s": period,
        "real_time": bool(seconds.max() <= period),
    }
