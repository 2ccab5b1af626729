"""Monte Carlo robustness campaigns: thousands of perturbed runs, streamed to Parquet, resumable.

A campaign is a scenario, its controllers and cases, a size ``n``, a seed and a chunk size.
Run ``k`` draws its vehicle, initial state, disturbance and noise from ``(seed, k)`` only
(:mod:`quadtrack.randomize`), and every run goes through the batched engine's vector code
(``block=codes.BLOCK``), so run ``k`` gives the same bits alone, in any chunk, on any thread
or worker.

Each chunk of runs is simulated, reduced to one row of metrics per run and written as one
Parquet file, atomically; memory stays bounded by the chunk whatever ``n``. A campaign's
folder (:mod:`quadtrack.montecarlo_store`) holds ``campaign.json`` (what it is) and
``chunks/``; running the same command again skips the chunks already on disk, so a killed
campaign resumes without redoing finished work. Chunks are independent tasks: locally they run
one after the other (each batch uses all the engine's threads); with ``scheduler`` they are
submitted to a Dask cluster and only the writing happens here. The rows are then summarised
(:mod:`quadtrack.montecarlo_summary`).

Needs the ``mc`` extra (pyarrow; dask for clusters; tqdm for progress).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import quadtrack
from quadtrack import codes
from quadtrack._extras import require
from quadtrack.engine.result import EVENTS, SimResult, Status
from quadtrack.engine.simulate import simulate
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.metrics import (
    SIGNAL_CHANNEL,
    SIGNAL_INDEX,
    batch_effort,
    batch_segments,
    batch_tracking,
    measured_until,
)
from quadtrack.montecarlo_store import chunk_path, identity, open_folder, read_rows, write_chunk
from quadtrack.montecarlo_summary import summarize, write_summary
from quadtrack.randomize import MAX_RUNS, MOTOR_FIELDS, VEHICLE_FIELDS, Draw, delays, perturb_runs
from quadtrack.scenarios.model import check_spread

if TYPE_CHECKING:
    import pyarrow as pa

    from quadtrack.scenarios import Scenario
    from quadtrack.scenarios.model import Tracking


@dataclass(frozen=True)
class ChunkTask:
    """One chunk: runs ``[start, stop)`` of ``controller`` in case ``case`` (picklable)."""

    scenario: Scenario
    controller: str
    case: int
    seed: int
    start: int
    stop: int

    @property
    def key(self) -> str:
        """File stem of the chunk."""
        return f"{self.controller}.case{self.case}.{self.start:09d}-{self.stop:09d}"


def simulate_runs(
    scenario: Scenario, controller: str, case: int, seed: int, runs: range, threads: int | None
) -> tuple[SimResult, list[Draw]]:
    """Simulate campaign runs ``runs`` as one batch (vector code: bit-identical per run)."""
    chosen = scenario.cases[case]
    drawn = perturb_runs(
        scenario.spread, seed, runs, scenario.params, scenario.initial_state, chosen.disturbance
    )
    disturbances = None if chosen.disturbance is None else [d for _, _, d in drawn]
    result = simulate(
        scenario.controller(controller),
        params=[p for p, _, _ in drawn],
        nominal=scenario.params,
        initial_state=np.stack([x for _, x, _ in drawn]),
        n_runs=len(runs),
        reference=scenario.reference,
        disturbance=disturbances,  # type: ignore[arg-type]
        noise=chosen.noise,
        seed=seed,
        first_run=runs.start,
        threads=threads,
        block=codes.BLOCK,
        **{
            **scenario.timing(),
            "measurement_delay": [
                int(k) for k in delays(scenario.spread, seed, runs, scenario.measurement_delay)
            ],
        },
    )
    return result, drawn


def metric_columns(
    result: SimResult,
    initial: np.ndarray,
    params: list[Any],
    band: float = 0.02,
    tracking: Tracking | None = None,
    position_loop: bool = False,
) -> dict[str, np.ndarray]:
    """One value per run of every campaign column; NaN marks a missing value (to null).

    Step metrics per segment of each signal's reference, reduced to the worst
    (:func:`quadtrack.metrics.batch_segments`; roll and pitch over
    :func:`quadtrack.metrics.measured_until` with ``position_loop``), as a single run's
    :func:`quadtrack.metrics.regulation_metrics`. With ``tracking`` (a scenario that flies a
    path) the tracking metrics as well (:func:`quadtrack.metrics.batch_tracking`, columns
    ``tracking_*``).
    """
    done = result.status == Status.COMPLETED
    n_runs = result.n_runs
    columns: dict[str, np.ndarray] = {
        "status": np.array([s.name.lower() for s in result.statuses()], dtype=object),
        "t_end": np.asarray(result.t_end, float),
        "events": np.asarray(result.events, np.int64),
    }
    for e in EVENTS:
        columns[f"{e.label}_t"] = result.event_time[:, e.index]
    for name in VEHICLE_FIELDS:
        columns[name] = np.array([getattr(p, name) for p in params])
    for name in MOTOR_FIELDS:  # NaN: a vehicle without rotor limits
        columns[name] = np.array([getattr(p, name) for p in params], dtype=float)
    delay = np.asarray(result.metadata.get("measurement_delay", 0), dtype=np.int64)
    columns["measurement_delay"] = np.broadcast_to(delay, (n_runs,)).copy()
    for i, name in enumerate(quadtrack.dynamics.STATE_NAMES):
        columns[f"x0_{name}"] = initial[:, i]
    for signal, i in SIGNAL_INDEX.items():
        n = measured_until(result.reference, signal, position_loop)
        ref = result.reference[:n, SIGNAL_CHANNEL[signal], 0]
        y = result.state[:, :n, i]
        got = batch_segments(result.t[:n], y, ref, initial[:, i], band)
        ok = done & got["moved"]
        missing = np.full(n_runs, np.nan)
        columns[f"{signal}_settling_time_s"] = np.where(
            ok & got["settled"], got["settling_time_s"], missing
        )
        columns[f"{signal}_overshoot_pct"] = np.where(ok, got["overshoot_pct"], missing)
        # A run with no step to measure still has its error: how far it strayed.
        columns[f"{signal}_iae"] = np.where(done, got["iae"], missing)
        columns[f"{signal}_max_abs_error"] = np.where(done, got["max_abs_error"], missing)
        columns[f"{signal}_final_error"] = np.where(done, y[:, -1] - ref[-1], missing)
    effort = np.where(done[:, None], batch_effort(result.t, result.inputs[:, :, :4]), np.nan)
    peak = np.where(done, result.rotor_speeds.max(axis=(1, 2)), np.nan)
    for k in range(4):
        columns[f"effort_u{k + 1}"] = effort[:, k]
    columns["max_rotor_speed"] = peak
    if tracking is not None:
        got = batch_tracking(
            result.t, result.state, result.reference, tracking.transient, tracking.tolerance
        )
        for name, values in got.items():
            columns[f"tracking_{name}"] = values
        columns["tracking_tolerance_m"] = np.full(n_runs, tracking.tolerance)
    return columns


def run_chunk(task: ChunkTask, threads: int | None = None) -> pa.Table:
    """Simulate one chunk and reduce it to a table of one row per run."""
    runs = range(task.start, task.stop)
    result, drawn = simulate_runs(
        task.scenario, task.controller, task.case, task.seed, runs, threads
    )
    return _table(task, result, drawn)


def _table(task: ChunkTask, result: SimResult, drawn: list[Draw]) -> pa.Table:
    pa = require("pyarrow", "mc")
    runs = range(task.start, task.stop)
    chosen = task.scenario.cases[task.case]
    scenario = task.scenario
    columns = metric_columns(
        result, np.stack([x for _, x, _ in drawn]), [p for p, _, _ in drawn],
        tracking=scenario.tracking if scenario.is_tracking else None,
        position_loop=scenario.flies_position(task.controller),
    )  # fmt: skip
    arrays = {
        "run": pa.array(np.arange(task.start, task.stop, dtype=np.int64)),
        "controller": pa.array([task.controller] * len(runs)),
        "case": pa.array([chosen.name] * len(runs)),
    }
    for name, values in columns.items():
        if values.dtype == object:
            arrays[name] = pa.array(list(values))
        elif values.dtype.kind == "f":
            arrays[name] = pa.array(values, mask=~np.isfinite(values))  # NaN -> null
        else:
            arrays[name] = pa.array(values)
    return pa.table(arrays)


@dataclass
class Campaign:
    """What ``run_campaign`` wrote and found."""

    directory: Path
    n_runs: int
    chunks_run: int
    chunks_reused: int
    summary: dict[str, Any] = field(default_factory=dict)
    files: list[Path] = field(default_factory=list)


def plan(
    scenario: Scenario, controllers: tuple[str, ...], n: int, seed: int, chunk: int
) -> list[ChunkTask]:
    """Every chunk of a campaign, in order."""
    return [
        ChunkTask(scenario, name, case, seed, start, min(start + chunk, n))
        for name in controllers
        for case in range(len(scenario.cases))
        for start in range(0, n, chunk)
    ]


def _check_arguments(
    scenario: Scenario, controllers: tuple[str, ...], n: int, seed: int, chunk: int
) -> None:
    for name, value, low in (("runs", n, 1), ("seed", seed, 0), ("chunk", chunk, 1)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ParameterError(f"{name} must be an integer >= {low}, got {value!r}")
    if n > MAX_RUNS:
        raise ParameterError(f"runs must be <= {MAX_RUNS:g}, got {n}")
    check_spread(scenario)  # the file's spreads were checked at load; the default ones here
    for name in controllers:
        scenario.entry(name)  # a name neither built in nor the scenario's: refused
    n_rec = round(scenario.duration / scenario.dt) // scenario.record_every + 1
    chunk_bytes = min(chunk, n) * n_rec * 34 * 8
    if chunk_bytes > 4 * 2**30:
        raise ParameterError(
            f"a chunk of {min(chunk, n)} runs would record {chunk_bytes / 2**30:.1f} GiB; "
            "use a smaller --chunk (limit 4 GiB)"
        )


def _connect(scheduler: str | None) -> Any:
    """A Dask client for ``scheduler``, or None to run here."""
    if scheduler is None:
        return None
    distributed = require("distributed", "mc")
    try:
        return distributed.Client(scheduler, timeout="5s")
    except (OSError, ValueError, TypeError) as error:  # unreachable, or not an address
        raise ConfigurationError(f"--scheduler {scheduler}: cannot connect ({error})") from None


def _submit(
    tasks: list[ChunkTask], client: Any, threads: int | None
) -> Iterator[tuple[ChunkTask, pa.Table]]:
    if client is None:
        for task in tasks:
            yield task, run_chunk(task, threads)
        return
    distributed = require("distributed", "mc")
    with client:
        futures = {client.submit(run_chunk, t, None, pure=False): t for t in tasks}
        for future in distributed.as_completed(futures):
            yield futures[future], future.result()


def run_campaign(
    scenario: Scenario,
    directory: str | Path,
    *,
    n: int | None = None,
    controllers: tuple[str, ...] | None = None,
    seed: int | None = None,
    chunk: int | None = None,
    scheduler: str | None = None,
    threads: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Campaign:
    """Run (or resume) a campaign and write its summary; see the module docstring.

    Parameters
    ----------
    scenario : Scenario
        What to perturb and run; its ``[montecarlo]`` table gives the spreads.
    directory : path
        Campaign folder; rerunning with the same folder and arguments resumes.
    n, controllers, seed, chunk : optional
        Campaign size, controllers, seed and runs per chunk; defaults from the scenario.
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:8786``), or ``None`` to run here.
    threads : int, optional
        Engine threads for local chunks.
    progress : callable, optional
        Called as ``progress(runs_done, runs_total)`` after each chunk.
    """
    require("pyarrow", "mc")
    n = scenario.mc_runs if n is None else n
    controllers = scenario.controllers if controllers is None else tuple(controllers)
    seed = scenario.seed if seed is None else seed
    chunk = scenario.mc_chunk if chunk is None else chunk
    _check_arguments(scenario, controllers, n, seed, chunk)
    out = Path(directory)
    open_folder(out, identity(scenario, controllers, n, seed, chunk))
    tasks = plan(scenario, controllers, n, seed, chunk)
    todo = [t for t in tasks if not chunk_path(out, t.key).is_file()]
    client = _connect(scheduler) if todo else None
    total = sum(t.stop - t.start for t in tasks)
    done = total - sum(t.stop - t.start for t in todo)
    if progress is not None:
        progress(done, total)
    for task, table in _submit(todo, client, threads):
        write_chunk(out, task.key, table)
        done += task.stop - task.start
        if progress is not None:
            progress(done, total)
    campaign = Campaign(out, n, len(todo), len(tasks) - len(todo))
    rows = read_rows(out)
    campaign.summary = summarize(rows)
    campaign.files = write_summary(out, campaign.summary, rows)
    return campaign


def replay(
    scenario: Scenario, controller: str, run: int, *, seed: int | None = None, case: int = 0
) -> tuple[SimResult, dict[str, Any]]:
    """Run ``run`` of the campaign alone: its result and its row, bit-identical to the row
    any chunk of the same campaign holds (values as Python scalars, None where null)."""
    seed = scenario.seed if seed is None else seed
    if isinstance(run, bool) or not isinstance(run, int) or run < 0:
        raise ParameterError(f"--mc-run must be an integer >= 0, got {run!r}")
    if run >= MAX_RUNS:
        raise ParameterError(
            f"--mc-run must be < {MAX_RUNS:g} (a campaign has at most that many runs), got {run}"
        )
    check_spread(scenario)
    if not 0 <= case < len(scenario.cases):
        raise ParameterError(f"case must be in [0, {len(scenario.cases)}), got {case}")
    task = ChunkTask(scenario, controller, case, seed, run, run + 1)
    result, drawn = simulate_runs(scenario, controller, case, seed, range(run, run + 1), None)
    row = {k: v[0] for k, v in _table(task, result, drawn).to_pydict().items()}
    return result.run(0), row


__all__ = [
    "Campaign",
    "ChunkTask",
    "metric_columns",
    "plan",
    "read_rows",
    "replay",
    "run_campaign",
    "run_chunk",
    "simulate_runs",
    "summarize",
    "write_summary",
]
