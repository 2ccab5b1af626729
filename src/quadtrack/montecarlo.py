"""Monte Carlo robustness campaigns: thousands of perturbed runs, streamed to Parquet, resumable.

A campaign is a scenario, its controllers and cases, a size ``n``, a seed and a chunk size.
Run ``k`` draws its vehicle, initial state, disturbance and noise from ``(seed, k)`` only
(:mod:`quadtrack.randomize`), and every run goes through the batched engine's vector code
(``block=codes.BLOCK``), so run ``k`` gives the same bits alone, in any chunk, on any thread
or worker.

Each chunk of runs is simulated, reduced to one row of metrics per run and written as one
Parquet file, atomically; memory stays bounded by the chunk whatever ``n``. A campaign's
folder holds ``campaign.json`` (what it is) and ``chunks/``; running the same command again
skips the chunks already on disk, so a killed campaign resumes without redoing finished work.
Chunks are independent tasks: locally they run one after the other (each batch uses all the
engine's threads); with ``scheduler`` they are submitted to a Dask cluster and only the
writing happens here.

Needs the ``mc`` extra (pyarrow; dask for clusters; tqdm for progress).
"""

from __future__ import annotations

import hashlib
import json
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
from quadtrack.io import atomic_path, write_json, write_text
from quadtrack.metrics import (
    SIGNAL_CHANNEL,
    SIGNAL_INDEX,
    batch_effort,
    batch_segments,
    batch_tracking,
    measured_until,
)
from quadtrack.randomize import MAX_RUNS, MOTOR_FIELDS, VEHICLE_FIELDS, Draw, delays, perturb_runs
from quadtrack.scenarios import run_label
from quadtrack.scenarios.model import check_spread

if TYPE_CHECKING:
    import pyarrow as pa

    from quadtrack.scenarios import Scenario
    from quadtrack.scenarios.model import Tracking

FORMAT = "quadtrack-montecarlo-3"  # 3: draws of a chunk in one call, truncated normals
METRICS = ("settling_time_s", "overshoot_pct", "iae", "max_abs_error")
# Summarised where the scenario flies a path (metric_columns with tracking).
TRACKING_COLUMNS = (
    "tracking_rms_position_error_m",
    "tracking_max_position_error_m",
    "tracking_rms_attitude_error_rad",
    "tracking_time_within_tolerance",
)
SIGNAL_UNITS = {"roll": "rad", "pitch": "rad", "yaw": "rad", "x": "m", "y": "m", "z": "m"}
# A signal is named a systematic failure of a controller when it misses its settling band in
# at least SYSTEMATIC_SHARE of the completed runs. Its final errors are said to have one sign
# when at least SAME_SIGN_SHARE of them do, and the drawn quantity whose values correlate best
# with the final error over the completed runs (|r| >= MIN_CORRELATION) is named as its cause:
# an offset that follows a parameter error (a heavier vehicle settling lower) shows up there.
SYSTEMATIC_SHARE = 0.1
SAME_SIGN_SHARE = 0.9
MIN_CORRELATION = 0.5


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


def _identity(
    scenario: Scenario, controllers: tuple[str, ...], n: int, seed: int, chunk: int
) -> dict[str, Any]:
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
    allowed = tuple(quadtrack.controllers.REGISTRY)
    for name in controllers:
        if name not in allowed:
            raise ConfigurationError(f"unknown controller {name!r}; allowed: {', '.join(allowed)}")
    n_rec = round(scenario.duration / scenario.dt) // scenario.record_every + 1
    chunk_bytes = min(chunk, n) * n_rec * 34 * 8
    if chunk_bytes > 4 * 2**30:
        raise ParameterError(
            f"a chunk of {min(chunk, n)} runs would record {chunk_bytes / 2**30:.1f} GiB; "
            "use a smaller --chunk (limit 4 GiB)"
        )


def _open(directory: Path, identity: dict[str, Any]) -> None:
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


def _chunk_path(directory: Path, task: ChunkTask) -> Path:
    return directory / "chunks" / f"{task.key}.parquet"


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
    _open(out, _identity(scenario, controllers, n, seed, chunk))
    tasks = plan(scenario, controllers, n, seed, chunk)
    todo = [t for t in tasks if not _chunk_path(out, t).is_file()]
    client = _connect(scheduler) if todo else None
    total = sum(t.stop - t.start for t in tasks)
    done = total - sum(t.stop - t.start for t in todo)
    if progress is not None:
        progress(done, total)
    pq = require("pyarrow.parquet", "mc")
    for task, table in _submit(todo, client, threads):
        with atomic_path(_chunk_path(out, task)) as tmp:
            pq.write_table(table, tmp)
        done += task.stop - task.start
        if progress is not None:
            progress(done, total)
    campaign = Campaign(out, n, len(todo), len(tasks) - len(todo))
    rows = read_rows(out)
    campaign.summary = summarize(rows)
    campaign.files = write_summary(out, campaign.summary, rows)
    return campaign


def read_rows(directory: str | Path) -> pa.Table:
    """All rows of a campaign folder, ordered by controller, case and run."""
    pq = require("pyarrow.parquet", "mc")
    files = sorted((Path(directory) / "chunks").glob("*.parquet"))
    if not files:
        raise ConfigurationError(f"{directory}: no campaign chunks found")
    pa = require("pyarrow", "mc")
    return pa.concat_tables([pq.read_table(f) for f in files])


def _finite(values: np.ndarray) -> np.ndarray:
    return np.asarray(values[np.isfinite(values)])


def _unsettled(data: dict[str, np.ndarray], rows: np.ndarray) -> dict[str, np.ndarray]:
    """Per signal that moves (it has an overshoot in some run): which completed runs of
    ``rows`` never settled in its band."""
    completed = data["status"][rows] == "completed"
    out = {}
    for signal in SIGNAL_INDEX:
        if np.isfinite(data[f"{signal}_overshoot_pct"][rows].astype(float)).any():
            times = data[f"{signal}_settling_time_s"][rows].astype(float)
            out[signal] = completed & ~np.isfinite(times)
    return out


def _run_text(entry: dict[str, Any]) -> str:
    """One line on one run of the summary's ``worst`` list."""
    head = f"run {entry['run']}: {entry['status']}"
    if entry["status"] != "completed":
        return f"{head} at t = {entry['t_end_s']:g} s"
    if entry.get("max_position_error_m") is not None:
        return f"{head}, at most {entry['max_position_error_m']:.3g} m off the path"
    if not entry["unsettled"]:
        return (
            f"{head}, every signal settled (settling times sum to {entry['settling_sum_s']:.3g} s)"
        )
    missed = ", ".join(
        f"{signal} (final error {error:+.3g} {SIGNAL_UNITS[signal]})"
        for signal, error in entry["unsettled"].items()
    )
    return f"{head}; not settled: {missed}"


def _drivers(data: dict[str, np.ndarray], rows: np.ndarray) -> dict[str, np.ndarray]:
    """The drawn quantities of ``rows`` that vary from run to run, by name."""
    out = {}
    for name in (*VEHICLE_FIELDS, *MOTOR_FIELDS, "measurement_delay"):
        if name in data:  # campaigns written before the motors' columns lack them
            out[name] = data[name][rows].astype(float)
    for name in quadtrack.dynamics.STATE_NAMES:
        out[f"initial {name}"] = data[f"x0_{name}"][rows].astype(float)
    return {name: values for name, values in out.items() if np.ptp(values) > 0}


def _systematic(
    data: dict[str, np.ndarray], rows: np.ndarray, unsettled: dict[str, np.ndarray]
) -> list[dict[str, Any]]:
    """The signals a controller misses in a large share of runs, and what the numbers say
    about why (see :data:`SYSTEMATIC_SHARE`)."""
    completed = data["status"][rows] == "completed"
    drivers = _drivers(data, rows)
    found = []
    for signal, missed in unsettled.items():
        share = float(missed.sum() / max(completed.sum(), 1))
        if share < SYSTEMATIC_SHARE:
            continue
        final = data[f"{signal}_final_error"][rows].astype(float)
        errors = final[missed]
        positive = float(np.mean(errors > 0))
        finding: dict[str, Any] = {
            "signal": signal,
            "unsettled_share": share,
            "final_error_range": [float(errors.min()), float(errors.max())],
            "final_error_median_abs": float(np.median(np.abs(errors))),
            "same_sign_share": max(positive, 1.0 - positive),
            "driver": None,
        }
        best = 0.0
        for name, values in drivers.items():
            r = _correlation(values[completed], final[completed])
            if abs(r) >= max(best, MIN_CORRELATION):
                best, finding["driver"] = abs(r), {"quantity": name, "correlation": r}
        finding["text"] = _finding_text(finding)
        found.append(finding)
    return found


def _correlation(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson's correlation of ``a`` and ``b``; 0 where either does not vary."""
    if a.size < 3 or np.ptp(a) == 0 or np.ptp(b) == 0:
        return 0.0
    return float(np.corrcoef(a, b)[0, 1])


def _finding_text(finding: dict[str, Any]) -> str:
    """The sentence of a systematic finding, from its numbers."""
    signal, unit = finding["signal"], SIGNAL_UNITS[finding["signal"]]
    low, high = finding["final_error_range"]
    text = (
        f"{signal} misses its settling band in {100 * finding['unsettled_share']:.0f} % of the "
        f"completed runs, ending {low:+.3g} to {high:+.3g} {unit} off its target (median "
        f"|error| {finding['final_error_median_abs']:.3g} {unit})"
    )
    share = finding["same_sign_share"]
    if share >= SAME_SIGN_SHARE:
        side = "above" if high > 0 else "below"
        text += f", {'always' if share == 1.0 else f'in {100 * share:.0f} % of them'} {side} it"
    driver = finding["driver"]
    if driver is None:
        return text + "; no drawn quantity explains the final error."
    trend = "rises" if driver["correlation"] > 0 else "falls"
    return (
        f"{text}; the final error {trend} as the drawn {driver['quantity']} grows (correlation "
        f"{driver['correlation']:+.2f}): an offset caused by the {driver['quantity']} error."
    )


def summarize(table: pa.Table) -> dict[str, Any]:
    """Per controller and case of a campaign's rows (:func:`read_rows`): status and event
    counts, success rate, metric percentiles, the worst runs with the signals they failed and
    their final errors, and the systematic failures (JSON-ready: no NaN)."""
    data = {name: table.column(name).to_numpy(zero_copy_only=False) for name in table.column_names}
    out: dict[str, Any] = {}
    for controller in dict.fromkeys(data["controller"]):
        for case in dict.fromkeys(data["case"][data["controller"] == controller]):
            rows = (data["controller"] == controller) & (data["case"] == case)
            status = data["status"][rows]
            completed = status == "completed"
            tracking = "tracking_max_position_error_m" in data
            # On a path the step metrics measure nothing: no settling, no systematic misses.
            unsettled = {} if tracking else _unsettled(data, rows)
            missed = np.zeros(rows.sum(), int)
            for flags in unsettled.values():
                missed += flags
            cost = np.zeros(rows.sum())  # sum of settling times of the signals that move
            for signal in unsettled:
                times = data[f"{signal}_settling_time_s"][rows].astype(float)
                cost += np.where(np.isfinite(times), times, 0.0)
            if tracking:
                # A path: success is staying on it, within the tolerance after the transient;
                # the worst runs are those furthest off it.
                worst_error = data["tracking_max_position_error_m"][rows].astype(float)
                tolerance = float(data["tracking_tolerance_m"][rows][0])
                success = completed & (worst_error <= tolerance)
                cost = np.where(completed, worst_error, 0.0)
            else:
                success = completed & (missed == 0)
            # Worst first: ended early, then most signals unsettled, then slowest to settle.
            order = np.lexsort((data["run"][rows], -cost, -missed, completed))
            worst = []
            for k in order[:5]:
                entry = {
                    "run": int(data["run"][rows][k]),
                    "status": str(status[k]),
                    "t_end_s": float(data["t_end"][rows][k]),
                    "settling_sum_s": float(cost[k]) if success[k] and not tracking else None,
                    "max_position_error_m": float(cost[k]) if tracking and completed[k] else None,
                    "unsettled": {
                        signal: float(data[f"{signal}_final_error"][rows][k])
                        for signal, flags in unsettled.items()
                        if flags[k]
                    },
                }
                entry["text"] = _run_text(entry)
                worst.append(entry)
            metrics: dict[str, Any] = {}
            names = [f"{signal}_{m}" for signal in SIGNAL_INDEX for m in METRICS]
            names += [name for name in TRACKING_COLUMNS if name in data]
            for name in names:
                values = _finite(data[name][rows].astype(float))
                if values.size:
                    pct = np.percentile(values, [5, 50, 95])
                    metrics[name] = {
                        "n": int(values.size),
                        "p5": float(pct[0]),
                        "median": float(pct[1]),
                        "p95": float(pct[2]),
                        "max": float(values.max()),
                    }
            events = data["events"][rows].astype(np.int64)
            out[run_label(str(controller), str(case))] = {
                "controller": str(controller),
                "case": str(case),
                "runs": int(rows.sum()),
                "status": {s.name.lower(): int(np.sum(status == s.name.lower())) for s in Status},
                "events": {e.label: int(np.sum((events & e.value) != 0)) for e in EVENTS},
                "success_rate": float(success.mean()),
                "success": (
                    f"completed, and within {tolerance:g} m of the path after the transient"
                    if tracking
                    else "completed, and every signal that moves settled in its band"
                ),
                "metrics": metrics,
                "systematic": _systematic(data, rows, unsettled),
                "worst": worst,
            }
    return out


def write_summary(directory: Path, summary: dict[str, Any], table: pa.Table) -> list[Path]:
    """``summary.json``, ``summary.md`` and the distribution figures of ``table`` (the rows
    ``summary`` was made from), written atomically."""
    from quadtrack.report.figures import plot_distributions

    files = [write_json(directory / "summary.json", summary)]
    lines = ["# Monte Carlo summary", ""]
    for key, entry in summary.items():
        lines += [
            f"## {key}",
            "",
            f"{entry['runs']} runs; success rate {100 * entry['success_rate']:.2f} % "
            f"({entry['success']}).",
            "",
            "Status: " + ", ".join(f"{k} {v}" for k, v in entry["status"].items()) + ".  ",
            "Events: " + ", ".join(f"{k} {v}" for k, v in entry["events"].items()) + ".",
            "",
            "| metric | n | p5 | median | p95 | max |",
            "| --- | ---: | ---: | ---: | ---: | ---: |",
        ]
        for name, m in entry["metrics"].items():
            lines.append(
                f"| {name} | {m['n']} | {m['p5']:.4g} | {m['median']:.4g} | {m['p95']:.4g} "
                f"| {m['max']:.4g} |"
            )
        lines += ["", "Systematic failures:", ""]
        lines += [f"- {f['text']}" for f in entry["systematic"]] or ["- none"]
        order = "runs that ended early first, then " + (
            "those furthest off the path"
            if entry["success"].startswith("completed, and within")
            else "those with the most signals unsettled, then the largest sum of settling times"
        )
        lines += ["", f"Worst runs, {order} (replay one with `quadtrack run SCENARIO --mc-run "
                      "K`):", ""]  # fmt: skip
        lines += [f"- {w['text']}" for w in entry["worst"]]
        lines.append("")
    files.append(write_text(directory / "summary.md", "\n".join(lines)))
    # The figure names the campaign's scenario (campaign.json, written before any chunk): a
    # built-in one by its title, a file by its name.
    from quadtrack.scenarios import builtin_title

    record = directory / "campaign.json"
    source = str(json.loads(record.read_text()).get("scenario", "")) if record.is_file() else ""
    kind, _, name = source.partition(":")
    title = builtin_title(name) if kind == "builtin" else Path(source).name
    files += plot_distributions(table, directory / "settling", title=title)
    return files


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
