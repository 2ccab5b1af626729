"""Threads that run a call's chunks beside the calling thread (the stepper's blocks)."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any


class Helpers:
    """Threads that each run a chunk of a call beside the calling thread.

    Each is handed its chunk and hands it back through a pair of locks of its own: a
    ``ThreadPoolExecutor``'s future, queue and condition per call cost a NumPy controller's
    batch at 100 Hz a tenth of its time (``benchmarks/python_controller.py``). The compiled
    entries release the GIL, so the chunks run side by side.
    """

    def __init__(self, count: int) -> None:
        self._work: list[tuple[Callable[..., Any], tuple[Any, ...]] | None] = [None] * count
        self._errors: list[BaseException | None] = [None] * count
        self._go = [threading.Lock() for _ in range(count)]
        self._done = [threading.Lock() for _ in range(count)]
        for lock in (*self._go, *self._done):
            lock.acquire()
        self._threads = [
            threading.Thread(target=self._serve, args=(k,), daemon=True, name=f"stepper-{k}")
            for k in range(count)
        ]
        for thread in self._threads:
            thread.start()

    def _serve(self, k: int) -> None:
        while True:
            self._go[k].acquire()
            work = self._work[k]
            if work is None:  # closed
                return
            function, args = work
            try:
                function(*args)
            except BaseException as error:  # re-raised in the calling thread
                self._errors[k] = error
            self._done[k].release()

    def run(self, function: Callable[..., Any], chunks: list[tuple[Any, ...]]) -> None:
        """``function(*chunk)`` for every chunk: the first here, the others one per helper."""
        others = chunks[1:]
        for k, args in enumerate(others):
            self._work[k] = (function, args)
            self._go[k].release()
        try:
            function(*chunks[0])
        finally:  # the helpers' chunks end before anything is raised, and leave no error behind
            for k in range(len(others)):
                self._done[k].acquire()
            errors = [error for error in self._errors if error is not None]
            self._errors = [None] * len(self._errors)
        if errors:
            raise errors[0]

    def close(self, wait: bool = True) -> None:
        """End the helpers' threads (waiting for them with ``wait``)."""
        for k in range(len(self._threads)):
            self._work[k] = None
            self._go[k].release()
        if wait:
            for thread in self._threads:
                thread.join()
