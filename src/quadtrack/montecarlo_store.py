"""The folder of a Monte Carlo campaign: what campaign it holds, its chunks, its rows.

``campaign.json`` says what the campaign is (:func:`identity`) and is written before any
chunk; a folder that holds a different campaign is refused (:func:`open_folder`), so running
the same command again resumes and never mixes the rows of two campaigns. ``chunks/`` holds
one Parquet file per chunk of runs, each written atomically: a file there is a finished chunk.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import quadtrack
from quadtrack._extras import require
from quadtrack.errors import ConfigurationError
from quadtrack.io import atomic_path, write_json

if TYPE_CHECKING:
    import pyarrow as pa

    from quadtrack.scenarios import Scenario

FORMAT = "quadtrack-montecarlo-3"  # 3: draws of a chunk in one call, truncated normals


def identity(
    scenario: Scenario, controllers: tuple[str, ...], n: int, seed: int, chunk: int
) -> dict[str, Any]:
    """What a campaign is, as ``campaign.json`` records it: every input its rows depend on."""
    return {
        "format": FORMAT,
        "scenario": scenario.source,
        "scenario_sha256": hashlib.sha256(scenario.text.encode()).hexdigest(),
        "controllers": list(controllers),
        "cases": [c.name for c in scenario.cases],
        "runs": n,
        "seed": seed,
        "chunk": chunk,
        "spread": scenario.spread.as_dict(),
        "quadtrack": quadtrack.__version__,
    }


def open_folder(directory: Path, identity: dict[str, Any]) -> None:
    """Record ``identity`` in a new campaign folder, or check that the folder holds it."""
    manifest = directory / "campaign.json"
    if manifest.is_file():
        try:
            found = json.loads(manifest.read_text(encoding="utf-8"))
        except (OSError, ValueError) as error:
            raise ConfigurationError(f"{manifest}: unreadable campaign file ({error})") from None
        # The file's path may be spelled differently between runs; its content may not.
        differ = [k for k in identity if k != "scenario" and found.get(k) != identity[k]]
        if differ:
            raise ConfigurationError(
                f"{directory} holds a different campaign ({', '.join(differ)} differ); "
                "choose another --out, or delete the folder to start over"
            )
        return
    write_json(manifest, identity)


def scenario_source(directory: Path) -> str:
    """Where the campaign's scenario came from (``campaign.json``'s ``scenario``: a file's path
    or ``builtin:NAME``); empty if the folder has no record."""
    record = directory / "campaign.json"
    return str(json.loads(record.read_text()).get("scenario", "")) if record.is_file() else ""


def chunk_path(directory: Path, key: str) -> Path:
    """Where the chunk named ``key`` (:attr:`quadtrack.montecarlo.ChunkTask.key`) is."""
    return directory / "chunks" / f"{key}.parquet"


def write_chunk(directory: Path, key: str, table: pa.Table) -> None:
    """Write one chunk's rows atomically: a chunk file on disk is always a finished one."""
    pq = require("pyarrow.parquet", "mc")
    with atomic_path(chunk_path(directory, key)) as tmp:
        pq.write_table(table, tmp)


def read_rows(directory: str | Path) -> pa.Table:
    """All rows of a campaign folder, ordered by controller, case and run."""
    pq = require("pyarrow.parquet", "mc")
    files = sorted((Path(directory) / "chunks").glob("*.parquet"))
    if not files:
        raise ConfigurationError(f"{directory}: no campaign chunks found")
    pa = require("pyarrow", "mc")
    return pa.concat_tables([pq.read_table(f) for f in files])
