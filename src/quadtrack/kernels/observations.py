"""What a reinforcement-learning environment computes per vehicle and step, compiled.

:mod:`quadtrack.gym.envs` turns each vehicle's measured state into its observation and reward,
and each normalised action into a collective-thrust-and-body-rate command, for thousands of
vehicles per step; one compiled pass each keeps that a small part of the step
(``benchmarks/gym.py``).
"""

from __future__ import annotations

import math

from quadtrack.kernels import entry
from quadtrack.kernels.trig import sincos


@entry
def ctbr_commands(actions, scale, commands, nan):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """``commands[n]`` = collective thrust [N] and body rates [rad/s] of the normalised
    ``actions[n]``, clipped to [-1, 1] (a NaN entry counts as 0, and ``nan[n]`` is set).

    ``scale`` is ``(m g [N], thrust_to_weight, max rate of p and q, max rate of r [rad/s])``:
    thrust ``m g (1 + a0)`` for ``a0 < 0``, ``m g (1 + a0 (thrust_to_weight - 1))`` above.
    """
    weight, t2w, rate_pq, rate_r = scale
    for n in range(actions.shape[0]):
        bad = False
        for i in range(4):  # in place: no per-vehicle list, which numba would allocate
            v = actions[n, i]
            bad = bad or v != v
            actions[n, i] = 0.0 if v != v else min(max(v, -1.0), 1.0)
        nan[n] = bad
        thrust = actions[n, 0]
        gain = t2w - 1.0 if thrust > 0.0 else 1.0
        commands[n, 0] = weight * (1.0 + thrust * gain)
        commands[n, 1] = actions[n, 1] * rate_pq
        commands[n, 2] = actions[n, 2] * rate_pq
        commands[n, 3] = actions[n, 3] * rate_r


@entry
def hover_observations(x, target, velocity, actions, weights, obs, reward, distance):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Observation, reward and distance to ``target[n]`` of each measured state ``x[n]``
    (eq. 5), the target moving at ``velocity[n]``.

    ``obs[n, :13]``: position error (3) [m], velocity error (3) [m/s], roll, pitch [rad], sin
    and cos of yaw, body rates ``p = dphi - sin(theta) dpsi``, ``q = cos(phi) dtheta + sin(phi) cos(theta)
    dpsi``, ``r = cos(phi) cos(theta) dpsi - sin(phi) dtheta`` [rad/s]. ``weights`` is
    ``(alive, position, velocity, rate, effort)``: ``reward[n] = alive - position |e| -
    velocity |v| - rate |omega| - effort |a|`` (:class:`quadtrack.gym.tasks.Reward`).
    """
    alive, w_p, w_v, w_w, w_a = weights
    for n in range(x.shape[0]):
        s = x[n]
        ex, ey, ez = s[8] - target[n, 0], s[10] - target[n, 1], s[6] - target[n, 2]
        vx, vy, vz = s[9] - velocity[n, 0], s[11] - velocity[n, 1], s[7] - velocity[n, 2]
        s_phi, c_phi = sincos(s[0])
        s_theta, c_theta = sincos(s[2])
        s_psi, c_psi = sincos(s[4])
        turn = c_theta * s[5]
        p = s[1] - s_theta * s[5]
        q = c_phi * s[3] + s_phi * turn
        r = c_phi * turn - s_phi * s[3]
        row = (ex, ey, ez, vx, vy, vz, s[0], s[2], s_psi, c_psi, p, q, r)
        for i in range(13):
            obs[n, i] = row[i]
        a = actions[n]
        d = math.sqrt(ex * ex + ey * ey + ez * ez)
        speed = math.sqrt(vx * vx + vy * vy + vz * vz)
        spin = math.sqrt(p * p + q * q + r * r)
        effort = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + a[3] * a[3])
        distance[n] = d
        reward[n] = alive - w_p * d - w_v * speed - w_w * spin - w_a * effort
