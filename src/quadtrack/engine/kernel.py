"""The compiled simulation loop, shared by single runs and batches.

Runs (vehicles) are processed in blocks of ``B`` lanes held in structure-of-arrays layout in one
work buffer (row ``r`` of lane ``j`` at ``w[r * B + j]``). ``B`` is a compile-time constant (one
entry point per block size: :func:`run_single` with 1 lane, :func:`run_batch` with
:data:`~quadtrack.codes.BLOCK`), so LLVM vectorises every loop over lanes; the model and
the laws are free of libm calls (:mod:`quadtrack.kernels.trig`) and their few branches (the
vehicle's rotor-limit flag, a law's switches) are if-converted to selects, so those loops run
four vehicles per AVX2 instruction.

Each lane's whole Runge-Kutta step is one call of an integrator (:func:`rk4`, :func:`rk2`,
:func:`euler`) whose stage values are tuples, so they live in registers: per lane and step the
loop loads the state, the vehicle and the held inputs once and stores the new state once.

What a loop is compiled for is fixed by its function arguments, since numba specialises a
function for every function it receives: the law, the plant (a tuple of functions: the Euler
model in its variants or the rigid body, rotor limits or not;
:data:`quadtrack.kernels.plants.PLANTS`), the integrator, and four switches, each :func:`on` or
:func:`off`: whether the law's memory is integrated, whether the law sees measurement noise,
whether every run has its own vehicle (else one vehicle's coefficients are loop constants), and
whether there are disturbances.
Every piece is a module-level function compiled with ``cache=True``, so each compiled loop is
written to numba's on-disk cache and reused by the next process.

Per integration step ``n`` (time ``t_n = n dt``):

1. the measurement-noise row for the step is loaded and held over all stages;
2. in sampled mode, every ``hold``-th step, the law runs at ``(t_n, x_n)`` on the measured
   state, or on the one measured ``delay`` samples earlier; its command and memory rate are
   then held over the period (zero-order hold);
3. one Runge-Kutta step of the plant and the law's memory, then the plant's state is settled
   onto its manifold (the rigid body's quaternion normalised); in continuous mode the law
   runs at every stage, and its stage-0 command is the command at ``t_n``. The command's
   events (:data:`~quadtrack.codes.THRUST_SINGULAR`, ``TILT_DOMAIN``, ``ROTOR_LIMIT``,
   the plant's ``EULER_SINGULAR``) are noted with the time and state of their first
   occurrence;
4. recorded samples are written (the measured state, the plant's own state where it differs,
   command realised by the rotors, rotor speeds, and the memory of a law that has one);
5. every lane is checked: a non-finite state ends it as diverged, ``|phi|`` or ``|theta|`` at
   or beyond the envelope bound as left-envelope, any plant state beyond ``runaway`` in
   magnitude as unstable. A finished lane keeps its last good state and never touches the
   others.
"""

from __future__ import annotations

import hashlib
import re
import types
from typing import Any

import numpy as np

from quadtrack.codes import (
    COMPLETED,
    DIVERGED,
    LEFT_ENVELOPE,
    MAX_STAGES,
    N_EVENTS,
    ROTOR_LIMIT,
    RUNNING,
    THRUST_COS_FLOOR,
    THRUST_SINGULAR,
    TILT_DOMAIN,
    UNSTABLE,
)
from quadtrack.kernels import entry, internal, passing
from quadtrack.kernels.lanes import at, axpy, lane6, lane12, lane25, probe, rk4_sum, store
from quadtrack.kernels.model import rotor_limit_exceeded, vehicle_tuple
from quadtrack.kernels.plants import NAMES, Plant
from quadtrack.kernels.trig import sincos

NX = 12  # measured states (eq. 5 order): what controllers see and the engine records
NP = 18  # rows for the plant's state: the widest plant's (the rigid body)
NM = 12  # controller memory slots (continuous states integrated with the plant)
NU = 6  # command width: U1..U4, u_x, u_y
NA = 8  # what the rotors realise: applied U1..U4 and the rotor speeds
NC = 25  # vehicle coefficients (quadtrack.layout.coefficients)
ZERO_COMMAND = (0.0,) * NU
ZERO_RATE = (0.0,) * NM
ZERO_NOISE = (0.0,) * NX
ZERO_DISTURBANCE = (0.0,) * 6

# Rows of the work buffer, all at offsets fixed at compile time.
X_ROW = 0  # plant state at t_n, then memory
XN_ROW = X_ROW + NP + NM  # plant state at t_n+1, then memory
NZ_ROW = XN_ROW + NP + NM  # measurement noise held over the step
HU_ROW = NZ_ROW + NX  # command at t_n (held through the period in sampled mode)
HM_ROW = HU_ROW + NU  # memory rate at t_n (likewise)
HA_ROW = HM_ROW + NM  # what the rotors realise of the command at t_n
C_ROW = HA_ROW + NA  # the lane's vehicle coefficients
EV_ROW = C_ROW + NC  # event bits of the last command
FLAG_ROW = EV_ROW + 1  # _health of the next state
YM_ROW = FLAG_ROW + 1  # what the state at t_n measures, where the plant keeps it apart
YMN_ROW = YM_ROW + NX  # the same of the state at t_n+1
D_ROW = YMN_ROW + NX  # disturbance accelerations at each stage time
DL_ROW = D_ROW + 6 * MAX_STAGES  # per-lane disturbance coefficients (_disturbance_rows)


@internal
def on():  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """A compile-time switch that is on."""
    return True


@internal
def off():  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """A compile-time switch that is off."""
    return False


@internal
def _tuple18(a):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    return (
        a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8],
        a[9], a[10], a[11], a[12], a[13], a[14], a[15], a[16], a[17],
    )  # fmt: skip


# ---- one stage, one step ------------------------------------------------------------------


@passing
def _stage(law, plant, noisy, continuous, t, y, ym, m, ref, d, held):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Derivative of one stage: plant rates, memory rates, command and what the rotors realise.

    ``ym`` is what ``y`` measures (unused in sampled mode). ``held`` is what stays fixed over
    the step: ``(gains, vehicle, noise, held command, held memory rate)``. ``continuous`` is a compile-time constant: the
    law runs here on the measured state, else the held command is applied.
    """
    gains, c, nz, hu, hm = held
    if continuous:
        u, mr = law(t, axpy(ym, 1.0, nz) if noisy() else ym, ref, gains, m)
    else:
        u, mr = hu, hm
    f, a = plant.derivative(y, u, c)
    return plant.disturb(f, d), mr, u, a


@passing
def _measured(plant, continuous, y, ym):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """What a stage's state measures, where the law runs on it (else ``ym``, unused)."""
    return plant.measure(y) if continuous else ym


@passing
def euler(law, plant, noisy, memory, continuous, ts, h, y, ym, m, refs, ds, held):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """One explicit Euler step from ``y`` (measuring ``ym``): ``(y_next, m_next, stage-0
    command, stage-0 actuation)``."""
    k1, q1, u, a = _stage(law, plant, noisy, continuous, ts[0], y, ym, m, refs[0], ds[0], held)
    return axpy(y, h, k1), (axpy(m, h, q1) if memory() else m), u, a


@passing
def rk2(law, plant, noisy, memory, continuous, ts, h, y, ym, m, refs, ds, held):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """One explicit midpoint step (:data:`quadtrack.engine.tableau.RK2`)."""
    h2 = 0.5 * h
    k1, q1, u, a = _stage(law, plant, noisy, continuous, ts[0], y, ym, m, refs[0], ds[0], held)
    m2 = axpy(m, h2, q1) if memory() else m
    y2 = axpy(y, h2, k1)
    k2, q2, _, _ = _stage(
        law, plant, noisy, continuous, ts[1], y2, _measured(plant, continuous, y2, ym), m2,
        refs[1], ds[1], held,
    )  # fmt: skip
    return axpy(y, h, k2), (axpy(m, h, q2) if memory() else m), u, a


@passing
def rk4(law, plant, noisy, memory, continuous, ts, h, y, ym, m, refs, ds, held):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """One classical Runge-Kutta step (:data:`quadtrack.engine.tableau.RK4`)."""
    h2 = 0.5 * h
    k1, q1, u, a = _stage(law, plant, noisy, continuous, ts[0], y, ym, m, refs[0], ds[0], held)
    m2 = axpy(m, h2, q1) if memory() else m
    y2 = axpy(y, h2, k1)
    k2, q2, _, _ = _stage(
        law, plant, noisy, continuous, ts[1], y2, _measured(plant, continuous, y2, ym), m2,
        refs[1], ds[1], held,
    )  # fmt: skip
    m3 = axpy(m, h2, q2) if memory() else m
    y3 = axpy(y, h2, k2)
    k3, q3, _, _ = _stage(
        law, plant, noisy, continuous, ts[2], y3, _measured(plant, continuous, y3, ym), m3,
        refs[2], ds[2], held,
    )  # fmt: skip
    m4 = axpy(m, h, q3) if memory() else m
    y4 = axpy(y, h, k3)
    k4, q4, _, _ = _stage(
        law, plant, noisy, continuous, ts[3], y4, _measured(plant, continuous, y4, ym), m4,
        refs[3], ds[3], held,
    )  # fmt: skip
    y_next = rk4_sum(y, h / 6.0, k1, k2, k3, k4)
    m_next = rk4_sum(m, h / 6.0, q1, q2, q3, q4) if memory() else m
    return y_next, m_next, u, a


INTEGRATORS = {"euler": euler, "rk2": rk2, "rk4": rk4}


@internal
def _command_events(ym, u, c):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Event bits of command ``u`` at measured state ``ym``: U1's divisor, the tilt inversion's
    asin domain (``u_x² + u_y² > 1``), the rotors' range."""
    _, c_phi = sincos(ym[0])
    _, c_theta = sincos(ym[2])
    ev = THRUST_SINGULAR if c_phi * c_theta < THRUST_COS_FLOOR else 0
    ev += TILT_DOMAIN if u[4] * u[4] + u[5] * u[5] > 1.0 else 0
    ev += ROTOR_LIMIT if rotor_limit_exceeded(u, c) else 0
    return ev


@internal
def _health(y, ym, bound, runaway):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """0 for a healthy plant state ``y`` measuring ``ym``; NaN when a value of ``y`` is not
    finite (:func:`~quadtrack.kernels.lanes.probe`), else 1 when the tilt left the envelope plus 2 when a
    measured state ran away beyond ``runaway``."""
    largest = 0.0
    for i in range(NX):
        largest = max(largest, abs(ym[i]))
    tilt = max(abs(ym[0]), abs(ym[2]))
    return (1.0 if tilt >= bound else 0.0) + (2.0 if largest > runaway else 0.0) + probe(y)


@internal
def _disturbance_rows(w, trig, terms, d_row, B):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Rows ``[d_row, d_row + 6)`` = each lane's disturbance accelerations at a stage time.

    Lane coefficients at ``DL_ROW``: 6 bias rows, then per sinusoid ``i`` the rows ``P_i`` and
    ``Q_i`` of ``A sin(w t + phi) = P sin(w t) + Q cos(w t)`` (``P = A cos phi``,
    ``Q = A sin phi``; :func:`quadtrack.disturbances.lane_table`); ``trig[i]`` holds
    ``(sin(w_i t), cos(w_i t))``, computed once per simulation, so a lane's own amplitude and
    phase cost two multiply-adds.
    """
    for i in range(6 * B):
        w[at(d_row, i, B)] = w[at(DL_ROW, i, B)]
    for i in range(terms.shape[0]):
        s_i = trig[i, 0]
        c_i = trig[i, 1]
        dst = at(d_row + np.int64(terms[i, 0]), 0, B)
        p = at(DL_ROW + 6 + 2 * i, 0, B)
        q = at(DL_ROW + 7 + 2 * i, 0, B)
        for j in range(B):
            w[dst + j] += w[p + j] * s_i + w[q + j] * c_i


@passing
def no_command(law, plant, noisy, own_vehicles, w, B, t, ref, gains, shared, sensors):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Continuous control: the law runs inside the step (:func:`continuous_step`)."""


@passing
def sampled_command(law, plant, noisy, own_vehicles, w, B, t, ref, gains, shared, sensors):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The law at ``(t_n, x_n)``: the command and memory rate held over the period.

    ``sensors`` is ``(ring, sample, delays, base)``. With a measurement delay the measurements
    pass through ``ring``, a buffer of the last ``depth`` samples per lane (slot ``s``, row
    ``i`` at row ``12 s + i``): sample ``n`` is stored at slot ``n % depth`` and lane ``j``
    reads the one ``delays[base + j]`` samples older. The first sample fills every slot: before
    a delayed measurement exists the sensor repeats its first.
    """
    ring, sample, delays, base = sensors
    depth = ring.shape[0] // (NX * B)
    for j in range(B):
        y = plant.state(w, X_ROW, j, B)
        ym = plant.recall(w, X_ROW, YM_ROW, j, B)
        ym = axpy(ym, 1.0, lane12(w, NZ_ROW, j, B)) if noisy() else ym
        if depth > 1:
            for s in range(depth if sample == 0 else 1):
                store(ring, NX * ((sample + s) % depth), j, B, ym)
            back = (sample + depth - delays[base + j]) % depth
            ym = lane12(ring, NX * back, j, B)
        c = lane25(w, C_ROW, j, B) if own_vehicles() else shared
        u, mr = law(t, ym, ref, gains, lane12(w, X_ROW + NP, j, B))
        _, a = plant.derivative(y, u, c)
        store(w, HU_ROW, j, B, u)
        store(w, HM_ROW, j, B, mr)
        store(w, HA_ROW, j, B, a)
        w[at(EV_ROW, j, B)] = _command_events(ym, u, c) | plant.events(y)


@passing
def _stage_disturbances(disturbed, w, j, B):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The lane's disturbance accelerations at each stage (zero when there are none)."""
    if not disturbed():
        return (ZERO_DISTURBANCE, ZERO_DISTURBANCE, ZERO_DISTURBANCE, ZERO_DISTURBANCE)
    return (
        lane6(w, D_ROW, j, B), lane6(w, D_ROW + 6, j, B),
        lane6(w, D_ROW + 12, j, B), lane6(w, D_ROW + 18, j, B),
    )  # fmt: skip


@passing
def continuous_step(  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    law,
    plant,
    integrator,
    memory,
    noisy,
    own_vehicles,
    disturbed,
    w,
    B,
    ts,
    refs,
    gains,
    shared,
    dt,
    bound,
    runaway,
):
    """One step of every lane with the law at every stage; its stage-0 command and events are
    those at ``t_n``."""
    for j in range(B):
        y = plant.state(w, X_ROW, j, B)
        ym = plant.recall(w, X_ROW, YM_ROW, j, B)
        m = lane12(w, X_ROW + NP, j, B)
        c = lane25(w, C_ROW, j, B) if own_vehicles() else shared
        nz = lane12(w, NZ_ROW, j, B) if noisy() else ZERO_NOISE
        held = (gains, c, nz, ZERO_COMMAND, ZERO_RATE)
        y_next, m_next, u, a = integrator(
            law, plant, noisy, memory, True, ts, dt, y, ym, m, refs,
            _stage_disturbances(disturbed, w, j, B), held,
        )  # fmt: skip
        y_next, ym_next = plant.settle(y_next)
        store(w, XN_ROW, j, B, y_next)
        store(w, XN_ROW + NP, j, B, m_next)
        plant.keep(w, YMN_ROW, j, B, ym_next)
        store(w, HU_ROW, j, B, u)
        store(w, HA_ROW, j, B, a)
        ym = axpy(ym, 1.0, nz) if noisy() else ym
        w[at(EV_ROW, j, B)] = _command_events(ym, u, c) | plant.events(y)
        w[at(FLAG_ROW, j, B)] = _health(y_next, ym_next, bound, runaway)


@passing
def held_step(  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    law,
    plant,
    integrator,
    memory,
    noisy,
    own_vehicles,
    disturbed,
    w,
    B,
    ts,
    refs,
    gains,
    shared,
    dt,
    bound,
    runaway,
):
    """One step of every lane with the held command and memory rate (sampled control)."""
    for j in range(B):
        y = plant.state(w, X_ROW, j, B)
        m = lane12(w, X_ROW + NP, j, B)
        c = lane25(w, C_ROW, j, B) if own_vehicles() else shared
        held = (gains, c, ZERO_NOISE, lane6(w, HU_ROW, j, B), lane12(w, HM_ROW, j, B))
        y_next, m_next, _, a = integrator(
            law, plant, noisy, memory, False, ts, dt, y, ZERO_NOISE, m, refs,
            _stage_disturbances(disturbed, w, j, B), held,
        )  # fmt: skip
        y_next, ym_next = plant.settle(y_next)
        store(w, XN_ROW, j, B, y_next)
        store(w, XN_ROW + NP, j, B, m_next)
        plant.keep(w, YMN_ROW, j, B, ym_next)
        store(w, HA_ROW, j, B, a)  # lagged rotors realise the held command differently each step
        w[at(FLAG_ROW, j, B)] = _health(y_next, ym_next, bound, runaway)


# The two control modes: (command pass at a sample time, step pass).
CONTROL_MODES = {
    "continuous": (no_command, continuous_step),
    "sampled": (sampled_command, held_step),
}


# ---- the loop -----------------------------------------------------------------------------


@passing
def _simulate(  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    law,
    plant,
    integrator,
    command_pass,
    step_pass,
    memory,
    noisy,
    own_vehicles,
    disturbed,
    data,
    out,
    first_block,
    last_block,
    B,
):
    """Simulate blocks ``[first_block, last_block)`` of ``B`` lanes (module docstring)."""
    (
        x0, m0, coef, gains, ref_stages, dist_terms, dist_trig, dist_lanes, noise,
        n_steps, dt, hold, stage_times, bound, runaway, every, delays, depth,
    ) = data  # fmt: skip
    rec_x, rec_u, rec_w, rec_m, rec_p, status, t_end, x_end, events, event_t, event_x = out
    stages = stage_times.shape[1]
    shared = vehicle_tuple(coef[:, 0])  # the vehicle when runs share one
    rows = DL_ROW + dist_lanes.shape[0]
    for blk in range(first_block, last_block):
        base = blk * B
        w = np.zeros(rows * B)
        ring = np.zeros(depth * NX * B)
        for r in range(x0.shape[0]):
            for j in range(B):
                w[at(X_ROW + r, j, B)] = x0[r, base + j]
        for r in range(NM):
            for j in range(B):
                w[at(X_ROW + NP + r, j, B)] = m0[r, base + j]
        for j in range(B):
            plant.keep(w, YM_ROW, j, B, plant.measure(plant.state(w, X_ROW, j, B)))
        if own_vehicles():
            for r in range(NC):
                for j in range(B):
                    w[at(C_ROW + r, j, B)] = coef[r, base + j]
        for r in range(dist_lanes.shape[0]):
            for j in range(B):
                w[at(DL_ROW + r, j, B)] = dist_lanes[r, base + j]
        stat = np.zeros(B, dtype=np.int64)
        seen = np.zeros(B, dtype=np.int64)  # event bits met so far
        next_rec = 0  # the next step to record: a compare, not n % every (a division)
        for n in range(n_steps + 1):
            t = n * dt
            last = n == n_steps
            if noisy():
                step = min(n, n_steps - 1)
                for i in range(NX):
                    for j in range(B):
                        w[at(NZ_ROW + i, j, B)] = noise[base + j, step, i]
            ts = (stage_times[n, 0], stage_times[n, 1], stage_times[n, 2], stage_times[n, 3])
            r = ref_stages[n]
            refs = (_tuple18(r[0]), _tuple18(r[1]), _tuple18(r[2]), _tuple18(r[3]))
            commanded = hold > 0 and n % hold == 0
            if commanded or last:
                sensors = (ring, n // hold if hold > 0 else 0, delays, base)
                command_pass(
                    law, plant, noisy, own_vehicles, w, B, t, refs[0], gains, shared, sensors
                )
            if disturbed():
                for k in range(stages):
                    _disturbance_rows(w, dist_trig[n, k], dist_terms, D_ROW + 6 * k, B)
            # Also at the last step: in continuous mode its stage 0 is the command recorded at
            # the end; the state it integrates to is never used.
            step_pass(
                law, plant, integrator, memory, noisy, own_vehicles, disturbed, w, B, ts, refs,
                gains, shared, dt, bound, runaway,
            )  # fmt: skip
            if hold == 0 or commanded or last:
                for j in range(B):  # rarely taken: the first time of each event
                    new = np.int64(w[at(EV_ROW, j, B)]) & ~seen[j]
                    if stat[j] == RUNNING and new != 0:
                        g = base + j
                        ym = plant.recall(w, X_ROW, YM_ROW, j, B)
                        for e in range(N_EVENTS):
                            if new & (1 << e):
                                event_t[g, e] = t
                                for i in range(NX):
                                    event_x[g, e, i] = ym[i]
                        seen[j] |= new
            if n == next_rec:
                rec = n // every
                next_rec += every
                for j in range(B):
                    g = base + j
                    ym = plant.recall(w, X_ROW, YM_ROW, j, B)
                    for i in range(NX):
                        rec_x[g, rec, i] = ym[i]
                    for i in range(rec_p.shape[2]):  # the plant's own state, where it has one
                        rec_p[g, rec, i] = w[at(X_ROW + i, j, B)]
                    if memory():  # else the caller's zero-filled pages stay untouched
                        for i in range(NM):
                            rec_m[g, rec, i] = w[at(X_ROW + NP + i, j, B)]
                    for i in range(4):
                        rec_u[g, rec, i] = w[at(HA_ROW + i, j, B)]
                        rec_w[g, rec, i] = w[at(HA_ROW + 4 + i, j, B)]
                    rec_u[g, rec, 4] = w[at(HU_ROW + 4, j, B)]
                    rec_u[g, rec, 5] = w[at(HU_ROW + 5, j, B)]
            if last:
                break
            for j in range(B):
                flag = w[at(FLAG_ROW, j, B)]
                if stat[j] == RUNNING and flag != 0.0:
                    if flag != flag:  # NaN: not finite
                        stat[j] = DIVERGED
                    else:
                        stat[j] = UNSTABLE if flag >= 2.0 else LEFT_ENVELOPE
                    g = base + j
                    t_end[g] = t
                    ym = plant.recall(w, X_ROW, YM_ROW, j, B)
                    for i in range(NX):
                        x_end[g, i] = ym[i]
            # A finished lane keeps its last good state: only running lanes advance.
            for r in range(x0.shape[0]):
                for j in range(B):
                    o = at(X_ROW + r, j, B)
                    w[o] = w[at(XN_ROW + r, j, B)] if stat[j] == RUNNING else w[o]
            if memory():
                for r in range(NM):
                    for j in range(B):
                        o = at(X_ROW + NP + r, j, B)
                        w[o] = w[at(XN_ROW + NP + r, j, B)] if stat[j] == RUNNING else w[o]
            # Every lane's measurement advances: a finished lane's is then ahead of its state,
            # but nothing reads it (its end state was taken, its later samples are blanked).
            for j in range(B):
                plant.keep(w, YM_ROW, j, B, plant.recall(w, XN_ROW, YMN_ROW, j, B))
        for j in range(B):
            g = base + j
            if stat[j] == RUNNING:
                stat[j] = COMPLETED
                t_end[g] = n_steps * dt
                ym = plant.recall(w, X_ROW, YM_ROW, j, B)
                for i in range(NX):
                    x_end[g, i] = ym[i]
            status[g] = stat[j]
            events[g] = seen[j]


# ---- entry points -------------------------------------------------------------------------
# The functions a loop runs are globals of its entry point, not arguments: numba can reuse a
# cached function across processes only when its signature holds no function (it keys such an
# argument by the object, which is new in every process). :func:`loop` makes one entry point
# per combination, each compiled under a name of its own, hence its own cache index.
LAW = PLANT = INTEGRATOR = COMMAND_PASS = STEP_PASS = None  # filled in by `loop`
MEMORY = NOISY = OWN_VEHICLES = DISTURBED = LANES = None


def _loop(data, out, first_block, last_block):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Simulate blocks ``[first_block, last_block)`` (:func:`_simulate`) with the functions
    :func:`loop` put in this function's globals."""
    _simulate(
        LAW, PLANT, INTEGRATOR, COMMAND_PASS, STEP_PASS, MEMORY, NOISY, OWN_VEHICLES, DISTURBED,
        data, out, first_block, last_block, LANES,
    )  # fmt: skip


def _digest(code: types.CodeType, into: Any) -> None:
    """Feed what defines ``code`` (bytecode, names, constants, nested code) into a hash.

    Not ``marshal.dumps(code)``: its output depends on reference counts, so the same function
    hashed differently from one process to the next and its cached loop was never found.
    """
    into.update(code.co_code)
    into.update(repr(code.co_names).encode())
    for constant in code.co_consts:
        if isinstance(constant, types.CodeType):
            _digest(constant, into)
        else:
            into.update(repr(constant).encode())


def _identifier(func: Any) -> str:
    """A name for ``func`` that changes when its code does (its module, name and a hash of its
    bytecode and constants), usable in a Python identifier."""
    source = getattr(func, "py_func", func)
    digest = hashlib.sha256()
    _digest(source.__code__, digest)
    name = f"{source.__module__}.{source.__qualname__}"
    return re.sub(r"\W", "_", name) + "_" + digest.hexdigest()[:10]


_LOOPS: dict[tuple[Any, ...], Any] = {}


def loop(
    law: Any, plant: Any, integrator: Any, mode: str, *, memory: bool, noisy: bool,
    own_vehicles: bool, disturbed: bool, lanes: int,
) -> Any:  # fmt: skip
    """The entry point ``(data, out, first_block, last_block)`` of the loop for these choices.

    Compiled (on first call) with ``cache=True`` under a name made of every choice, so each
    combination has its own on-disk cache entry; a plain-Python ``law`` gets the loop's Python
    twin (:func:`python_twin`) instead.
    """
    key = (law, plant, integrator, mode, memory, noisy, own_vehicles, disturbed, lanes)
    if key in _LOOPS:
        return _LOOPS[key]
    command_pass, step_pass = CONTROL_MODES[mode]
    switch = {True: on, False: off}
    compiled = hasattr(law, "py_func")
    chosen = {
        "LAW": law, "PLANT": plant, "INTEGRATOR": integrator, "COMMAND_PASS": command_pass,
        "STEP_PASS": step_pass, "MEMORY": switch[memory], "NOISY": switch[noisy],
        "OWN_VEHICLES": switch[own_vehicles], "DISTURBED": switch[disturbed], "LANES": lanes,
    }  # fmt: skip
    flags = "".join(k[0] if v else "_" for k, v in (("memory", memory), ("noisy", noisy),
                    ("vehicles", own_vehicles), ("disturbed", disturbed)))  # fmt: skip
    name = (
        f"loop__{_identifier(law) if compiled else 'python'}__{NAMES[plant]}__"
        f"{integrator.__name__}__{mode}__{flags}__{lanes}"
    )
    source = _loop
    if compiled:
        scope = {**source.__globals__, **chosen}
        function = types.FunctionType(source.__code__, scope, name)
        function.__qualname__ = name
        _LOOPS[key] = entry(function)
    else:
        scope = {k: python_twin(v) for k, v in source.__globals__.items()}
        scope.update({k: python_twin(v) for k, v in chosen.items()})
        scope["LAW"] = law
        _LOOPS[key] = types.FunctionType(source.__code__, scope, name)
    return _LOOPS[key]


def cache_statistics() -> dict[str, int]:
    """Loops this process loaded from numba's on-disk cache (``hits``) and compiled
    (``misses``)."""
    compiled = [f for f in _LOOPS.values() if hasattr(f, "stats")]
    return {
        "hits": sum(sum(f.stats.cache_hits.values()) for f in compiled),
        "misses": sum(sum(f.stats.cache_misses.values()) for f in compiled),
    }


def python_twin(func: Any) -> Any:
    """The plain-Python version of a compiled function, calling Python versions of every
    compiled function it uses: how a plain-Python law runs through this very loop (slowly,
    for prototyping), since compiled code cannot call an uncompiled function."""
    if isinstance(func, Plant):
        return Plant(*(python_twin(f) for f in func))
    if not hasattr(func, "py_func"):
        return func
    if func not in _TWINS:
        source = func.py_func
        scope = dict(source.__globals__)
        twin = types.FunctionType(source.__code__, scope, source.__name__, source.__defaults__)
        _TWINS[func] = twin
        for name, value in source.__globals__.items():
            if hasattr(value, "py_func"):
                scope[name] = python_twin(value)
    return _TWINS[func]


_TWINS: dict[Any, Any] = {}
