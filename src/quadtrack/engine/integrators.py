"""One integration step of one lane: explicit Euler, explicit midpoint and classical Runge-Kutta.

Each scheme is hand-written with its stage values as tuples, so that they live in registers
(:mod:`quadtrack.engine.tableau` names the schemes and gives their stage times). A step
integrates the plant and the law's memory together; ``continuous`` (a compile-time constant)
says whether the law runs at every stage on what the stage's state measures, or the command
held over the step is applied.
"""

from __future__ import annotations

from quadtrack.kernels import passing
from quadtrack.kernels.lanes import axpy, rk4_sum


@passing
def _stage(law, plant, noisy, continuous, t, y, ym, m, ref, d, held):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Derivative of one stage: plant rates, memory rates, command and what the rotors realise.

    ``ym`` is what ``y`` measures (unused in sampled mode). ``held`` is what stays fixed over
    the step: ``(gains, vehicle, noise, held command, held memory rate)``. ``continuous`` is a
    compile-time constant: the law runs here on the measured state, else the held command is
    applied.
    """
    gains, c, nz, hu, hm = held
    if continuous:
        u, mr = law(t, axpy(ym, 1.0, nz) if noisy() else ym, ref, gains, m)
    else:
        u, mr = hu, hm
    disturbance, air = d
    f, a = plant.derivative(y, u, c, air)
    return plant.disturb(f, disturbance), mr, u, a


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
