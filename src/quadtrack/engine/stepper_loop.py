"""The stepper's compiled passes: vehicles advanced a number of steps with their commands held.

:class:`quadtrack.engine.stepper.Stepper` keeps one work buffer per block of ``B`` vehicles
(the loop's layout, :mod:`quadtrack.engine.rows`) from one call to the next, and each call runs
the passes of :func:`quadtrack.engine.kernel.loop`'s sampled mode on it: the command pass
(:func:`~quadtrack.engine.steps.sampled_command`) and the held step
(:func:`~quadtrack.engine.steps.held_step`) with the plant and integrator the loop uses, then
the loop's own ends and advance. The physics is therefore the code ``simulate`` runs, not a
copy of it. In wind or a disturbance, each step's stage rows hold the wind and the
disturbance at each vehicle's own stage times (:func:`~quadtrack.engine.steps.lane_air_rows`,
:func:`~quadtrack.engine.steps.lane_disturbance_rows`: the vehicles of a block are reset apart,
where ``simulate``'s runs of a block share one clock), which the step reads as ``simulate``'s
does.

What the command pass runs in place of a control law is a *command level*
(:data:`LEVELS`): the command of each vehicle is written to the law-memory rows (which a
sampled pass without memory never integrates), and a command law reads it back:

- ``"inputs"``: ``(U1, U2, U3, U4)`` [N, N, N, N m], applied as given;
- ``"rotor-speeds"``: ``(Omega1 .. Omega4)`` [rad/s], mixed into ``U`` with the vehicle's own
  ``b`` and ``d`` (the mixer of :func:`quadtrack.kernels.model.rotor_squares`, forwards);
- ``"ctbr"``: collective thrust ``U1`` [N] and body rates ``(p, q, r)`` [rad/s], tracked by
  the rate loop :func:`rate_loop`, which runs at every integration step.

Every function a pass receives is a global of a generated entry point (:func:`entry_point`),
compiled under a name of its own, so that numba's on-disk cache finds it again (the reason is
in :mod:`quadtrack.engine.kernel`).
"""

from __future__ import annotations

import types
from typing import Any

import numpy as np

from quadtrack.codes import N_EVENTS, RUNNING
from quadtrack.engine.kernel import _advance, _end_failed_lanes, off, on
from quadtrack.engine.rows import C_ROW, EV_ROW, HA_ROW, NA, NP, NX, X_ROW, YM_ROW
from quadtrack.engine.steps import (
    flat_air,
    held_step,
    lane_air,
    lane_air_rows,
    lane_disturbance_rows,
    sampled_command,
)
from quadtrack.kernels import entry, internal, passing
from quadtrack.kernels.lanes import at, lane27
from quadtrack.kernels.model import vehicle_tuple
from quadtrack.kernels.plants import NAMES
from quadtrack.kernels.trig import sincos
from quadtrack.layout import C_B, C_D, ZERO_MEMORY

CMD_ROW = X_ROW + NP  # the law-memory rows: here they hold each vehicle's command
ZERO_TIMES = (0.0, 0.0, 0.0, 0.0)  # stage times: only a continuous law reads them
ZERO_REF = (0.0,) * 18
ZERO_REFS = (ZERO_REF, ZERO_REF, ZERO_REF, ZERO_REF)


# ---- command levels -----------------------------------------------------------------------


@internal
def held_inputs(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The command law of the ``inputs`` and ``rotor-speeds`` levels: ``U1 .. U4`` as written."""
    return (memory[0], memory[1], memory[2], memory[3], 0.0, 0.0), ZERO_MEMORY


@internal
def rate_loop(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The ``ctbr`` level's inner loop: thrust ``memory[0]`` [N] and the body rates
    ``memory[1:4]`` [rad/s] it is asked for, as ``U1 .. U4``.

    Body rates from the measured Euler angles and rates ``x`` (eq. 5 order),
    ``p = dphi - sin(theta) dpsi``, ``q = cos(phi) dtheta + sin(phi) cos(theta) dpsi``,
    ``r = -sin(phi) dtheta + cos(phi) cos(theta) dpsi``; torque
    ``tau = I k (omega_c - omega) + omega x (I omega)``, so that on a rigid body without drag,
    rotor inertia or motor lag each rate follows its command at first order,
    ``d omega / dt = k (omega_c - omega)``. ``gains`` is ``(k_p, k_q, k_r [1/s], Ix, Iy, Iz
    [kg m^2], 1/l [1/m])``; ``U2 = tau_x / l``, ``U3 = tau_y / l``, ``U4 = tau_z``.
    """
    k_p, k_q, k_r, ix, iy, iz, inv_l = (
        gains[0], gains[1], gains[2], gains[3], gains[4], gains[5], gains[6],
    )  # fmt: skip
    s_phi, c_phi = sincos(x[0])
    s_theta, c_theta = sincos(x[2])
    p = x[1] - s_theta * x[5]
    q = c_phi * x[3] + s_phi * c_theta * x[5]
    r = -s_phi * x[3] + c_phi * c_theta * x[5]
    tau_x = ix * k_p * (memory[1] - p) + (iz - iy) * q * r
    tau_y = iy * k_q * (memory[2] - q) + (ix - iz) * r * p
    tau_z = iz * k_r * (memory[3] - r) + (iy - ix) * p * q
    return (memory[0], tau_x * inv_l, tau_y * inv_l, tau_z, 0.0, 0.0), ZERO_MEMORY


@internal
def as_given(v, c):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """A command the command law reads as it is."""
    return v


@internal
def mixed(v, c):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Rotor speeds ``v`` [rad/s] as ``U1 .. U4`` of vehicle ``c``: ``U1 = b sum(W)``,
    ``U2 = b (W4 - W2)``, ``U3 = b (W3 - W1)``, ``U4 = d (W1 - W2 + W3 - W4)``, ``W = Omega²``."""
    w1, w2, w3, w4 = v[0] * v[0], v[1] * v[1], v[2] * v[2], v[3] * v[3]
    b, d = c[C_B], c[C_D]
    return (b * (w1 + w2 + w3 + w4), b * (w4 - w2), b * (w3 - w1), d * (w1 - w2 + w3 - w4))


# level -> (command law, how a command becomes what it reads, whether it runs every step)
LEVELS = {
    "inputs": (held_inputs, as_given, off),
    "rotor-speeds": (held_inputs, mixed, off),
    "ctbr": (rate_loop, as_given, on),
}


# ---- the passes ---------------------------------------------------------------------------


@passing
def _write_commands(convert, own_vehicles, w, B, base, commands, shared):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    for j in range(B):
        c = lane27(w, C_ROW, j, B) if own_vehicles() else shared
        v = commands[base + j]
        u = convert((v[0], v[1], v[2], v[3]), c)
        for i in range(4):
            w[at(CMD_ROW + i, j, B)] = u[i]


@passing
def _note_events(plant, w, B, base, dt, stat, seen, steps, event_t, event_x):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Time and measured state of each event a running vehicle meets for the first time (its
    own time: vehicles of a block are reset apart)."""
    for j in range(B):
        g = base + j
        new = np.int64(w[at(EV_ROW, j, B)]) & ~seen[g]
        if stat[j] == RUNNING and new != 0:
            ym = plant.recall(w, X_ROW, YM_ROW, j, B)
            for e in range(N_EVENTS):
                if new & (1 << e):
                    event_t[g, e] = steps[g] * dt
                    for i in range(NX):
                        event_x[g, e, i] = ym[i]
            seen[g] |= new


@passing
def _command(law, plant, own_vehicles, w, B, base, gains, shared, sensors, dt, books):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The command pass of sampled control, with the command law, and its events noted."""
    stat, seen, steps, event_t, event_x = books
    sampled_command(law, plant, off, own_vehicles, w, B, 0.0, ZERO_REF, gains, shared, sensors)
    _note_events(plant, w, B, base, dt, stat, seen, steps, event_t, event_x)


@passing
def _publish(plant, windy, w, B, base, steps, dt, air, published):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Copy each vehicle's measured state and what its rotors realise out of the block, so that
    Python reads them without gathering lanes, and the wind at each vehicle's time (that its
    next step starts in: what ``simulate`` records at that time), from :func:`flat_air`'s
    tables ``air``."""
    measured, actuated, airs = published
    for j in range(B):
        g = base + j
        ym = plant.recall(w, X_ROW, YM_ROW, j, B)
        for i in range(NX):
            measured[g, i] = ym[i]
        for i in range(NA):
            actuated[g, i] = w[at(HA_ROW + i, j, B)]
    if windy():
        steady, lanes, gusts, table, samples, inv_step = air
        for j in range(B):
            g = base + j
            a = lane_air(steps[g] * dt, g, lanes, steady, gusts, table, samples, inv_step)
            for i in range(3):
                airs[g, i] = a[i]


# ---- entry points -------------------------------------------------------------------------
# The functions a pass runs are globals of its entry point, set by entry_point; the entry points
# are these two functions themselves, not wrappers of a layer (numba optimises every function
# it compiles, so a wrapped one was optimised twice).
_UNSET: Any = None  # each is set by entry_point
LAW = CONVERT = EVERY_STEP = PLANT = INTEGRATOR = OWN_VEHICLES = DISTURBED = WINDY = _UNSET
LANES = _UNSET


def _step(vehicles, commands, control, forces, buffers, first_block, last_block):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Advance blocks ``[first_block, last_block)`` by ``substeps`` steps, commands held.

    ``forces`` is ``(wind, gusts, turbulence, inv_step, nodes, trig, terms)``: the wind tables
    of :func:`~quadtrack.engine.steps.air_rows` over every vehicle, the integrator's stage
    nodes, padded to ``MAX_STAGES`` as ``simulate`` pads them, and the disturbance's sines at
    every stage of every step and its terms (:func:`~quadtrack.engine.steps.disturbance_rows`).
    """
    # One name per statement: a tuple of them would type the functions as first-class values.
    law = LAW
    convert = CONVERT
    every_step = EVERY_STEP
    plant = PLANT
    integrator = INTEGRATOR
    own_vehicles = OWN_VEHICLES
    disturbed = DISTURBED
    windy = WINDY
    B = LANES
    substeps, dt, bound, runaway, ground, width, gains = control
    tables, nodes, trig, terms = flat_air(*forces[:4]), forces[4], forces[5], forces[6]
    work, status, seen, steps, event_t, event_x, t_end, x_end, published = buffers
    shared = vehicle_tuple(vehicles[:, 0])
    sensors = (np.zeros(NX * B), 0, np.zeros(B, dtype=np.int64), 0)  # no delay: one slot
    for blk in range(first_block, last_block):
        base = blk * B
        w = work[blk]
        stat = status[base : base + B]
        books = (stat, seen, steps, event_t, event_x)
        _write_commands(convert, own_vehicles, w, B, base, commands, shared)
        if substeps == 0:  # the command applied, nothing integrated
            _command(law, plant, own_vehicles, w, B, base, gains, shared, sensors, dt, books)
        for s in range(substeps):
            if s == 0 or every_step():
                _command(law, plant, own_vehicles, w, B, base, gains, shared, sensors, dt, books)
            if disturbed():
                lane_disturbance_rows(w, B, base, steps, trig, terms)
            if windy():
                lane_air_rows(w, B, base, steps, nodes, dt, tables)
            held_step(
                law, plant, integrator, off, off, own_vehicles, disturbed, windy, w, B, ZERO_TIMES,
                ZERO_REFS, gains, shared, dt, bound, runaway, ground,
            )  # fmt: skip
            _end_failed_lanes(plant, w, B, base, 0.0, stat, t_end, x_end, runaway)
            _advance(plant, off, w, B, stat, width)
            for j in range(B):
                steps[base + j] += 1 if stat[j] == RUNNING else 0
        _publish(plant, windy, w, B, base, steps, dt, tables, published)


def _reset(work, mask, states, clock, published, first_block, last_block):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Load ``states[g]`` (plant states) into every vehicle ``g`` with ``mask[g]``, and what
    it measures, as the loop loads a block. ``clock`` is ``(steps, dt, forces)``, the
    vehicles' times and what acts on them (:func:`_step`)."""
    plant = PLANT
    windy = WINDY
    B = LANES
    steps, dt, forces = clock
    air = flat_air(*forces[:4])
    for blk in range(first_block, last_block):
        base = blk * B
        if not mask[base : base + B].any():
            continue
        w = work[blk]
        for j in range(B):
            if mask[base + j]:
                for r in range(states.shape[1]):
                    w[at(X_ROW + r, j, B)] = states[base + j, r]
        for j in range(B):
            ym = plant.measure(plant.state(w, X_ROW, j, B))
            if mask[base + j]:
                plant.keep(w, YM_ROW, j, B, ym)
        _publish(plant, windy, w, B, base, steps, dt, air, published)


_ENTRIES: dict[tuple[Any, ...], Any] = {}


def entry_point(
    what: str,
    level: str,
    plant: Any,
    integrator: Any,
    *,
    lanes: int,
    own_vehicles: bool,
    disturbed: bool = False,
    windy: bool = False,
) -> Any:
    """The compiled ``"step"`` entry ``(vehicles, commands, control, forces, buffers,
    first_block, last_block)`` or ``"reset"`` entry ``(work, mask, states, clock, published,
    first_block, last_block)`` for these choices, under a name made of them all (its own
    cache entry)."""
    # A reset is the same for every level, integrator and vehicle.
    key: tuple[Any, ...] = (
        (what, level, plant, integrator, own_vehicles, disturbed, windy, lanes)
        if what == "step"
        else (what, plant, windy, lanes)
    )  # fmt: skip
    if key not in _ENTRIES:
        law, convert, every_step = LEVELS[level]
        chosen = {
            "LAW": law, "CONVERT": convert, "EVERY_STEP": every_step, "PLANT": plant,
            "INTEGRATOR": integrator, "OWN_VEHICLES": on if own_vehicles else off,
            "DISTURBED": on if disturbed else off, "WINDY": on if windy else off,
            "LANES": lanes,
        }  # fmt: skip
        source: Any = _step
        air = "w" if windy else "_"
        if what == "step":
            name = (
                f"stepper__{level.replace('-', '_')}__{NAMES[plant]}__{integrator.__name__}__"
                f"{'v' if own_vehicles else '_'}{'d' if disturbed else '_'}{air}__{lanes}"
            )
        else:
            source = _reset
            name = f"stepper_reset__{NAMES[plant]}__{air}__{lanes}"
        function = types.FunctionType(source.__code__, {**source.__globals__, **chosen}, name)
        function.__qualname__ = name
        _ENTRIES[key] = entry(function)
    return _ENTRIES[key]
