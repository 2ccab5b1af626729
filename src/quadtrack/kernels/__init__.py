"""Everything numba compiles: the model, the control laws, references and the engine's loop.

Importing any module of this package imports numba (about 0.6 s); nothing outside it does at
import time, so the command line starts in the time numpy takes to import.

Every compiled function is decorated through :func:`inline` or :func:`entry`, so all carry the
same flags. That matters beyond style: an inlined callee compiled without a flag its caller has
(``fastmath``'s ``contract``, which lets LLVM fuse a multiply and an add) rounds differently,
and numba compiles a callee with the flags of whichever caller needed it first, cached across
processes; results would then depend on compile order. With one set of flags everywhere they
cannot.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from quadtrack import compile_cache

compile_cache.configure()  # before numba is imported: it reads NUMBA_CACHE_DIR then

from numba import get_num_threads, njit  # noqa: E402

# FMA contraction only: no reassociation (results stay reproducible) and NaN/inf semantics kept
# (the engine detects divergence by NaN propagation).
FASTMATH = frozenset({"contract"})


def inline(func: Callable[..., Any]) -> Any:
    """Compile ``func`` as a callee inlined into its callers at LLVM level, cached on disk."""
    return njit(cache=True, error_model="numpy", fastmath=set(FASTMATH), forceinline=True)(func)


def internal(func: Callable[..., Any]) -> Any:
    """Like :func:`inline`, for a helper that only compiled code calls: it gets no CPython
    wrapper (building one for every small helper took a sixth of a loop's compile time), so
    calling it from Python would crash; the engine's Python path runs its Python twin."""
    options: dict[str, Any] = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}
    return njit(
        cache=True, error_model="numpy", fastmath=set(FASTMATH), forceinline=True, **options
    )(func)


def passing(func: Callable[..., Any]) -> Any:
    """Like :func:`internal`, for a layer that receives functions (the law, the plant ...) as
    arguments: not cached on its own. numba keys a function that receives a function by that
    function object, which differs in every process, so such a cache entry is never found
    again (and a new one is written each time); these layers are compiled, and cached, inside
    the entry point that uses them."""
    options: dict[str, Any] = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}
    return njit(error_model="numpy", fastmath=set(FASTMATH), forceinline=True, **options)(func)


def entry(func: Callable[..., Any]) -> Any:
    """Compile ``func`` as an entry point called from Python (releases the GIL), cached."""
    return njit(cache=True, error_model="numpy", fastmath=set(FASTMATH), nogil=True)(func)


def exact(func: Callable[..., Any]) -> Any:
    """Like :func:`entry`, without contraction: for arithmetic that must round as another
    library's C code rounds it, operation by operation (NumPy's normal draws)."""
    return njit(cache=True, error_model="numpy", nogil=True)(func)


def default_threads() -> int:
    """numba's thread count (``NUMBA_NUM_THREADS``, default: the machine's cores)."""
    return int(get_num_threads())
