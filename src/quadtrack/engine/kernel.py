"""The compiled simulation loop, shared by single runs and batches.

Runs (vehicles) are processed in blocks of ``block`` lanes held in structure-of-arrays layout in one
work buffer (row ``r`` of lane ``j`` at ``w[r * block + j]``). ``block`` is a compile-time
constant, so LLVM can prove that rows do not overlap and vectorise every loop over lanes; the
model and the controllers are branch-free and free of libm calls (:mod:`quadtrack.trig`), so
those loops run four vehicles per AVX2 instruction. A single run is the same loop with
``block = 1``. The caller pads the runs to whole blocks and hands block ranges to threads
(the loop releases the GIL).

Per integration step ``n`` (time ``t_n = n dt``):

1. the measurement-noise row for the step is loaded and held over all stages;
2. the controller runs at ``(t_n, x_n)``: every step in continuous mode, every ``hold``-th step
   in sampled mode, where its command and memory rate are then held (zero-order hold); the
   command's events (:data:`THRUST_SINGULAR`, :data:`TILT_DOMAIN`, :data:`ROTOR_LIMIT`) are
   noted with the time and state of their first occurrence, and the derivative of the stage
   at ``t_n`` is computed in the same pass;
3. recorded samples are written (state, command realised by the rotors, rotor speeds, and the
   memory of a law that has one);
4. one explicit Runge-Kutta step of the plant and the controller memory; in continuous mode
   the controller runs again at every later stage (a stage at ``t_n`` reuses step 2);
5. every lane is checked: a non-finite state ends it as diverged, ``|phi|`` or ``|theta|`` at
   or beyond the envelope bound as left-envelope, any plant state beyond ``runaway`` in
   magnitude as unstable. A finished lane keeps its last good state and never touches the
   others.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

from quadtrack.dynamics import N_COEFFICIENTS, actuate, rotor_limit_exceeded, state_derivative
from quadtrack.references import reference_at
from quadtrack.trig import sincos

NX = 12  # plant states
NM = 12  # controller memory slots (continuous states integrated with the plant)
NA = NX + NM  # integrated rows per lane
NU = 6  # command width: U1..U4, u_x, u_y
NC = N_COEFFICIENTS
# Termination codes (a run ends on the first one) and event bits (recorded, the run goes on).
RUNNING, COMPLETED, DIVERGED, LEFT_ENVELOPE, UNSTABLE = 0, 1, 2, 3, 4
THRUST_SINGULAR, TILT_DOMAIN, ROTOR_LIMIT = 1, 2, 4
N_EVENTS = 3
# cos(phi) cos(theta) below this makes U1 = m (g + ...) / (cos phi cos theta) ten times the
# thrust the same vertical acceleration needs level; the controllers floor the divisor here.
THRUST_COS_FLOOR = 0.1


def make_kernel(block: int) -> Callable[..., Any]:
    """Compile-time specialisation of the loop for ``block`` lanes per work buffer."""
    B = block

    # Offsets are unsigned: numba then emits no negative-index wrap-around selects, which would
    # make every address data-dependent and stop LLVM from vectorising the lane loops.
    OFF = tuple(np.uint64(k * block) for k in range(N_COEFFICIENTS))
    UB = np.uint64(block)

    @njit(forceinline=True, error_model="numpy")
    def at(row, j):  # type: ignore[no-untyped-def]  # pragma: no cover
        return np.uint64(row) * UB + np.uint64(j)

    @njit(forceinline=True, error_model="numpy")
    def lane_inputs(w, row, j):  # type: ignore[no-untyped-def]  # pragma: no cover
        o = at(row, j)
        return (
            w[o], w[o + OFF[1]], w[o + OFF[2]], w[o + OFF[3]], w[o + OFF[4]], w[o + OFF[5]],
            w[o + OFF[6]], w[o + OFF[7]], w[o + OFF[8]], w[o + OFF[9]], w[o + OFF[10]],
            w[o + OFF[11]],
        )  # fmt: skip

    @njit(forceinline=True, error_model="numpy")
    def lane_coefficients(w, row, j):  # type: ignore[no-untyped-def]  # pragma: no cover
        o = at(row, j)
        return (
            w[o], w[o + OFF[1]], w[o + OFF[2]], w[o + OFF[3]], w[o + OFF[4]], w[o + OFF[5]],
            w[o + OFF[6]], w[o + OFF[7]], w[o + OFF[8]], w[o + OFF[9]], w[o + OFF[10]],
            w[o + OFF[11]], w[o + OFF[12]], w[o + OFF[13]], w[o + OFF[14]], w[o + OFF[15]],
            w[o + OFF[16]], w[o + OFF[17]], w[o + OFF[18]], w[o + OFF[19]], w[o + OFF[20]],
            w[o + OFF[21]], w[o + OFF[22]], w[o + OFF[23]],
        )  # fmt: skip

    @njit(forceinline=True, error_model="numpy")
    def lane_command(w, row, j):  # type: ignore[no-untyped-def]  # pragma: no cover
        o = at(row, j)
        return (w[o], w[o + OFF[1]], w[o + OFF[2]], w[o + OFF[3]], w[o + OFF[4]], w[o + OFF[5]])

    @njit(forceinline=True, error_model="numpy")
    def store12(w, row, j, v):  # type: ignore[no-untyped-def]  # pragma: no cover
        o = at(row, j)
        w[o] = v[0]
        w[o + OFF[1]] = v[1]
        w[o + OFF[2]] = v[2]
        w[o + OFF[3]] = v[3]
        w[o + OFF[4]] = v[4]
        w[o + OFF[5]] = v[5]
        w[o + OFF[6]] = v[6]
        w[o + OFF[7]] = v[7]
        w[o + OFF[8]] = v[8]
        w[o + OFF[9]] = v[9]
        w[o + OFF[10]] = v[10]
        w[o + OFF[11]] = v[11]

    @njit(forceinline=True, error_model="numpy")
    def store6(w, row, j, v):  # type: ignore[no-untyped-def]  # pragma: no cover
        o = at(row, j)
        w[o] = v[0]
        w[o + OFF[1]] = v[1]
        w[o + OFF[2]] = v[2]
        w[o + OFF[3]] = v[3]
        w[o + OFF[4]] = v[4]
        w[o + OFF[5]] = v[5]

    @njit(forceinline=True, error_model="numpy")
    def axpy_rows(w, dst_row, src_row, n_rows, a):  # type: ignore[no-untyped-def]  # pragma: no cover
        """Rows ``[dst, dst+n)`` += ``a`` times rows ``[src, src+n)``."""
        dst = at(dst_row, 0)
        src = at(src_row, 0)
        for i in range(np.uint64(n_rows) * UB):
            w[dst + i] += a * w[src + i]

    @njit(forceinline=True, error_model="numpy")
    def copy_rows(w, dst_row, src_row, n_rows):  # type: ignore[no-untyped-def]  # pragma: no cover
        dst = at(dst_row, 0)
        src = at(src_row, 0)
        for i in range(np.uint64(n_rows) * UB):
            w[dst + i] = w[src + i]

    @njit(forceinline=True, error_model="numpy")
    def as_tuple18(a):  # type: ignore[no-untyped-def]  # pragma: no cover
        return (
            a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8],
            a[9], a[10], a[11], a[12], a[13], a[14], a[15], a[16], a[17],
        )  # fmt: skip

    @njit(forceinline=True, error_model="numpy")
    def measured(y, w, nz_row, j):  # type: ignore[no-untyped-def]  # pragma: no cover
        n = lane_inputs(w, nz_row, j)
        return (
            y[0] + n[0], y[1] + n[1], y[2] + n[2], y[3] + n[3], y[4] + n[4], y[5] + n[5],
            y[6] + n[6], y[7] + n[7], y[8] + n[8], y[9] + n[9], y[10] + n[10], y[11] + n[11],
        )  # fmt: skip

    @njit(forceinline=True, error_model="numpy")
    def lane_disturbances(w, t, terms, d_row, dl_row):  # type: ignore[no-untyped-def]  # pragma: no cover
        """Rows ``[d_row, d_row + 6)`` = each lane's disturbance accelerations at ``t``.

        Lane coefficients at ``dl_row``: 6 bias rows, then per sinusoid ``i`` the rows ``P_i``
        and ``Q_i`` of ``A sin(w t + phi) = P sin(w t) + Q cos(w t)`` (``P = A cos phi``,
        ``Q = A sin phi``; :func:`quadtrack.disturbances.lane_table`): the sines are computed
        once per block and a lane's own amplitude and phase cost two multiply-adds.
        """
        copy_rows(w, d_row, dl_row, 6)
        for i in range(terms.shape[0]):
            arg = terms[i, 2] * t + terms[i, 3]
            s_i = math.sin(arg)
            c_i = math.cos(arg)
            dst = at(d_row + np.int64(terms[i, 0]), 0)
            p = at(dl_row + 6 + 2 * i, 0)
            q = at(dl_row + 7 + 2 * i, 0)
            for j in range(UB):
                w[dst + j] += w[p + j] * s_i + w[q + j] * c_i

    @njit(forceinline=True, error_model="numpy")
    def command_events(ym, u, c):  # type: ignore[no-untyped-def]  # pragma: no cover
        """Event bits of command ``u`` at measured state ``ym``: U1's divisor, the tilt
        inversion's asin domain (``u_x² + u_y² > 1``), the rotors' range."""
        _, c_phi = sincos(ym[0])
        _, c_theta = sincos(ym[2])
        ev = THRUST_SINGULAR if c_phi * c_theta < THRUST_COS_FLOOR else 0
        ev += TILT_DOMAIN if u[4] * u[4] + u[5] * u[5] > 1.0 else 0
        ev += ROTOR_LIMIT if rotor_limit_exceeded(u, c) else 0
        return ev

    @njit(forceinline=True, error_model="numpy")
    def add_disturbance(f, d):  # type: ignore[no-untyped-def]  # pragma: no cover
        return (
            f[0], f[1] + d[0], f[2], f[3] + d[1], f[4], f[5] + d[2],
            f[6], f[7] + d[3], f[8], f[9] + d[4], f[10], f[11] + d[5],
        )  # fmt: skip

    # nogil, not parallel=True: numba's parallel lowering of this loop stopped LLVM from
    # vectorising the lanes (measured: 4x slower), so threads run disjoint block ranges instead.
    @njit(nogil=True, error_model="numpy", fastmath={"contract"})
    def run(  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
        control, x0, m0, coef, gains, ref_table, ref_counts, dist_terms, dist_lanes, noise,
        n_steps, dt, hold, a_tab, b_tab, c_tab, bound, runaway, every,
        rec_x, rec_u, rec_w, rec_m, status, t_end, x_end, events, event_t, event_x, n_memory,
        first_block, last_block,
    ):  # fmt: skip
        stages = b_tab.size
        n_int = NX + n_memory  # integrated rows: the plant and the memory slots in use
        has_noise = noise.shape[0] > 0
        # Row layout of the work buffer. Fixed-size rows come first, at compile-time offsets;
        # only the stage rows, whose number depends on the tableau, sit at runtime offsets.
        k_row = 0  # current stage derivative
        nz_row = k_row + NA  # held measurement noise
        hu_row = nz_row + NX  # command at t_n (held through the period in sampled mode)
        hm_row = hu_row + NU  # memory rate at t_n (likewise)
        c_row = hm_row + NM  # vehicle coefficients, copied in so that all lane loads are
        x_row = c_row + NC  # from one buffer: the state at the start of the step, accumulated
        cur_row = x_row + NA  # input of the stage being evaluated
        flag_row = cur_row + NA  # per-lane termination flag of the last step
        ev_row = flag_row + 1  # per-lane event bits of the last command
        d_row = ev_row + 1  # disturbance accelerations at the current stage time
        y_row = d_row + 6  # stage inputs Y_s: rows [y_row + s*NA, y_row + (s+1)*NA)
        dl_row = y_row + stages * NA  # per-lane disturbance coefficients (lane_disturbances)
        rows = dl_row + dist_lanes.shape[0]
        for blk in range(first_block, last_block):
            w = np.zeros(rows * B)
            ref = np.zeros(18)
            for r in range(NX):
                for j in range(B):
                    w[(x_row + r) * B + j] = x0[r, blk * B + j]
                    w[(x_row + NX + r) * B + j] = m0[r, blk * B + j]
            for r in range(NC):
                for j in range(B):
                    w[(c_row + r) * B + j] = coef[r, blk * B + j]
            for r in range(dist_lanes.shape[0]):
                for j in range(B):
                    w[(dl_row + r) * B + j] = dist_lanes[r, blk * B + j]
            stat = np.zeros(B, dtype=np.int64)
            seen = np.zeros(B, dtype=np.int64)  # event bits met so far
            next_rec = 0  # the next step to record: a compare, not n % every (a division)
            ref_time = -1.0  # time of the reference and disturbances now in `ref`, `d_row`
            for n in range(n_steps + 1):
                t = n * dt
                if has_noise:
                    step = min(n, n_steps - 1)
                    for i in range(NX):
                        for j in range(B):
                            w[(nz_row + i) * B + j] = noise[blk * B + j, step, i]
                # The command at (t_n, x_n): every step in continuous mode (it is stage 0's
                # command and the recorded one), every `hold` steps in sampled mode.
                commanded = hold == 0 or n % hold == 0
                if commanded:
                    if t != ref_time:
                        reference_at(t, ref_table, ref_counts, ref)
                        lane_disturbances(w, t, dist_terms, d_row, dl_row)
                        ref_time = t
                    rt = as_tuple18(ref)
                    # One pass: the command, its events and stage 0's derivative (the stage at
                    # t_n, whose command this is). Without noise the law, the event check and
                    # the model read the same values, so LLVM computes their trig once.
                    if has_noise:
                        for j in range(B):
                            y = lane_inputs(w, x_row, j)
                            ym = measured(y, w, nz_row, j)
                            cj = lane_coefficients(w, c_row, j)
                            u, mr = control(t, ym, rt, gains, lane_inputs(w, x_row + NX, j))
                            store6(w, hu_row, j, u)
                            store12(w, hm_row, j, mr)
                            w[at(ev_row, j)] = command_events(ym, u, cj)
                            f = state_derivative(y, u, cj)
                            store12(w, k_row, j, add_disturbance(f, lane_command(w, d_row, j)))
                            store12(w, k_row + NX, j, mr)
                    else:
                        for j in range(B):
                            y = lane_inputs(w, x_row, j)
                            cj = lane_coefficients(w, c_row, j)
                            u, mr = control(t, y, rt, gains, lane_inputs(w, x_row + NX, j))
                            store6(w, hu_row, j, u)
                            store12(w, hm_row, j, mr)
                            w[at(ev_row, j)] = command_events(y, u, cj)
                            f = state_derivative(y, u, cj)
                            store12(w, k_row, j, add_disturbance(f, lane_command(w, d_row, j)))
                            store12(w, k_row + NX, j, mr)
                    for j in range(B):  # rarely taken: the first time of each event
                        new = np.int64(w[at(ev_row, j)]) & ~seen[j]
                        if stat[j] == RUNNING and new != 0:
                            g = blk * B + j
                            for e in range(N_EVENTS):
                                if new & (1 << e):
                                    event_t[g, e] = t
                                    for i in range(NX):
                                        event_x[g, e, i] = w[at(x_row + i, j)]
                            seen[j] |= new
                if n == next_rec:
                    rec = n // every
                    next_rec += every
                    for j in range(B):
                        g = blk * B + j
                        y = lane_inputs(w, x_row, j)
                        mem = lane_inputs(w, x_row + NX, j)
                        u = lane_command(w, hu_row, j)
                        a = actuate(u, lane_coefficients(w, c_row, j))
                        for i in range(NX):
                            rec_x[g, rec, i] = y[i]
                        if n_memory > 0:  # else the caller's zero-filled pages stay untouched
                            for i in range(NM):
                                rec_m[g, rec, i] = mem[i]
                        for i in range(4):
                            rec_u[g, rec, i] = a[i]
                            rec_w[g, rec, i] = a[4 + i]
                        rec_u[g, rec, 4] = u[4]
                        rec_u[g, rec, 5] = u[5]
                if n == n_steps:
                    break
                for s in range(stages):
                    copy_rows(w, y_row + s * NA, x_row, n_int)
                for s in range(stages):
                    # (n + c) dt, not t + c dt: the last stage's time then equals the next step's
                    # t exactly, and repeated stage times hit the reference cache.
                    ts = (n + c_tab[s]) * dt
                    # The lane loop reads the stage input from fixed rows: with every offset a
                    # compile-time constant, LLVM proves loads and stores disjoint and vectorises.
                    copy_rows(w, cur_row, y_row + s * NA, n_int)
                    if ts != ref_time:
                        reference_at(ts, ref_table, ref_counts, ref)
                        lane_disturbances(w, ts, dist_terms, d_row, dl_row)
                        ref_time = ts
                    if s == 0 and commanded:
                        pass  # stage 0's derivative came with the command
                    elif hold > 0 or s == 0:
                        # Held command: sampled mode, or a stage at t_n.
                        for j in range(B):
                            y = lane_inputs(w, cur_row, j)
                            u = lane_command(w, hu_row, j)
                            f = state_derivative(y, u, lane_coefficients(w, c_row, j))
                            store12(w, k_row, j, add_disturbance(f, lane_command(w, d_row, j)))
                            store12(w, k_row + NX, j, lane_inputs(w, hm_row, j))
                    elif has_noise:
                        rt = as_tuple18(ref)
                        for j in range(B):
                            y = lane_inputs(w, cur_row, j)
                            mem = lane_inputs(w, cur_row + NX, j)
                            u, mr = control(ts, measured(y, w, nz_row, j), rt, gains, mem)
                            f = state_derivative(y, u, lane_coefficients(w, c_row, j))
                            store12(w, k_row, j, add_disturbance(f, lane_command(w, d_row, j)))
                            store12(w, k_row + NX, j, mr)
                    else:
                        # Without noise the law sees the very values the model does, so LLVM
                        # computes shared terms (the sin/cos of the angles) once for both.
                        rt = as_tuple18(ref)
                        for j in range(B):
                            y = lane_inputs(w, cur_row, j)
                            mem = lane_inputs(w, cur_row + NX, j)
                            u, mr = control(ts, y, rt, gains, mem)
                            f = state_derivative(y, u, lane_coefficients(w, c_row, j))
                            store12(w, k_row, j, add_disturbance(f, lane_command(w, d_row, j)))
                            store12(w, k_row + NX, j, mr)
                    for r in range(s + 1, stages):
                        a_rs = dt * a_tab[r, s]
                        if a_rs != 0.0:
                            axpy_rows(w, y_row + r * NA, k_row, n_int, a_rs)
                    axpy_rows(w, x_row, k_row, n_int, dt * b_tab[s])
                # A vectorised pass flags lanes that need attention: NaN when a value is not
                # finite (x * 0 is NaN exactly then), 1 when the tilt left the envelope, 2 when
                # a plant state ran away beyond `runaway`. The scalar pass below only branches.
                for j in range(B):
                    probe = 0.0
                    for r in range(n_int):
                        probe += w[at(x_row + r, j)] * 0.0
                    largest = 0.0
                    for r in range(NX):
                        largest = max(largest, abs(w[at(x_row + r, j)]))
                    tilt = max(abs(w[at(x_row, j)]), abs(w[at(x_row + 2, j)]))
                    w[at(flag_row, j)] = (
                        (1.0 if tilt >= bound else 0.0)
                        + (2.0 if largest > runaway else 0.0)
                        + probe
                    )
                for j in range(B):
                    flag = w[at(flag_row, j)]
                    if stat[j] == RUNNING and flag != 0.0:
                        if flag != flag:  # NaN: not finite
                            stat[j] = DIVERGED
                        else:
                            stat[j] = UNSTABLE if flag >= 2.0 else LEFT_ENVELOPE
                        g = blk * B + j
                        t_end[g] = t
                        for i in range(NX):
                            x_end[g, i] = w[at(y_row + i, j)]
                    if stat[j] != RUNNING:
                        for r in range(NA):
                            w[at(x_row + r, j)] = w[at(y_row + r, j)]
            for j in range(B):
                g = blk * B + j
                if stat[j] == RUNNING:
                    stat[j] = COMPLETED
                    t_end[g] = n_steps * dt
                    for i in range(NX):
                        x_end[g, i] = w[(x_row + i) * B + j]
                status[g] = stat[j]
                events[g] = seen[j]

    return run


# 16 lanes: the work buffer (~30 KB) stays in L1; measured 11 % faster than 64 lanes for
# SMC-BS and LQR batches (benchmarks/controllers.py), 8 lanes no faster than 16.
BLOCK = 16
single_kernel = make_kernel(1)
batch_kernel = make_kernel(BLOCK)
