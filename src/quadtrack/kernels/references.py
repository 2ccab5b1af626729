"""Reference signals (:mod:`quadtrack.references`), evaluated in compiled code."""

from __future__ import annotations

from quadtrack.kernels import entry, inline


@inline
def reference_at(t, table, counts, out):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Fill ``out[:18]`` with ``(value, rate, acceleration)`` of the six channels at ``t``."""
    for ch in range(6):
        value = table[ch, 0, 1]
        rate = 0.0
        accel = 0.0
        for k in range(counts[ch]):
            start = table[ch, k, 0]
            if t < start:
                break
            v0 = table[ch, k, 1]
            v1 = table[ch, k, 2]
            duration = table[ch, k, 3]
            shape = table[ch, k, 4]
            elapsed = t - start
            if shape == 0.0 or elapsed >= duration:
                value = v1
                rate = 0.0
                accel = 0.0
            elif shape == 1.0:
                value = v0 + (v1 - v0) * elapsed / duration
                rate = (v1 - v0) / duration
                accel = 0.0
            else:
                s = elapsed / duration
                delta = v1 - v0
                value = v0 + delta * s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
                rate = delta * s * s * (30.0 + s * (-60.0 + 30.0 * s)) / duration
                accel = delta * s * (60.0 + s * (-180.0 + 120.0 * s)) / (duration * duration)
        out[3 * ch] = value
        out[3 * ch + 1] = rate
        out[3 * ch + 2] = accel


@entry
def reference_rows(times, table, counts, out):  # type: ignore[no-untyped-def]  # pragma: no cover
    for n in range(times.size):
        reference_at(times[n], table, counts, out[n])
