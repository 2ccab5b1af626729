"""The compiled simulation loop, shared by single runs and batches, and its entry points.

Its pieces live beside it: the work buffer's rows (:mod:`quadtrack.engine.rows`), one
integration step of one lane (:mod:`quadtrack.engine.integrators`) and one step of a block of
lanes in each control mode (:mod:`quadtrack.engine.steps`).

Runs (vehicles) are processed in blocks of ``B`` lanes held in structure-of-arrays layout in one
work buffer (row ``r`` of lane ``j`` at ``w[r * B + j]``). ``B`` is a compile-time constant (one
entry point per block size, :func:`loop`'s ``lanes``: 1 for a single run,
:data:`~quadtrack.codes.BLOCK` for a batch), so LLVM vectorises every loop over lanes; the model and
the laws are free of libm calls (:mod:`quadtrack.kernels.trig`) and their few branches (the
vehicle's rotor-limit flag, a law's switches) are if-converted to selects, so those loops run
four vehicles per AVX2 instruction.

Each lane's whole Runge-Kutta step is one call of an integrator (:func:`rk4`, :func:`rk2`,
:func:`euler`) whose stage values are tuples, so they live in registers: per lane and step the
loop loads the state, the vehicle and the held inputs once and stores the new state once.

What a loop is compiled for is fixed by its function arguments, since numba specialises a
function for every function it receives: the law, the plant (a tuple of functions: the Euler
model in its variants or the rigid body; :data:`quadtrack.kernels.plants.PLANTS`), the
integrator, and five switches, each :func:`on` or :func:`off`: whether the law's memory is
integrated, whether the law sees measurement noise, whether every run has its own vehicle (else
one vehicle's coefficients are loop constants), whether there are disturbances, and whether
there is wind (else the air is still, a constant the compiler folds away).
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
5. every lane is checked: a non-finite state ends it as controller-NaN where a command the
   law returned for the step was not finite (the held command in sampled mode; in continuous
   mode the law is called again at the failed step's stage times, :func:`replay_stages`),
   else as diverged; a state below the ground moving faster than its safe speed as crashed
   (:mod:`quadtrack.ground`; one below it at a safe speed is put back on it), ``|phi|`` or
   ``|theta|`` at or beyond the envelope bound as left-envelope, any plant state beyond
   ``runaway`` in magnitude as unstable. A finished lane keeps its last good state and never
   touches the others.
"""

from __future__ import annotations

import hashlib
import re
import types
from typing import Any

import numpy as np

from quadtrack.codes import (
    COMPLETED,
    CONTROLLER_NAN,
    CRASHED,
    DIVERGED,
    LEFT_ENVELOPE,
    N_EVENTS,
    RUNNING,
    UNSTABLE,
)
from quadtrack.engine.integrators import INTEGRATORS
from quadtrack.engine.rows import (
    AIR_ROW,
    C_ROW,
    CF_ROW,
    D_ROW,
    DL_ROW,
    EV_ROW,
    FLAG_ROW,
    HA_ROW,
    HU_ROW,
    NC,
    NM,
    NP,
    NX,
    NZ_ROW,
    X_ROW,
    XN_ROW,
    YM_ROW,
    YMN_ROW,
)
from quadtrack.engine.steps import (
    CONTROL_MODES,
    air_rows,
    disturbance_rows,
    flat_air,
    gust_windows,
    replay_stages,
    tuple18,
)
from quadtrack.kernels import entry, internal, passing
from quadtrack.kernels.lanes import at
from quadtrack.kernels.model import vehicle_tuple
from quadtrack.kernels.plants import NAMES, Plant

__all__ = ["CONTROL_MODES", "INTEGRATORS", "cache_statistics", "loop", "python_twin"]


@internal
def on():  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """A compile-time switch that is on."""
    return True


@internal
def off():  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """A compile-time switch that is off."""
    return False


# ---- the loop -----------------------------------------------------------------------------


@passing
def _load_block(plant, own_vehicles, w, x0, m0, coef, dist_lanes, base, B):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Fill a block's work buffer: initial states, memory and what they measure, the lanes'
    own vehicles and disturbance coefficients."""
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


@passing
def _note_events(plant, w, B, base, t, stat, seen, event_t, event_x):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Time and measured state of each event a running lane meets for the first time."""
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


@passing
def _record(plant, memory, w, B, base, rec, recorded):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Write sample ``rec`` of every lane: the measured state, the plant's own state where it
    has one, the law's memory where it has one, the realised inputs, rotor speeds and the
    thrust-direction commands, and the wind where there is one."""
    rec_x, rec_u, rec_w, rec_m, rec_p, rec_a = recorded
    for j in range(B):
        g = base + j
        ym = plant.recall(w, X_ROW, YM_ROW, j, B)
        for i in range(NX):
            rec_x[g, rec, i] = ym[i]
        for i in range(rec_p.shape[2]):
            rec_p[g, rec, i] = w[at(X_ROW + i, j, B)]
        for i in range(rec_a.shape[2]):  # stage 0's: the wind at the sample's time
            rec_a[g, rec, i] = w[at(AIR_ROW + i, j, B)]
        if memory():  # else the caller's zero-filled pages stay untouched
            for i in range(NM):
                rec_m[g, rec, i] = w[at(X_ROW + NP + i, j, B)]
        for i in range(4):
            rec_u[g, rec, i] = w[at(HA_ROW + i, j, B)]
            rec_w[g, rec, i] = w[at(HA_ROW + 4 + i, j, B)]
        rec_u[g, rec, 4] = w[at(HU_ROW + 4, j, B)]
        rec_u[g, rec, 5] = w[at(HU_ROW + 5, j, B)]


@passing
def _end_failed_lanes(plant, w, B, base, t, stat, t_end, x_end, runaway):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """End each running lane whose next state is unhealthy (``FLAG_ROW``): not finite, crashed
    (below the ground too fast), unstable (ran away) or out of the envelope, the first that
    applies, at its last good state.

    A next state that is not finite is the law's doing (``CONTROLLER_NAN``) where a command
    the law returned for the step was not finite (``CF_ROW``) and the state it started from
    was inside ``runaway``; else the plant diverged. (From beyond ``runaway``, as a first
    state may be, the plant itself can overflow and the law then sees no finite state.)
    """
    for j in range(B):
        flag = w[at(FLAG_ROW, j, B)]
        if stat[j] == RUNNING and flag != 0.0:
            g = base + j
            t_end[g] = t
            ym = plant.recall(w, X_ROW, YM_ROW, j, B)
            largest = 0.0
            for i in range(NX):
                x_end[g, i] = ym[i]
                largest = max(largest, abs(ym[i]))
            if flag != flag:  # NaN: not finite
                unfit = w[at(CF_ROW, j, B)]
                law_nan = unfit != unfit and largest <= runaway
                stat[j] = CONTROLLER_NAN if law_nan else DIVERGED
            elif flag >= 4.0:
                stat[j] = CRASHED
            else:
                stat[j] = UNSTABLE if flag >= 2.0 else LEFT_ENVELOPE


@passing
def _advance(plant, memory, w, B, stat, width):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Make the next state the current one for the running lanes (a finished lane keeps its
    last good state), and every lane's next measurement its current one."""
    for r in range(width):
        for j in range(B):
            o = at(X_ROW + r, j, B)
            w[o] = w[at(XN_ROW + r, j, B)] if stat[j] == RUNNING else w[o]
    if memory():
        for r in range(NM):
            for j in range(B):
                o = at(X_ROW + NP + r, j, B)
                w[o] = w[at(XN_ROW + NP + r, j, B)] if stat[j] == RUNNING else w[o]
    # A finished lane keeps the measurement of its last good state too: the stepper publishes
    # it (on the Euler plant, which keeps none, the state is the measurement).
    for j in range(B):
        ahead = plant.recall(w, XN_ROW, YMN_ROW, j, B)
        kept = plant.recall(w, X_ROW, YM_ROW, j, B)
        plant.keep(w, YM_ROW, j, B, ahead if stat[j] == RUNNING else kept)


@passing
def _finish_block(plant, w, B, base, t, stat, seen, ends):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Status, end time and end state of every lane, and the event bits each met."""
    status, t_end, x_end, events = ends
    for j in range(B):
        g = base + j
        if stat[j] == RUNNING:
            stat[j] = COMPLETED
            t_end[g] = t
            ym = plant.recall(w, X_ROW, YM_ROW, j, B)
            for i in range(NX):
                x_end[g, i] = ym[i]
        status[g] = stat[j]
        events[g] = seen[j]


# The functions a loop runs are globals of its entry point, not arguments: numba can reuse a
# cached function across processes only when its signature holds no function (it keys such an
# argument by the object, which is new in every process). :func:`loop` makes one entry point
# per combination from :func:`_simulate`, each compiled under a name of its own, hence its own
# cache index. The entry point is the loop itself, not a wrapper that calls it: numba optimises
# and compiles to machine code every function it compiles, callees included, so a loop called
# from a wrapper was optimised twice (a sixth of compiling a loop, measured).
_UNSET: Any = None  # each is filled in by `loop`
LAW = PLANT = INTEGRATOR = COMMAND_PASS = STEP_PASS = _UNSET
MEMORY = NOISY = OWN_VEHICLES = DISTURBED = WINDY = LANES = _UNSET


def _simulate(data, out, first_block, last_block):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Simulate blocks ``[first_block, last_block)`` of ``LANES`` lanes (module docstring) with
    the functions :func:`loop` put in this function's globals."""
    # One name per statement: a tuple of them would type the functions as first-class values.
    law = LAW
    plant = PLANT
    integrator = INTEGRATOR
    command_pass = COMMAND_PASS
    step_pass = STEP_PASS
    memory = MEMORY
    noisy = NOISY
    own_vehicles = OWN_VEHICLES
    disturbed = DISTURBED
    windy = WINDY
    B = LANES
    (
        x0, m0, coef, gains, ref_stages, dist_terms, dist_trig, dist_lanes, noise,
        n_steps, dt, hold, stage_times, bound, runaway, ground, every, delays, depth,
        wind, gusts, turbulence, inv_turbulence_step,
    ) = data  # fmt: skip
    rec_x, rec_u, rec_w, rec_m, rec_p, rec_a = out[:6]
    status, t_end, x_end, events, event_t, event_x = out[6:]
    recorded = (rec_x, rec_u, rec_w, rec_m, rec_p, rec_a)
    stages = stage_times.shape[1]
    shared = vehicle_tuple(coef[:, 0])  # the vehicle when runs share one
    rows = DL_ROW + dist_lanes.shape[0]
    air = flat_air(wind, gusts, turbulence, inv_turbulence_step)
    for blk in range(first_block, last_block):
        base = blk * B
        w = np.zeros(rows * B)
        ring = np.zeros(depth * NX * B)
        _load_block(plant, own_vehicles, w, x0, m0, coef, dist_lanes, base, B)
        windows = gust_windows(wind, gusts, base, B)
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
            refs = (tuple18(r[0]), tuple18(r[1]), tuple18(r[2]), tuple18(r[3]))
            commanded = hold > 0 and n % hold == 0
            if commanded or last:
                sensors = (ring, n // hold if hold > 0 else 0, delays, base)
                command_pass(
                    law, plant, noisy, own_vehicles, w, B, t, refs[0], gains, shared, sensors
                )
            if disturbed():
                for k in range(stages):
                    disturbance_rows(w, dist_trig[n, k], dist_terms, D_ROW + 6 * k, B)
            if windy():
                previous = stage_times[n - 1, stages - 1] if n > 0 else -1.0
                air_rows(w, ts, stages, air, windows, base, B, previous)
            # Also at the last step: in continuous mode its stage 0 is the command recorded at
            # the end; the state it integrates to is never used.
            step_pass(
                law, plant, integrator, memory, noisy, own_vehicles, disturbed, windy, w, B, ts,
                refs, gains, shared, dt, bound, runaway, ground,
            )  # fmt: skip
            if hold == 0 or commanded or last:
                _note_events(plant, w, B, base, t, stat, seen, event_t, event_x)
            if n == next_rec:
                _record(plant, memory, w, B, base, n // every, recorded)
                next_rec += every
            if last:
                break
            if hold == 0:  # continuous control: did the law break a step that failed?
                replay_stages(law, plant, noisy, w, B, stat, stage_times, ref_stages, n, gains)
            _end_failed_lanes(plant, w, B, base, t, stat, t_end, x_end, runaway)
            _advance(plant, memory, w, B, stat, x0.shape[0])
        _finish_block(plant, w, B, base, n_steps * dt, stat, seen, (status, t_end, x_end, events))


# ---- entry points -------------------------------------------------------------------------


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
    own_vehicles: bool, disturbed: bool, windy: bool = False, lanes: int,
) -> Any:  # fmt: skip
    """The entry point ``(data, out, first_block, last_block)`` of the loop for these choices.

    Compiled (on first call) with ``cache=True`` under a name made of every choice, so each
    combination has its own on-disk cache entry; a plain-Python ``law`` gets the loop's Python
    twin (:func:`python_twin`) instead.
    """
    key = (law, plant, integrator, mode, memory, noisy, own_vehicles, disturbed, windy, lanes)
    if key in _LOOPS:
        return _LOOPS[key]
    command_pass, step_pass = CONTROL_MODES[mode]
    switch = {True: on, False: off}
    compiled = hasattr(law, "py_func")
    chosen = {
        "LAW": law, "PLANT": plant, "INTEGRATOR": integrator, "COMMAND_PASS": command_pass,
        "STEP_PASS": step_pass, "MEMORY": switch[memory], "NOISY": switch[noisy],
        "OWN_VEHICLES": switch[own_vehicles], "DISTURBED": switch[disturbed],
        "WINDY": switch[windy], "LANES": lanes,
    }  # fmt: skip
    flags = "".join(k[0] if v else "_" for k, v in (("memory", memory), ("noisy", noisy),
                    ("vehicles", own_vehicles), ("disturbed", disturbed),
                    ("windy", windy)))  # fmt: skip
    name = (
        f"loop__{_identifier(law) if compiled else 'python'}__{NAMES[plant]}__"
        f"{integrator.__name__}__{mode}__{flags}__{lanes}"
    )
    source = _simulate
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
