"""What a cold cache costs a command: the loops it compiles, and their CPU time.

Runs a command twice with a fresh, empty ``NUMBA_CACHE_DIR``: cold (every loop compiled) and
warm (every loop loaded). CPU time is that of the command and all its child processes
(``RUSAGE_CHILDREN``), so a loaded machine changes it much less than wall time; the difference
cold minus warm is what compiling cost. The loops are counted from the cache (one index entry
per compiled entry point and signature), which is deterministic.

Prints one JSON line. Default command: ``quadtrack reproduce`` into a temporary folder.

Run: ``python benchmarks/compile_cost.py [-- quadtrack run I]``.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any


def _timed(command: list[str], cache: Path) -> dict[str, float]:
    """Run ``command`` with ``cache`` as numba's cache: its CPU and wall seconds."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command, env={**os.environ, "NUMBA_CACHE_DIR": str(cache)}, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"cpu_s": round(cpu, 1), "wall_s": round(wall, 1)}


def loops(cache: Path) -> list[str]:
    """The compiled loops in ``cache``: one ``name [signature]`` per index entry."""
    found = []
    for index in sorted(cache.rglob("kernel.loop__*.nbi")):
        with index.open("rb") as f:
            pickle.load(f)  # numba's version
            _, overloads = pickle.loads(f.read())
        name = index.name.removeprefix("kernel.loop__").split("-")[0]
        name = name.removeprefix("quadtrack_kernels_laws_")
        found += [f"{name} [{i}]" for i in range(len(overloads))]
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("command", nargs="*", help="the command (after --)")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="quadtrack-compile-"))
    command = args.command or [
        sys.executable, "-c", "import sys; from quadtrack.cli import main; sys.exit(main())",
        "reproduce", "--out", str(work / "out"),
    ]  # fmt: skip
    cache = work / "cache"
    figures: dict[str, Any] = {"command": " ".join(command)}
    figures["cold"] = _timed(command, cache)
    figures["warm"] = _timed(command, cache)
    figures["compile_cpu_s"] = round(figures["cold"]["cpu_s"] - figures["warm"]["cpu_s"], 1)
    compiled = loops(cache)
    figures["loops"] = len(compiled)
    figures["each"] = compiled
    figures["load_average"] = [round(x, 2) for x in os.getloadavg()]
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
