"""The plants the engine integrates, each as the set of compiled functions its loop calls.

A :class:`Plant` tells the loop everything that depends on what is simulated: the state's
derivative, where a disturbance acts, what a controller measures, how a step's state is kept on
its manifold and put back on the ground, which plant events a state raises, and how a lane's
state is loaded from the work buffer (which fixes its width). The loop receives one of these tuples and is compiled for it,
so the Euler plant pays nothing for the rigid body's extra work.
"""

from __future__ import annotations

from typing import NamedTuple

from quadtrack.kernels import inline, internal, model, rigid_body
from quadtrack.kernels.lanes import lane12, lane18, store

# Functions are imported by name, never used as module attributes: the engine's Python twin
# (quadtrack.engine.kernel.python_twin) replaces compiled globals by name.


class Plant(NamedTuple):
    """Compiled functions of one plant (all called from compiled code only)."""

    derivative: object  # (state, command, vehicle) -> (d state/dt, realised inputs and speeds)
    disturb: object  # (d state/dt, six disturbance accelerations) -> d state/dt
    measure: object  # state -> the 12 states in eq. (5) order a controller sees
    settle: object  # state after a step -> (the same on its manifold, what it measures)
    events: object  # state -> plant event bits (quadtrack.codes)
    state: object  # (work buffer, row, lane, lanes) -> the lane's state tuple
    # What a state measures is computed once, when the state is made (`settle`): the loop keeps
    # it in the work buffer (buffer, measured row, lane, lanes, measured) and recalls it
    # (buffer, state row, measured row, lane, lanes). The Euler plant keeps nothing: its state
    # is its measurement.
    keep: object
    recall: object
    # (state, what it measures, ground height) -> both put back on the ground where they are
    # below it: z = height, dz = max(dz, 0) (quadtrack.ground); the same values elsewhere.
    rest: object


@internal
def same(y):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The Euler plant's state is what a controller measures."""
    return y


@internal
def settled(y):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The Euler plant needs no settling, and measures its state."""
    return y, y


@internal
def no_events(y):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    return 0


@internal
def keep_nothing(w, row, j, B, ym):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The Euler plant's measurement is its state: nothing to keep."""


@internal
def recall_state(w, state_row, measured_row, j, B):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The Euler plant's measurement: its state."""
    return lane12(w, state_row, j, B)


@internal
def keep_measured(w, row, j, B, ym):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    store(w, row, j, B, ym)


@internal
def recall_measured(w, state_row, measured_row, j, B):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    return lane12(w, measured_row, j, B)


@internal
def euler_rest(y, ym, height):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The Euler state ``y`` (eq. 5 order: ``z`` at 6, ``dz`` at 7) on the ground at
    ``height`` where it is below it; it is also what it measures."""
    below = y[6] < height
    z = height if below else y[6]
    dz = max(y[7], 0.0) if below else y[7]
    x = (y[0], y[1], y[2], y[3], y[4], y[5], z, dz, y[8], y[9], y[10], y[11])
    return x, x


@inline
def euler_disturb(f, d):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Disturbance accelerations on the acceleration rows of eq. (5)."""
    return (
        f[0], f[1] + d[0], f[2], f[3] + d[1], f[4], f[5] + d[2],
        f[6], f[7] + d[3], f[8], f[9] + d[4], f[10], f[11] + d[5],
    )  # fmt: skip


def _euler(derivative: object) -> Plant:
    return Plant(
        derivative, euler_disturb, same, settled, no_events, lane12, keep_nothing,
        recall_state, euler_rest,
    )  # fmt: skip


def _rigid(derivative: object) -> Plant:
    rb = rigid_body
    return Plant(
        derivative, rb.disturb, rb.measure, rb.settle, rb.events, lane18, keep_measured,
        recall_measured, rb.rest,
    )  # fmt: skip


# (plant, model variant) -> Plant; the rigid body has the coupled variant only. Rotor limits are
# the vehicle's run-time flag (quadtrack.layout.C_LIMITED), not a plant of their own.
PLANTS = {
    ("euler", "coupled"): _euler(model.coupled),
    ("euler", "paper-literal"): _euler(model.literal),
    ("rigid-body", "coupled"): _rigid(rigid_body.derivative),
}
NAMES = {plant: f"{name}_{variant}".replace("-", "_") for (name, variant), plant in PLANTS.items()}
