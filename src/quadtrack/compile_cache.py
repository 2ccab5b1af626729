"""Compiled loops cached on disk, once per machine: where, and saying when one is compiled.

numba writes every ``cache=True`` function it compiles to ``NUMBA_CACHE_DIR`` and loads it in the
next process instead of compiling again. :func:`configure` points that directory, unless the
user set it, at a folder of the user's cache directory named after quadtrack's version and a
hash of the compiled sources (:mod:`quadtrack.kernels`, the engine's loop and the modules whose
constants they fold in). numba checks each cached function against its own source file only,
not against the functions it inlined from other files; naming the folder by all of them makes a
change anywhere, or a new version, compile afresh instead of loading a stale loop.
"""

from __future__ import annotations

import hashlib
import os
import sys
import time
from pathlib import Path
from typing import Any

PACKAGE = Path(__file__).resolve().parent
# Sources whose code or constants end up in compiled loops.
COMPILED_SOURCES = (
    "kernels",
    "engine/kernel.py",
    "codes.py",
    "layout.py",
    "dynamics.py",
    "metrics.py",
    "controllers",
)


def _user_cache_root() -> Path:
    if sys.platform == "win32":
        return Path(os.environ.get("LOCALAPPDATA", Path.home() / "AppData" / "Local"))
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches"
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")


def source_fingerprint() -> str:
    """A hash of every source file whose code is compiled into quadtrack's loops."""
    digest = hashlib.sha256()
    for name in COMPILED_SOURCES:
        path = PACKAGE / name
        files = sorted(path.rglob("*.py")) if path.is_dir() else [path]
        for file in files:
            digest.update(file.relative_to(PACKAGE).as_posix().encode())
            digest.update(file.read_bytes())
    return digest.hexdigest()[:16]


def cache_dir() -> Path:
    """Where this quadtrack's compiled loops live (``NUMBA_CACHE_DIR`` if the user set it)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    from quadtrack._version import __version__

    return _user_cache_root() / "quadtrack" / f"{__version__}-{source_fingerprint()}"


def configure() -> None:
    """Point numba's cache at :func:`cache_dir`; must run before numba is imported."""
    os.environ.setdefault("NUMBA_CACHE_DIR", str(cache_dir()))


def _cached(dispatcher: Any, signature: tuple[Any, ...]) -> bool:
    """Whether numba's on-disk cache holds ``dispatcher`` compiled for ``signature``."""
    cache = getattr(dispatcher, "_cache", None)
    try:
        index = cache._cache_file._load_index()  # type: ignore[union-attr]
        key = cache._index_key(signature, dispatcher.targetctx.codegen())  # type: ignore[union-attr]
    except Exception:
        return False
    return key in index


def ensure(dispatcher: Any, args: tuple[Any, ...], what: str) -> None:
    """Compile ``dispatcher`` for ``args`` now, or load it from the cache.

    A compile (not a cache load) prints one line on stderr with its seconds. A cache file that
    cannot be loaded (truncated, corrupt) is dropped and the loop compiled again.
    """
    from numba import typeof

    signature = tuple(typeof(a) for a in args)  # type: ignore[no-untyped-call]
    if signature in dispatcher.overloads:
        return
    compiling = not _cached(dispatcher, signature)
    start = time.perf_counter()
    if compiling:
        print(f"compiling the {what} kernel, once per machine ...", end="", file=sys.stderr,
              flush=True)  # fmt: skip
    try:
        dispatcher.compile(signature)
    except Exception:
        if compiling:
            raise
        dispatcher._cache.flush()
        compiling = True
        print(f"compiling the {what} kernel (its cache was unreadable) ...", end="",
              file=sys.stderr, flush=True)  # fmt: skip
        dispatcher.compile(signature)
    if compiling:
        print(f" {time.perf_counter() - start:.1f} s", file=sys.stderr, flush=True)
