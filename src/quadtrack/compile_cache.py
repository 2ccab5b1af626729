"""Compiled loops cached on disk, once per machine: where, and saying when one is compiled.

numba writes every ``cache=True`` function it compiles to ``NUMBA_CACHE_DIR`` and loads it in the
next process instead of compiling again. :func:`configure` points that directory, unless the
user set it, at a folder of the user's cache directory named after quadtrack's version and a
hash of the compiled sources (:mod:`quadtrack.kernels`, the engine's loop and the modules whose
constants they fold in). numba checks each cached function against its own source file only,
not against the functions it inlined from other files; naming the folder by all of them makes a
change anywhere, or a new version, compile afresh instead of loading a stale loop.

numba files each function's cache under a folder named after the absolute path of its source
file, so an editable install, a non-editable one and a second clone of the same sources would
each compile everything again. :func:`configure` files quadtrack's functions by their
path inside the package instead, and checks them against a hash of the file's bytes (not its
time stamp, which a reinstall changes) and of all the compiled sources (so that a folder the
user named, which is not named after them, never serves a stale loop either): every copy of
the same sources shares one cache.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

PACKAGE = Path(__file__).resolve().parent
# Sources whose code or constants end up in compiled loops: the kernels import nothing of
# quadtrack but the layouts and codes below them (docs/architecture.md), so editing a
# controller's packing or the NumPy model compiles nothing again.
COMPILED_SOURCES = (
    "kernels",
    "engine/kernel.py",
    "engine/integrators.py",
    "engine/rows.py",
    "engine/steps.py",
    "engine/stepper_loop.py",
    "codes.py",
    "layout.py",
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


@functools.cache
def _fingerprint() -> str:
    """:func:`source_fingerprint`, once per process."""
    return source_fingerprint()


def cache_dir() -> Path:
    """Where this quadtrack's compiled loops live (``NUMBA_CACHE_DIR`` if the user set it)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    from quadtrack._version import __version__

    return _user_cache_root() / "quadtrack" / f"{__version__}-{_fingerprint()}"


def configure() -> None:
    """Point numba's cache at :func:`cache_dir` and file quadtrack's functions by package path
    (:func:`_install_locator`); must run before numba is imported, which reads
    ``NUMBA_CACHE_DIR`` once, on import."""
    os.environ.setdefault("NUMBA_CACHE_DIR", str(cache_dir()))
    _install_locator()


@functools.cache
def _file_hash(path: str, mtime_ns: int, size: int) -> str:
    """The hash of a source file's bytes (keyed by its stamp too, so that an edit while the
    process runs is seen)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _install_locator() -> None:
    """Make numba file quadtrack's compiled functions by their place in the package.

    A function of ``quadtrack/kernels/model.py`` is cached in
    ``NUMBA_CACHE_DIR/quadtrack/kernels`` wherever the package is installed, and its entries
    are valid while that file's bytes are the same. Functions of other packages keep numba's
    own locators.
    """
    from numba.core import caching

    # CacheImpl since numba 0.66, _CacheImpl before.
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl")  # noqa: B009
    if any(getattr(c, "quadtrack", False) for c in impl._locator_classes):
        return

    class PackageLocator(caching._CacheLocator):  # type: ignore[misc]
        quadtrack = True

        def __init__(self, py_func: Any, py_file: str) -> None:
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            inside = Path(py_file).resolve().parent.relative_to(PACKAGE.parent)
            self._cache_path = str(Path(os.environ["NUMBA_CACHE_DIR"], *inside.parts))

        def get_cache_path(self) -> str:
            return self._cache_path

        def get_source_stamp(self) -> str:
            # The file's own bytes, and every compiled source's: an entry point inlines code of
            # other files, and a folder named by the user (NUMBA_CACHE_DIR) is not named
            # after them, so an edited step or law would otherwise load the old loop.
            stat = os.stat(self._py_file)
            own = _file_hash(self._py_file, stat.st_mtime_ns, stat.st_size)
            return f"{own}-{_fingerprint()}"

        def get_disambiguator(self) -> str:
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func: Any, py_file: str) -> PackageLocator | None:
            path = Path(py_file)
            if not path.is_file() or PACKAGE not in path.resolve().parents:
                return None
            locator = cls(py_func, py_file)
            try:
                locator.ensure_cache_path()  # type: ignore[no-untyped-call]
            except OSError:  # not writable: numba's own locators decide
                return None
            return locator

    impl._locator_classes.insert(0, PackageLocator)


def _cached(dispatcher: Any, signature: tuple[Any, ...]) -> bool:
    """Whether numba's on-disk cache holds ``dispatcher`` compiled for ``signature``."""
    cache = getattr(dispatcher, "_cache", None)
    try:
        index = cache._cache_file._load_index()  # type: ignore[union-attr]
        key = cache._index_key(signature, dispatcher.targetctx.codegen())  # type: ignore[union-attr]
    except Exception:
        return False
    return key in index


@contextlib.contextmanager
def _exclusive(dispatcher: Any) -> Iterator[None]:
    """Hold a lock on ``dispatcher``'s cache index across processes (where the platform has
    ``fcntl``; elsewhere none): two processes compiling the same loop (``reproduce``'s pool and
    its main process, test workers) would spend its compile time twice and overwrite each
    other's index."""
    try:
        import fcntl

        path = Path(dispatcher._cache._cache_file._index_path + ".lock")
        handle = path.open("a")
    except (ImportError, AttributeError, OSError):
        yield
        return
    with handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX)
        except OSError:  # a file system without locks: compile unguarded, as before
            yield
            return
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def ensure(dispatcher: Any, args: tuple[Any, ...], what: str) -> None:
    """Compile ``dispatcher`` for ``args`` now, or load it from the cache.

    A compile (not a cache load) prints a line on stderr as it starts and one with its seconds
    as it ends, ``what`` naming the loop (``"smc-bs kernel (rigid-body, sampled)"``); a process
    that needs a loop another one is compiling waits for it and loads it. A cache file that cannot
    be loaded (truncated, corrupt) is dropped and the loop compiled again.
    """
    from numba import typeof

    signature = tuple(typeof(a) for a in args)  # type: ignore[no-untyped-call]
    if signature in dispatcher.overloads:
        return
    if _cached(dispatcher, signature):
        _compile(dispatcher, signature, what, compiling=False)
        return
    with _exclusive(dispatcher):
        # Another process may have compiled it while this one waited for the lock.
        _compile(dispatcher, signature, what, compiling=not _cached(dispatcher, signature))


def _say(line: str) -> None:
    """One whole line on stderr, in one write: the processes and threads of one command
    (``reproduce``'s workers) compile side by side, and half lines would run into each other."""
    sys.stderr.write(line + "\n")
    sys.stderr.flush()


def _compile(dispatcher: Any, signature: tuple[Any, ...], what: str, compiling: bool) -> None:
    start = time.perf_counter()
    if compiling:
        _say(f"compiling the {what}, once per machine ...")
    try:
        dispatcher.compile(signature)
    except Exception:
        if compiling:
            _say(f"compiling the {what} failed")
            raise
        dispatcher._cache.flush()
        compiling = True
        _say(f"compiling the {what} again (its cache was unreadable) ...")
        dispatcher.compile(signature)
    if compiling:
        _say(f"compiled the {what} in {time.perf_counter() - start:.1f} s")
