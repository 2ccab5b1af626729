"""Per-run random streams for a batch at once: NumPy's ``SeedSequence`` generators.

Run ``k`` of a campaign draws from ``np.random.default_rng(np.random.SeedSequence(seed,
spawn_key=key))``, its key made of ``k`` (and a suffix per use: the noise has none, the
turbulence :data:`quadtrack.wind.TURBULENCE_STREAM`), so that it replays bit for bit whatever
its batch. Building a SeedSequence, a bit generator and a generator per run costs some 5 µs in
the interpreter; :func:`standard_normals` gives the same numbers for a whole batch, the seeds
hashed over a column of runs and the draws compiled.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import numpy.typing as npt

# O'Neill's seed_seq hash as numpy.random.SeedSequence applies it to 32-bit words (its pool of 4
# words, then the state it gives a bit generator): multipliers and starting constants.
_INIT_A, _MULT_A, _INIT_B, _MULT_B = 0x43B0D7E5, 0x931E8875, 0x8B51F9DD, 0x58F38DED
_MIX_L, _MIX_R = 0xCA01F9DD, 0x4973F715
_POOL = 4
_WORD = 0xFFFFFFFF
# Rows a thread of by_rows takes at the least: 512 runs' draws take some 0.3 ms, against some
# 0.1 ms to start a pool of threads.
_ROWS_PER_THREAD = 512


def _words(value: int) -> list[int]:
    """A non-negative integer's 32-bit words, least significant first (0 is one word)."""
    words = [value & _WORD]
    while value > _WORD:
        value >>= 32
        words.append(value & _WORD)
    return words


class _Hash:
    """The seed_seq hash over a column of pools, one per key; its constant advances with
    every word hashed, whatever the words, so one scalar serves all columns."""

    def __init__(self, start: int, multiplier: int) -> None:
        self.const, self.multiplier = start, multiplier

    def __call__(self, value: npt.NDArray[np.uint32]) -> npt.NDArray[np.uint32]:
        value = value ^ np.uint32(self.const)
        self.const = self.const * self.multiplier & _WORD
        value = value * np.uint32(self.const)
        return value ^ (value >> np.uint32(16))


def _mix(x: npt.NDArray[np.uint32], y: npt.NDArray[np.uint32]) -> npt.NDArray[np.uint32]:
    """seed_seq's mix of a pool word ``x`` with a hashed word ``y``."""
    out: npt.NDArray[np.uint32] = x * np.uint32(_MIX_L) - y * np.uint32(_MIX_R)
    return out ^ (out >> np.uint32(16))


def _pcg64_words(seed: int, keys: np.ndarray) -> np.ndarray:
    """``SeedSequence(seed, spawn_key=key).generate_state(4, uint64)`` for each row of
    ``keys`` (32-bit words of one length), ``(n_keys, 4)``."""
    entropy = _words(seed)
    entropy += [0] * (_POOL - len(entropy))  # a spawn key's words start past the pool
    columns = [np.full(keys.shape[0], w, dtype=np.uint32) for w in entropy]
    columns += list(keys.T.astype(np.uint32))
    hashed = _Hash(_INIT_A, _MULT_A)
    pool = [hashed(columns[i]) for i in range(_POOL)]
    for src in range(_POOL):
        for dst in range(_POOL):
            if src != dst:
                pool[dst] = _mix(pool[dst], hashed(pool[src]))
    for word in columns[_POOL:]:
        for dst in range(_POOL):
            pool[dst] = _mix(pool[dst], hashed(word))
    out = _Hash(_INIT_B, _MULT_B)
    state = np.stack([out(pool[i % _POOL]) for i in range(8)], axis=1)
    return state.astype("<u4").view("<u8").astype(np.uint64)


def standard_normals(
    seed: int, runs: Sequence[int], suffix: int | None, shape: tuple[int, ...]
) -> np.ndarray:
    """``np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(run, suffix)))
    .standard_normal(shape)`` for each run, stacked: ``(len(runs), *shape)``; with
    ``suffix=None`` the spawn key is ``(run,)``.

    The same numbers, for less: a SeedSequence, a PCG64 and a Generator cost some 5 µs per run
    in the interpreter (20 ms for 4096 runs), where the seeds' hash over a column of runs is
    some 200 array operations and the draws are compiled
    (:func:`quadtrack.kernels.normals.standard_normal_rows`: 3 ms for 4096 runs of 210).
    """
    from quadtrack.kernels.normals import standard_normal_rows

    tail = [] if suffix is None else _words(suffix)
    states = np.empty((len(runs), 4), dtype=np.uint64)
    keys = np.asarray(runs, dtype=object if len(runs) == 0 else None)
    if keys.dtype.kind in "iu" and keys.min() >= 0 and keys.max() <= _WORD:
        # Every run one 32-bit word (nearly always): hashed as one column, with no Python
        # int per run.
        words = [keys.astype(np.uint32)] + [np.full(len(runs), w, np.uint32) for w in tail]
        states[:] = _pcg64_words(seed, np.stack(words, axis=1))
    else:
        by_length: dict[int, list[int]] = {}  # runs of as many 32-bit words hash together
        for k, run in enumerate(runs):
            by_length.setdefault(len(_words(run)), []).append(k)
        for length, members in by_length.items():
            values = np.array([runs[k] for k in members], dtype=object)
            columns = [values >> 32 * i & _WORD for i in range(length)]
            columns += [np.full(len(members), w) for w in tail]
            states[members] = _pcg64_words(seed, np.stack(columns, axis=1).astype(np.uint32))
    out = np.empty((len(runs), *shape))
    by_rows(standard_normal_rows, (states, out), rows=(0, 1))
    return out


def by_rows(func: Callable[..., object], args: tuple[Any, ...], rows: tuple[int, ...]) -> None:
    """``func(*args)``, for a compiled ``func`` (one that releases the GIL) whose rows are
    independent: a large batch is split between numba's threads, the arguments at the
    positions ``rows`` cut into slices of rows, the others passed whole. The split changes no
    number: each row's work is its own (4096 runs of 210 normal draws 2.7 -> 1.5 ms on two)."""
    from quadtrack.kernels import default_threads

    n = len(args[rows[0]])
    threads = min(default_threads(), n // _ROWS_PER_THREAD)
    if threads <= 1:
        func(*args)
        return
    edges = np.linspace(0, n, threads + 1).astype(int)

    def part(a: int, b: int) -> tuple[Any, ...]:
        return tuple(x[a:b] if i in rows else x for i, x in enumerate(args))

    with ThreadPoolExecutor(max_workers=threads) as pool:
        for done in [pool.submit(func, *part(a, b)) for a, b in itertools.pairwise(edges)]:
            done.result()
