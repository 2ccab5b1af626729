"""A plain-Python vectorised controller flown by ``simulate``, the runs integrated in between.

:func:`run` calls the controller (:mod:`quadtrack.controllers.vectorized`) once per sample for
every run at once, and advances the batch to the next sample, or the next recorded step, in one
compiled call (:class:`~quadtrack.engine.stepper.Stepper`, the passes of ``simulate``'s sampled
mode). It records what ``simulate``'s loop records, so the result is a :class:`SimResult` like
any other; what needs the compiled loop (measurement noise and delay, disturbances, the
paper-literal variant's thrust-direction commands) is refused.
"""

from __future__ import annotations

import math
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
    """What a vectorised controller cannot have: it gets the measured state as it is."""
    for name, unset in (("noise", None), ("disturbance", None), ("wind", None), ("gains", None)):
        if kw[name] is not unset:
            raise ConfigurationError(
                f"{name}= is not available with a vectorised Python controller"
            )
    if np.any(np.asarray(kw["measurement_delay"]) != 0):
        raise ConfigurationError(
            "measurement_delay= is not available with a vectorised Python controller"
        )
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


def run(controller: VectorizedController, arguments: dict[str, Any]) -> tuple[Job, tuple[Any, ...]]:
    """Fly ``controller`` on the job ``simulate``'s ``arguments`` describe.

    Returns
    -------
    Job
        The checked job (its ``control_period`` the controller's sample period).
    tuple of ndarray
        What ``simulate``'s loop fills (:func:`quadtrack.engine.simulate._prepare`'s ``out``).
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
        runaway=job.runaway, ground=job.ground, threads=threads,
    )  # fmt: skip
    try:
        out = _fly(controller, job, stepper)
    finally:
        stepper.close()
    return job, out


def _fly(controller: VectorizedController, job: Job, stepper: Stepper) -> tuple[Any, ...]:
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
    controller.start(job.design, n)
    # One compiled call from each sample or recorded step to the next.
    marks = sorted({*samples, *range(0, last + 1, every)})
    u = stepper.hover_command()
    for step, following in zip(marks, [*marks[1:], last], strict=True):
        x = stepper.state
        if step in sample_of:
            u = _commands(controller, step * job.dt, x, refs[sample_of[step]])
        rec = step // every if step % every == 0 else -1
        if rec >= 0:
            rec_x[rec] = x
            if rec_p.shape[2]:
                rec_p[rec] = stepper.plant_state
        stepper.step(u, following - step)  # 0 at the last step: the command applied only
        if rec >= 0:  # what the rotors realised of the command over this step
            rec_u[rec, :, :4] = stepper.applied
            rec_w[rec] = stepper.rotor_speeds
    status = stepper.status
    ended = status != codes.RUNNING
    status[~ended] = codes.COMPLETED
    t_end = np.where(ended, stepper.time, job.n_steps * job.dt)
    run_first = (a.transpose(1, 0, 2) for a in (rec_x, rec_u, rec_w, rec_p))
    rec_x, rec_u, rec_w, rec_p = run_first
    return (
        rec_x, rec_u, rec_w, np.zeros((n, n_rec, 12)), rec_p, np.zeros((n, n_rec, 0)), status,
        t_end, stepper.state, stepper.events, stepper.event_time, stepper.event_state,
    )  # fmt: skip


def metadata(controller: VectorizedController) -> dict[str, Any]:
    """What a result records of a vectorised controller."""
    return {"controller": controller.name, "compiled": False,
            "sample_rate": float(controller.sample_rate)}  # fmt: skip
