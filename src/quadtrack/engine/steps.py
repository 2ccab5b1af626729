"""One step of a block of lanes, in each control mode, and what it notes per lane.

A control mode is a pair of passes over the block (:data:`CONTROL_MODES`): a command pass at
each sample time (the law at ``(t_n, x_n)``, held over the period) and a step pass (one
integration step of every lane). Continuous control has no command pass: the law runs at every
stage of the step. Both passes note the command's events and the next state's health in the
work buffer (:mod:`quadtrack.engine.rows`), where the loop reads them; the command pass also
notes whether the law's command was finite (``CF_ROW``), and :func:`replay_stages` finds out
for a step of continuous control that ended in a state that is not finite.
"""

from __future__ import annotations

import numpy as np

from quadtrack.codes import ROTOR_LIMIT, RUNNING, THRUST_COS_FLOOR, THRUST_SINGULAR, TILT_DOMAIN
from quadtrack.engine.rows import (
    AIR_ROW,
    C_ROW,
    CF_ROW,
    D_ROW,
    DL_ROW,
    EV_ROW,
    FLAG_ROW,
    HA_ROW,
    HM_ROW,
    HU_ROW,
    NP,
    NX,
    NZ_ROW,
    X_ROW,
    XN_ROW,
    YM_ROW,
    YMN_ROW,
    ZERO_AIR,
    ZERO_COMMAND,
    ZERO_DISTURBANCE,
    ZERO_NOISE,
    ZERO_RATE,
)
from quadtrack.kernels import internal, passing
from quadtrack.kernels.lanes import at, axpy, lane6, lane12, lane27, probe, store
from quadtrack.kernels.model import rotor_limit_exceeded
from quadtrack.kernels.trig import sincos

_PI = 3.141592653589793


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
def _health(y, ym, bound, runaway, ground):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """0 for a healthy plant state ``y`` measuring ``ym``; NaN when a value of ``y`` is not
    finite (:func:`~quadtrack.kernels.lanes.probe`), else 1 when the tilt left the envelope
    plus 2 when a measured state ran away beyond ``runaway`` plus 4 when it is below the
    ground faster than the safe speed (``ground`` is ``(height, safe_speed)``; the speed is
    the velocity's length, compared squared)."""
    largest = 0.0
    for i in range(NX):
        largest = max(largest, abs(ym[i]))
    tilt = max(abs(ym[0]), abs(ym[2]))
    height, safe = ground
    speed_sq = ym[7] * ym[7] + ym[9] * ym[9] + ym[11] * ym[11]
    crashed = (ym[6] < height) & (speed_sq > safe * safe)
    return (
        (1.0 if tilt >= bound else 0.0) + (2.0 if largest > runaway else 0.0)
        + (4.0 if crashed else 0.0) + probe(y)
    )  # fmt: skip


@internal
def disturbance_rows(w, trig, terms, d_row, B):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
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


@internal
def lane_disturbance_rows(w, B, base, steps, trig, terms):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """:func:`disturbance_rows` for lanes that keep time apart (the stepper's): rows
    ``[D_ROW + 6 k, D_ROW + 6 k + 6)`` = lane ``j``'s disturbance accelerations at its stage
    ``k``, ``trig[n, k, i]`` holding ``(sin(w_i t), cos(w_i t))`` at stage ``k`` of step ``n``
    (``n = steps[base + j]``), computed as ``simulate`` computes its own."""
    for k in range(trig.shape[1]):
        d_row = D_ROW + 6 * k
        for i in range(6 * B):
            w[at(d_row, i, B)] = w[at(DL_ROW, i, B)]
        for i in range(terms.shape[0]):
            dst = at(d_row + np.int64(terms[i, 0]), 0, B)
            p = at(DL_ROW + 6 + 2 * i, 0, B)
            q = at(DL_ROW + 7 + 2 * i, 0, B)
            for j in range(B):
                n = steps[base + j]
                w[dst + j] += w[p + j] * trig[n, k, i, 0] + w[q + j] * trig[n, k, i, 1]


@internal
def gust_shape(r, curved):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """A gust's share of its peak at the fraction ``r`` of its rise: ``(1 − cos(π r))/2`` with
    ``r`` clipped to ``[0, 1]`` (MIL-F-8785C), the cosine taken only if ``curved``.

    Outside the rise the shape is the clipped fraction, 0 or 1, which the cosine gives there
    too, exactly (``sincos(0)`` and ``sincos(π)`` are exact): ``curved`` may be any flag that
    holds wherever ``0 < r < 1``, one lane's or a whole block's.
    """
    rise = min(max(r, 0.0), 1.0)
    if curved:
        _, c_rise = sincos(_PI * rise)
        return 0.5 * (1.0 - c_rise)
    return rise


@internal
def lane_air(t, g, lanes, steady, gusts, table, samples, inv_step):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The wind ``(x, y, z)`` [m/s] of lane ``g`` (of ``lanes``) at its own time ``t`` [s]:
    what :func:`air_rows` writes for a block at one time, from the same flat tables."""
    gl = np.uint64(g)
    wx, wy, wz = steady[gl], steady[gl + lanes], steady[gl + np.uint64(2) * lanes]
    for q in range(gusts):
        o = np.uint64(3 + 5 * q) * lanes + gl
        r = (t - steady[o]) * steady[o + lanes]
        if r > 0.0:  # begun: before, it adds nothing
            shape = gust_shape(r, r < 1.0)
            wx += shape * steady[o + np.uint64(2) * lanes]
            wy += shape * steady[o + np.uint64(3) * lanes]
            wz += shape * steady[o + np.uint64(4) * lanes]
    if samples > 0:
        where = t * inv_step
        i = min(int(where), samples - 2)
        f = where - i
        now = np.uint64(3 * i) * lanes + gl
        then = now + np.uint64(3) * lanes
        wx += (1.0 - f) * table[now] + f * table[then]
        wy += (1.0 - f) * table[now + lanes] + f * table[then + lanes]
        wz += (1.0 - f) * table[now + np.uint64(2) * lanes] + f * table[then + np.uint64(2) * lanes]
    return wx, wy, wz


@internal
def lane_air_rows(w, B, base, steps, nodes, dt, air):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """:func:`air_rows` for lanes that keep time apart (the stepper's, reset at different
    times): rows ``[AIR_ROW + 3 k, AIR_ROW + 3 k + 3)`` = the wind of lane ``j`` at its stage
    time ``(steps[base + j] + nodes[k]) dt``, as ``simulate``'s loop times its stages.

    ``air`` is :func:`flat_air`'s tables.
    """
    steady, lanes, gusts, table, samples, inv_step = air
    for k in range(nodes.shape[0]):
        row = AIR_ROW + 3 * k
        if k > 0 and nodes[k] == nodes[k - 1]:  # RK4's two midpoints, a padded stage
            for c in range(3):
                for j in range(B):
                    w[at(row + c, j, B)] = w[at(row - 3 + c, j, B)]
            continue
        for j in range(B):
            t = (steps[base + j] + nodes[k]) * dt
            a = lane_air(t, base + j, lanes, steady, gusts, table, samples, inv_step)
            for c in range(3):
                w[at(row + c, j, B)] = a[c]


@internal
def flat_air(wind, gusts, turbulence, inv_step):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The wind tables as :func:`air_rows` and :func:`lane_air_rows` read them: ``(steady,
    lanes, gusts, table, samples, inv_step)``, ``wind`` ``(3 + 5 gusts, lanes)`` and
    ``turbulence`` ``(samples, 3, lanes)`` flattened.

    Made once per loop, not at every step: numba's ``ravel`` is a call into its reshape
    helper, and the two of them at every step cost a windy PD loop a tenth of its time.
    """
    lanes = np.uint64(wind.shape[1])
    return wind.ravel(), lanes, gusts, turbulence.ravel(), turbulence.shape[0], inv_step


@internal
def gust_windows(wind, gusts, base, B):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Per gust of :func:`air_rows`'s ``wind``, ``(first start, last end)`` [s] over lanes
    ``[base, base + B)``: it has begun in a lane of the block exactly when ``t`` is past the
    first start (``r > 0`` is ``t > start``), and a lane may be inside its rise only before
    the last end, padded by 1 ns for the rounding of ``(t - start) / rise < 1``."""
    windows = np.empty((gusts, 2))
    for q in range(gusts):
        first, last = np.inf, -np.inf
        for j in range(base, base + B):
            start = wind[3 + 5 * q, j]
            first = min(first, start)
            last = max(last, start + 1.0 / wind[4 + 5 * q, j])
        windows[q, 0] = first
        windows[q, 1] = last + 1e-9
    return windows


@internal
def air_rows(w, ts, stages, air, windows, base, B, previous):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Rows ``[AIR_ROW + 3 k, AIR_ROW + 3 k + 3)`` = each lane's wind at stage time ``ts[k]``.

    ``air`` is :func:`flat_air`'s tables. Its ``steady`` holds the lanes' steady wind
    ``(3, lanes)`` and then per gust ``i`` the rows of its start time, reciprocal rise time
    and peak vector (:func:`quadtrack.wind.lane_rows`); a gust rises as ``(1 − cos(π r))/2``
    with ``r`` the clipped fraction of its rise, then holds its peak (MIL-F-8785C);
    ``windows`` is the block's window of each gust (:func:`gust_windows`). ``table`` is the
    lanes' turbulence sampled every ``1/inv_step`` seconds ``(samples, 3, lanes)``,
    interpolated linearly (none when it has no samples). Both are read flat, by unsigned
    offsets, as the work buffer is (:mod:`quadtrack.kernels.lanes`): signed indices would add
    a wrap-around select per address and keep the lane loops from being vectorised. A stage
    at the time of the one before (RK4's two midpoints) copies it, and a first stage at
    ``previous``, the time of the last stage of the step before (RK2's and RK4's), takes that
    stage's rows, which nothing else writes.
    """
    steady, lanes, gusts, table, samples, inv_step = air
    first = np.uint64(base)
    for k in range(stages):
        row = AIR_ROW + 3 * k
        if k > 0 and ts[k] == ts[k - 1]:
            for c in range(3):
                for j in range(B):
                    w[at(row + c, j, B)] = w[at(row - 3 + c, j, B)]
            continue
        if k == 0 and stages > 1 and ts[0] == previous:
            end = AIR_ROW + 3 * (stages - 1)
            for c in range(3):
                for j in range(B):
                    w[at(row + c, j, B)] = w[at(end + c, j, B)]
            continue
        t = ts[k]
        for c in range(3):
            o = np.uint64(c) * lanes + first
            for j in range(B):
                w[at(row + c, j, B)] = steady[o + np.uint64(j)]
        for q in range(gusts):
            o = np.uint64(3 + 5 * q) * lanes + first
            # The cosine is taken only while a lane of the block may be inside its rise
            # (gust_shape), and a gust that has begun in no lane of the block adds nothing
            # (0 × its peak): the block's window of the gust (gust_windows) tells both.
            if t <= windows[q, 0]:  # begun in no lane of the block: it adds nothing
                continue
            rising = t < windows[q, 1]
            for j in range(B):
                g = o + np.uint64(j)
                shape = gust_shape((t - steady[g]) * steady[g + lanes], rising)
                w[at(row, j, B)] += shape * steady[g + np.uint64(2) * lanes]
                w[at(row + 1, j, B)] += shape * steady[g + np.uint64(3) * lanes]
                w[at(row + 2, j, B)] += shape * steady[g + np.uint64(4) * lanes]
        if samples > 0:
            where = t * inv_step
            i = min(int(where), samples - 2)
            f = where - i
            for c in range(3):
                now = np.uint64(3 * i + c) * lanes + first
                then = now + np.uint64(3) * lanes
                for j in range(B):
                    u = np.uint64(j)
                    w[at(row + c, j, B)] += (1.0 - f) * table[now + u] + f * table[then + u]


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
        c = lane27(w, C_ROW, j, B) if own_vehicles() else shared
        u, mr = law(t, ym, ref, gains, lane12(w, X_ROW + NP, j, B))
        _, a = plant.derivative(y, u, c, ZERO_AIR)  # what the rotors realise: air plays no part
        store(w, HU_ROW, j, B, u)
        store(w, HM_ROW, j, B, mr)
        store(w, HA_ROW, j, B, a)
        w[at(EV_ROW, j, B)] = _command_events(ym, u, c) | plant.events(y)
        w[at(CF_ROW, j, B)] = probe(u)  # held over the period


@passing
def _stage_forces(disturbed, windy, w, j, B):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The lane's disturbance accelerations and the wind at each stage: ``(disturbance, air)``
    per stage, zero where there are none."""
    if disturbed():
        d = (
            lane6(w, D_ROW, j, B), lane6(w, D_ROW + 6, j, B),
            lane6(w, D_ROW + 12, j, B), lane6(w, D_ROW + 18, j, B),
        )  # fmt: skip
    else:
        d = (ZERO_DISTURBANCE, ZERO_DISTURBANCE, ZERO_DISTURBANCE, ZERO_DISTURBANCE)
    if windy():
        a = (
            _air(w, AIR_ROW, j, B), _air(w, AIR_ROW + 3, j, B),
            _air(w, AIR_ROW + 6, j, B), _air(w, AIR_ROW + 9, j, B),
        )  # fmt: skip
    else:
        a = (ZERO_AIR, ZERO_AIR, ZERO_AIR, ZERO_AIR)
    return ((d[0], a[0]), (d[1], a[1]), (d[2], a[2]), (d[3], a[3]))


@internal
def _air(w, row, j, B):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    return (w[at(row, j, B)], w[at(row + 1, j, B)], w[at(row + 2, j, B)])


@passing
def _settle_on_ground(plant, y, bound, runaway, ground):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """A step's end state ``y`` settled onto its manifold, judged (:func:`_health`) and then
    put back on the ground where it is below it (:mod:`quadtrack.ground`): ``(state, what it
    measures, health)``. A crash is judged on the state below the ground, before it is put
    back; with no ground (``height = -inf``) nothing is below it and the state is kept as it
    is, bit for bit."""
    y, ym = plant.settle(y)
    flag = _health(y, ym, bound, runaway, ground)
    y, ym = plant.rest(y, ym, ground[0])
    return y, ym, flag


@passing
def continuous_step(  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    law,
    plant,
    integrator,
    memory,
    noisy,
    own_vehicles,
    disturbed,
    windy,
    w,
    B,
    ts,
    refs,
    gains,
    shared,
    dt,
    bound,
    runaway,
    ground,
):
    """One step of every lane with the law at every stage; its stage-0 command and events are
    those at ``t_n``. A lane below the ground is put back on it (:func:`_settle_on_ground`)."""
    for j in range(B):
        y = plant.state(w, X_ROW, j, B)
        ym = plant.recall(w, X_ROW, YM_ROW, j, B)
        m = lane12(w, X_ROW + NP, j, B)
        c = lane27(w, C_ROW, j, B) if own_vehicles() else shared
        nz = lane12(w, NZ_ROW, j, B) if noisy() else ZERO_NOISE
        held = (gains, c, nz, ZERO_COMMAND, ZERO_RATE)
        y_next, m_next, u, a = integrator(
            law, plant, noisy, memory, True, ts, dt, y, ym, m, refs,
            _stage_forces(disturbed, windy, w, j, B), held,
        )  # fmt: skip
        y_next, ym_next, flag = _settle_on_ground(plant, y_next, bound, runaway, ground)
        store(w, XN_ROW, j, B, y_next)
        store(w, XN_ROW + NP, j, B, m_next)
        plant.keep(w, YMN_ROW, j, B, ym_next)
        store(w, HU_ROW, j, B, u)
        store(w, HA_ROW, j, B, a)
        ym = axpy(ym, 1.0, nz) if noisy() else ym
        w[at(EV_ROW, j, B)] = _command_events(ym, u, c) | plant.events(y)
        w[at(FLAG_ROW, j, B)] = flag


@passing
def held_step(  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    law,
    plant,
    integrator,
    memory,
    noisy,
    own_vehicles,
    disturbed,
    windy,
    w,
    B,
    ts,
    refs,
    gains,
    shared,
    dt,
    bound,
    runaway,
    ground,
):
    """One step of every lane with the held command and memory rate (sampled control); a lane
    below the ground is put back on it (:func:`_settle_on_ground`)."""
    for j in range(B):
        y = plant.state(w, X_ROW, j, B)
        m = lane12(w, X_ROW + NP, j, B)
        c = lane27(w, C_ROW, j, B) if own_vehicles() else shared
        held = (gains, c, ZERO_NOISE, lane6(w, HU_ROW, j, B), lane12(w, HM_ROW, j, B))
        y_next, m_next, _, a = integrator(
            law, plant, noisy, memory, False, ts, dt, y, ZERO_NOISE, m, refs,
            _stage_forces(disturbed, windy, w, j, B), held,
        )  # fmt: skip
        y_next, ym_next, flag = _settle_on_ground(plant, y_next, bound, runaway, ground)
        store(w, XN_ROW, j, B, y_next)
        store(w, XN_ROW + NP, j, B, m_next)
        plant.keep(w, YMN_ROW, j, B, ym_next)
        store(w, HA_ROW, j, B, a)  # lagged rotors realise the held command differently each step
        w[at(FLAG_ROW, j, B)] = flag


@internal
def tuple18(a):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The 18 values of ``a`` (a reference row) as a tuple."""
    return (
        a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8],
        a[9], a[10], a[11], a[12], a[13], a[14], a[15], a[16], a[17],
    )  # fmt: skip


@passing
def replay_stages(law, plant, noisy, w, B, stat, stage_times, ref_stages, n, gains):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """For each running lane whose next state is not finite, NaN in ``CF_ROW`` where the
    law's command was not finite at the step's start (stored) or at step ``n``'s later stage
    times (``stage_times[n]``, references ``ref_stages[n]``: the loop's tables) on the step's
    start state (the law called again): whether the law, not the plant, broke a step of
    continuous control.

    Only such a lane's step is looked at again, so the step pass checks nothing; its stage
    states are not kept, so a command that is not finite only at one of them (not at the
    step's start state) is missed, and that lane ends as diverged. The stage times and
    references are read from the tables, not from the step's tuples, which an index known
    only at run time would keep in memory; and by index, not as a row taken at every step
    (a view costs a reference count up and down: 5 % of a single PD run).
    """
    for j in range(B):
        flag = w[at(FLAG_ROW, j, B)]
        if stat[j] == RUNNING and flag != flag:  # not finite: rarely taken
            ym = plant.recall(w, X_ROW, YM_ROW, j, B)
            ym = axpy(ym, 1.0, lane12(w, NZ_ROW, j, B)) if noisy() else ym
            m = lane12(w, X_ROW + NP, j, B)
            unfit = probe(lane6(w, HU_ROW, j, B))
            for k in range(1, stage_times.shape[1]):
                u, _ = law(stage_times[n, k], ym, tuple18(ref_stages[n, k]), gains, m)
                unfit += probe(u)
            w[at(CF_ROW, j, B)] = unfit


# The two control modes: (command pass at a sample time, step pass).
CONTROL_MODES = {
    "continuous": (no_command, continuous_step),
    "sampled": (sampled_command, held_step),
}
