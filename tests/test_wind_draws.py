"""Turbulence's draws: NumPy's per-run streams, hashed for a batch at once, and the compiled
recursion against the Dryden filters stepped in NumPy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import cholesky, expm, solve_continuous_lyapunov

from quadtrack.streams import standard_normals
from quadtrack.wind import TURBULENCE_STREAM, Dryden, Wind, turbulence_table

# Seeds and runs on each side of the 32-bit words' boundaries: a value's word count changes
# what is hashed.
WORDS = (0, 1, 7, 2**32 - 1, 2**32, 2**40 + 9, 2**64 + 5, 2**130 + 3)


@pytest.mark.parametrize("seed", WORDS)
def test_the_draws_are_numpys_seed_sequence_streams(seed: int) -> None:
    runs = [*WORDS, 4, 1000]
    for suffix in (0, TURBULENCE_STREAM, 2**33 + 1):
        for run, got in zip(runs, standard_normals(seed, runs, suffix, (9, 5)), strict=True):
            rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(run, suffix)))
            np.testing.assert_array_equal(got, rng.standard_normal((9, 5)))


def test_two_million_draws_are_numpys_through_every_path_of_its_ziggurat() -> None:
    # The compiled draws take NumPy's paths: the fast one, a wedge's rejection test (about 1 %
    # of draws) and the tail beyond the base layer's edge r = 3.654 (about 2.6e-4): here some
    # 500 of them.
    runs = list(range(2000))
    got = standard_normals(3, runs, TURBULENCE_STREAM, (1000,))
    for run in runs:
        spawned = np.random.SeedSequence(3, spawn_key=(run, TURBULENCE_STREAM))
        np.testing.assert_array_equal(
            got[run], np.random.default_rng(spawned).standard_normal(1000)
        )
    assert np.count_nonzero(np.abs(got) > 3.6541528853610088) > 100


def test_a_large_batch_of_one_word_runs_is_numpys_with_or_without_a_suffix() -> None:
    # Runs that are each one 32-bit word are hashed as one column, and a batch this large is
    # drawn on several threads: neither may change a number, with a suffix or without one.
    runs = np.arange(2**32 - 1200, 2**32, dtype=np.int64)
    for suffix in (None, 3):
        got = standard_normals(5, runs, suffix, (4, 3))
        for k in (0, 1, 599, 600, 1199):
            key = (int(runs[k]),) if suffix is None else (int(runs[k]), suffix)
            rng = np.random.default_rng(np.random.SeedSequence(5, spawn_key=key))
            np.testing.assert_array_equal(got[k], rng.standard_normal((4, 3)))


def _first_order(sigma: float, tau: float, h: float, normals: np.ndarray) -> np.ndarray:
    # x' = a x + sigma sqrt(1 - a^2) n, a = exp(-h / tau), from x = sigma n: over all runs
    # (columns) at once.
    a = math.exp(-h / tau)
    out = np.empty(normals.shape)
    out[0] = sigma * normals[0]
    for k in range(1, normals.shape[0]):
        out[k] = a * out[k - 1] + sigma * math.sqrt(1.0 - a * a) * normals[k]
    return out


def _second_order(sigma: float, tau: float, h: float, normals: np.ndarray) -> np.ndarray:
    # The filter (1 + sqrt(3) tau s) / (1 + tau s)^2 in states (x1, x1'), stepped exactly:
    # x' = Phi x + L n, Phi = expm(A h), L L^T = P - Phi P Phi^T, from x = chol(P) n.
    a = np.array([[0.0, 1.0], [-1.0 / tau**2, -2.0 / tau]])
    p = solve_continuous_lyapunov(a, -np.array([[0.0, 0.0], [0.0, 1.0]]))
    row = np.array([1.0, math.sqrt(3.0) * tau])
    c = sigma / math.sqrt(float(row @ p @ row)) * row
    phi = expm(a * h)
    step = cholesky(p - phi @ p @ phi.T, lower=True)
    x = cholesky(p, lower=True) @ normals[:, 0]
    out = np.empty(normals.shape[1:])
    out[0] = c @ x
    for k in range(1, normals.shape[1]):
        x = phi @ x + step @ normals[:, k]
        out[k] = c @ x
    return out


def test_the_compiled_recursion_is_the_dryden_filters_stepped_in_numpy() -> None:
    dryden = Dryden(sigma=(1.3, 0.9, 0.6), scale=(40.0, 25.0, 8.0), sample_period=0.05)
    steady, seed, runs = (3.0, -4.0, 0.0), 11, [0, 5, 2**32 + 1]
    speed, h, n = 5.0, 0.05, math.ceil(3.0 / 0.05) + 2
    samples = dryden.samples(3.0, steady, seed, runs)
    e_u = np.array([0.6, -0.8])
    e_v = np.array([0.8, 0.6])  # left of the wind, horizontal
    for run, got in zip(runs, samples, strict=True):
        draws = np.random.default_rng(
            np.random.SeedSequence(seed, spawn_key=(run, TURBULENCE_STREAM))
        ).standard_normal((n, 5))
        u = _first_order(1.3, 40.0 / speed, h, draws[:, 0])
        v = _second_order(0.9, 25.0 / speed, h, draws[:, 1:3].T)
        w = _second_order(0.6, 8.0 / speed, h, draws[:, 3:5].T)
        expected = np.column_stack([np.outer(u, e_u) + np.outer(v, e_v), w])
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
        assert np.abs(expected).max() > 0.5  # the comparison sees real turbulence


def test_a_mixed_batch_draws_each_run_as_it_would_alone() -> None:
    # Runs are grouped by Wind object, then by value: equal winds in separate objects, other
    # winds and still air in between must each keep their own run's stream.
    a = Wind(steady=(3.0, 0.0, 0.0), dryden=Dryden.low_altitude(5.0, 6.0))
    b = Wind(steady=(3.0, 0.0, 0.0), dryden=Dryden.low_altitude(5.0, 6.0))
    c = Wind(steady=(0.0, 4.0, 0.0), dryden=Dryden.low_altitude(20.0, 9.0))
    winds = [a, c, b, Wind(), a, c, b]
    table, _ = turbulence_table(winds, 1.0, seed=5, first_run=10)
    for k, wind in enumerate(winds):
        alone, _ = turbulence_table([wind], 1.0, seed=5, first_run=10 + k)
        np.testing.assert_array_equal(table[k], alone[0] if alone.shape[1] else 0.0 * table[k])
    assert not np.array_equal(table[0], table[2])  # equal winds, different runs


def test_a_batch_drawn_on_threads_is_its_runs_one_by_one() -> None:
    # One Wind object over 1200 runs: drawn and filtered in slices of runs, one per thread,
    # where a run alone takes neither path.
    wind = Wind(steady=(2.0, 1.0, 0.0), dryden=Dryden.low_altitude(8.0, 7.0))
    table, _ = turbulence_table([wind] * 1200, 1.0, seed=2, first_run=3)
    for k in (0, 599, 600, 1199):
        alone, _ = turbulence_table([wind], 1.0, seed=2, first_run=3 + k)
        np.testing.assert_array_equal(table[k], alone[0])
