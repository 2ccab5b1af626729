"""Atomic file output: write to a temporary file beside the target, then rename."""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from quadtrack.errors import QuadtrackError


class OutputError(QuadtrackError, OSError):
    """An output folder or file cannot be written; the message names the argument."""


def _create_temporary(directory: Path, stem: str) -> Path:
    """Create an empty, new file in ``directory`` and return its path.

    Unlike ``tempfile.mkstemp`` (always mode 0600) the file is opened with mode 0666, so the
    process umask decides its permissions as it does for any file the user creates.
    """
    while True:
        path = directory / f".{stem}.{os.urandom(4).hex()}.tmp"
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return path


@contextmanager
def atomic_path(target: Path) -> Iterator[Path]:
    """Yield a temporary path; on success it replaces ``target`` in one rename.

    A reader never sees a half-written ``target``, and a killed job leaves the previous file
    (or none) rather than a truncated one. The file gets the permissions the umask allows.
    """
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = _create_temporary(target.parent, target.name)
    try:
        yield tmp
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            tmp.unlink()


def check_writable(directory: str | Path, argument: str) -> Path:
    """Make sure files can be written in ``directory`` (created if missing) before any work.

    Parameters
    ----------
    directory : path
        The folder a command will write to.
    argument : str
        How the user gave it (``"--out DIR"``), for the message.

    Returns
    -------
    Path
        ``directory``.

    Raises
    ------
    OutputError
        If the folder cannot be created or a file cannot be created in it.
    """
    folder = Path(directory)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{argument}: cannot write there ({folder} is a file, not a folder)")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        _create_temporary(folder, "quadtrack-write-check").unlink()
    except OSError as error:
        reason = error.strerror or type(error).__name__
        raise OutputError(f"{argument}: cannot write there ({reason})") from None
    return folder


def write_text(target: Path, text: str) -> Path:
    """Write ``text`` to ``target`` atomically."""
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(target)


def write_json(target: Path, data: Any) -> Path:
    """Write ``data`` as indented JSON to ``target`` atomically (NaN is refused)."""
    return write_text(target, json.dumps(data, indent=2, allow_nan=False) + "\n")
