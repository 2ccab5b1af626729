"""The campaign metrics of :mod:`quadtrack.metrics`, compiled: one pass per response."""

from __future__ import annotations

import numpy as np

from quadtrack.kernels import entry


@entry
def effort_rows(t, u, out):  # type: ignore[no-untyped-def]  # pragma: no cover
    for k in range(u.shape[0]):
        for c in range(u.shape[2]):
            total = 0.0
            for i in range(1, t.size):
                total += (t[i] - t[i - 1]) * (u[k, i, c] ** 2 + u[k, i - 1, c] ** 2) / 2.0
            out[k, c] = total


# One pass per response: a Monte Carlo chunk reduces its whole recording here. With the NumPy
# forms (a gathered copy per signal, a temporary per quantity) a campaign's metrics took 0.47 s
# for 2,000 runs of 1,001 samples, a ninth of their simulation; with these passes, 0.10 s.
@entry
def step_rows(t, y, y_initial, y_final, band, out):  # type: ignore[no-untyped-def]  # pragma: no cover
    n = t.size
    for k in range(y.shape[0]):
        change = y_final[k] - y_initial[k]
        size = abs(change)
        direction = np.sign(change)
        limit = band * size
        last_outside = -1
        furthest = -np.inf
        worst = 0.0
        iae = 0.0
        previous = 0.0
        for i in range(n):
            error = abs(y[k, i] - y_final[k])
            if error >= limit:
                last_outside = i
            furthest = max(furthest, direction * (y[k, i] - y_initial[k]))
            worst = max(worst, error)
            if i > 0:
                iae += (t[i] - t[i - 1]) * (error + previous) / 2.0
            previous = error
        settled_index = last_outside + 1
        out[k, 0] = 1.0 if settled_index < n else 0.0
        out[k, 1] = t[min(settled_index, n - 1)]
        out[k, 2] = max(0.0, (furthest - size) / size * 100.0)
        out[k, 3] = iae
        out[k, 4] = worst


# The error from a reference that changes in time (a signal with several segments) in the same
# single pass, summed as step_rows sums it: for a constant reference the two agree bit for bit.
@entry
def error_rows(t, y, reference, out):  # type: ignore[no-untyped-def]  # pragma: no cover
    for k in range(y.shape[0]):
        worst = 0.0
        iae = 0.0
        previous = 0.0
        for i in range(t.size):
            error = abs(y[k, i] - reference[i])
            worst = max(worst, error)
            if i > 0:
                iae += (t[i] - t[i - 1]) * (error + previous) / 2.0
            previous = error
        out[k, 0] = iae
        out[k, 1] = worst
