"""Dryden turbulence from its normal draws, compiled: each run's recursion in one pass.

The filters' coefficients come from :meth:`quadtrack.wind.Dryden.samples`, which derives them
(matrix exponentials, stationary covariances) and documents the processes; here they are only
stepped. In NumPy the recursion ran over all runs at once, an array operation per coefficient
and step, with the draws transposed to time-major before and the components scattered into the
table after: about 0.03 s for 4096 runs of 42 samples (0.08 s on a loaded machine). Run by
run, in registers, over the draws as they were drawn, it takes about 1 ms.
"""

from __future__ import annotations

from quadtrack.kernels import entry, inline


@inline
def _second_order_start(f, n1, n2):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The state drawn from the stationary distribution: its Cholesky factor ``f[0:3]``."""
    return f[0] * n1, f[1] * n1 + f[2] * n2


@inline
def _second_order_step(f, x1, x2, n1, n2):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """``x' = Phi x + L n``: ``Phi`` is ``f[3:7]`` row by row, ``L`` (lower) ``f[7:10]``."""
    return (
        f[3] * x1 + f[4] * x2 + f[7] * n1,
        f[5] * x1 + f[6] * x2 + f[8] * n1 + f[9] * n2,
    )


@entry
def dryden_rows(normals, first, cross, up, axes, out):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Each run's turbulence at the sample times, earth frame [m/s].

    Parameters
    ----------
    normals : ndarray, shape (n_runs, n, 5)
        Each run's standard normal draws: per sample, the along-wind process's one, then two
        for the cross-wind and two for the vertical process.
    first : ndarray, shape (3,)
        The along-wind first-order process: ``sigma`` [m/s], ``a`` and the step's gain
        ``sigma sqrt(1 - a^2)`` [m/s].
    cross, up : ndarray, shape (12,)
        The second-order processes: the start's Cholesky factor (3, lower, row by row),
        ``Phi`` (4), the step's Cholesky factor (3) and the output row ``c`` (2).
    axes : ndarray, shape (4,)
        The x and y components of the along-wind and of the cross-wind unit vectors.
    out : ndarray, shape (n_runs, n, 3)
        Filled: ``u e_u + v e_v`` in x and y, ``w`` up.
    """
    for r in range(normals.shape[0]):
        u = first[0] * normals[r, 0, 0]
        v1, v2 = _second_order_start(cross, normals[r, 0, 1], normals[r, 0, 2])
        w1, w2 = _second_order_start(up, normals[r, 0, 3], normals[r, 0, 4])
        for k in range(normals.shape[1]):
            if k > 0:
                u = first[1] * u + first[2] * normals[r, k, 0]
                v1, v2 = _second_order_step(cross, v1, v2, normals[r, k, 1], normals[r, k, 2])
                w1, w2 = _second_order_step(up, w1, w2, normals[r, k, 3], normals[r, k, 4])
            v = cross[10] * v1 + cross[11] * v2
            out[r, k, 0] = u * axes[0] + v * axes[2]
            out[r, k, 1] = u * axes[1] + v * axes[3]
            out[r, k, 2] = up[10] * w1 + up[11] * w2
