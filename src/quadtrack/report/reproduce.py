"""``quadtrack reproduce``: the paper's scenarios, Table 2, Figures 2-7 and a verdict per claim.

Every claim is judged twice, by a rule that can go either way: with each controller's default
gains, and with each controller tuned by the same search on the same objective and budget (the
gains in ``tuned_gains.toml``, written by ``scripts/tune_paper_gains.py``; this module never
tunes). Holds both times: *reproduced*; fails both times: *refuted*; otherwise *depends on
tuning*, saying which way. The rule, the numbers and the verdict are written side by side.

The events a run met (rotor saturation, the tilt clamp, the thrust floor, a negative thrust
demand, the tilt-inversion domain, the thrust singularity) are timed from the recording: the
commands are recomputed by calling the bound control law on the recorded state, reference and
memory (for a noise-free run these are the commands the engine applied).
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Mapping
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from quadtrack import scenarios
from quadtrack.io import write_json, write_text
from quadtrack.report import mismatch_mpc

# The sections of the report, one module each; the names the package's callers and tests use
# from here stay importable from here.
from quadtrack.report.claims import (
    VERDICTS,
    Claim,
    Judgement,
    _claims,
    blocked_positions,
    claims_blocks,
    disturbance_invisible,
    faster_than_lqr,
    half_time_of_pid,
    tracks_better,
    verdict,
    zero_overshoot,
)
from quadtrack.report.claims import _proof as _proof
from quadtrack.report.drawing import _draw
from quadtrack.report.events import _EVENTS_NOTE
from quadtrack.report.events import commanded_attitude as commanded_attitude
from quadtrack.report.events import commands as commands
from quadtrack.report.events import event_masks as event_masks
from quadtrack.report.events import event_rows as event_rows
from quadtrack.report.events import event_sentence as event_sentence
from quadtrack.report.formatting import LABELS as LABELS
from quadtrack.report.formatting import _fmt as _fmt
from quadtrack.report.formatting import _signed as _signed
from quadtrack.report.introduction import GLOSSARY as GLOSSARY
from quadtrack.report.introduction import GLOSSARY_BLOCKS, introduction
from quadtrack.report.mismatch import (
    MISMATCH_CONTROLLERS,
    MISMATCH_SCENARIOS,
    MismatchSetting,
    _mismatch_blocks,
    _start_mismatch,
    mismatch_setting,
    model_mismatch,
    run_mismatched,
    verdict_floor,
)
from quadtrack.report.mismatch import short_setting_text as short_setting_text
from quadtrack.report.mismatch_ranking import (
    Floor,
    Ranking,
    overall_ranking,
    relative_increase,
    row_change,
    scenario_ranking,
)
from quadtrack.report.mismatch_ranking import row_score as row_score
from quadtrack.report.paper_figures import FIGURE_CAPTIONS as FIGURE_CAPTIONS
from quadtrack.report.paper_figures import (
    FigurePlan,
    scenario_blocks,
    scenario_four_figures,
    scenario_one_figures,
    scenario_three_figures,
    scenario_two_figures,
)
from quadtrack.report.paper_runs import GAIN_SETS as GAIN_SETS
from quadtrack.report.paper_runs import (
    PAPER_CONTROLLERS,
    _final_reference,
    _iv_cases,
    _run_set,
    disturbance_effect,
    tuned_gains,
)
from quadtrack.report.paper_runs import noise_and_disturbance as noise_and_disturbance
from quadtrack.report.paper_runs import segment_metrics as segment_metrics
from quadtrack.report.paper_runs import with_gains as with_gains
from quadtrack.report.table2 import table2_section
from quadtrack.report.writers import _html, markdown, results_document

_T = TypeVar("_T")


@dataclass
class Reproduction:
    """Everything ``reproduce`` computed and wrote."""

    directory: Path
    results: dict[str, Any] = field(default_factory=dict)
    claims: list[Claim] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


def _run_all(
    tuned: Mapping[str, Mapping[str, Any]],
    progress: Callable[[str], None],
    meanwhile: Callable[[Executor, dict[str, Any], dict[str, Any]], _T],
    mpcs: tuple[str, ...] = mismatch_mpc.MPC_CONTROLLERS,
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any], set[tuple[str, str]], _T]:
    """Every run of the report: the paper's scenarios with the default and the ``tuned``
    gains, and the model-mismatch section's runs beside them in worker processes; then
    ``meanwhile(pool, metrics, runs)``, which may give the same workers more to do. ``mpcs``:
    the controllers of the section's MPC part (:mod:`quadtrack.report.mismatch_mpc`).

    Returns the metrics and the runs per gain set, the model-mismatch section's numbers, the
    (scenario, controller) Euler runs it took from the other sections, and what ``meanwhile``
    returned.
    """
    # Scenario I's coupled runs with the default gains are the model-mismatch section's Euler
    # runs of Scenario I: they are reused, not run again.
    reused = {("I", c) for c in scenarios.load("I").controllers if c in MISMATCH_CONTROLLERS}
    workers = min(4, os.cpu_count() or 1)
    context = multiprocessing.get_context("spawn")  # as drawing.draw_all: no fork of numba
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        # The MPC part's runs first: the longest jobs of the queue (a diverging MPC's QPs take
        # seconds), so that the workers do not end on one of them while the other waits.
        pending_mpc = mismatch_mpc.start(pool, controllers=mpcs)
        pending = _start_mismatch(pool, reused)
        met, runs = {}, {}
        for tag, gains in (("default", {}), ("tuned", tuned)):
            met[tag], runs[tag] = _run_set(gains, progress, tag)
        beside = meanwhile(pool, met, runs)
        progress("model mismatch")
        done = {job: future.result() for job, future in pending.items()}
        done_mpc = {job: future.result() for job, future in pending_mpc.items()}
    euler = {(n, c): r for (n, c, m), r in done.items() if not m}
    euler.update({(n, c): runs["default"]["I"]["coupled"][c] for n, c in reused})
    mismatch = model_mismatch(
        {name: scenarios.load(name) for name in MISMATCH_SCENARIOS},
        {name: MISMATCH_CONTROLLERS for name in MISMATCH_SCENARIOS},
        euler,
        {(n, c): r for (n, c, m), r in done.items() if m},
    )
    mismatch["mpc"] = mismatch_mpc.section(done_mpc, controllers=mpcs)
    return met, runs, mismatch, reused, beside


@dataclass
class _Figures:
    """The figures of the paper's scenarios, drawn: their plan, events and report blocks."""

    plan: FigurePlan
    events: dict[str, Any]
    blocks: list[tuple[str, str]]
    files: list[Future[list[Path]]]


def _draw_figures(
    directory: Path, progress: Callable[[str], None]
) -> Callable[[Executor, dict[str, Any], dict[str, Any]], _Figures]:
    """What plans the figures of the paper's scenarios from the metrics and runs and draws
    them in a pool's processes (the ones that run the model-mismatch section: a second pool
    would start and import everything again)."""

    def draw(pool: Executor, met: dict[str, Any], runs: dict[str, Any]) -> _Figures:
        progress("figures and events")
        plan = FigurePlan(directory)
        events: dict[str, Any] = {}
        blocks: list[tuple[str, str]] = []
        for name, figures_of in (("I", scenario_one_figures), ("II", scenario_two_figures),
                                 ("III", scenario_three_figures),
                                 ("IV", scenario_four_figures)):  # fmt: skip
            events[name], more = figures_of(plan, runs, met)
            blocks += more
        return _Figures(plan, events, blocks, [pool.submit(_draw, d) for d in plan.drawings])

    return draw


def reproduce(
    directory: Path,
    progress: Callable[[str], None] = lambda message: None,
    mpcs: tuple[str, ...] = mismatch_mpc.MPC_CONTROLLERS,
) -> Reproduction:
    """Run the four scenarios with both gain sets; write figures, tables and the report.

    ``mpcs``: the controllers of the model-mismatch section's MPC part
    (:data:`~quadtrack.report.mismatch_mpc.WITH_NMPC` adds the nonlinear MPC).
    """
    out = Reproduction(Path(directory))
    d = out.directory
    shipped = tuned_gains()
    met, runs, mismatch, reused, drawn = _run_all(
        {c: shipped["gains"][c] for c in PAPER_CONTROLLERS},
        progress,
        _draw_figures(d, progress),
        mpcs,
    )
    sc = runs["default"]["scenarios"]
    one = sc["I"]
    blocked = blocked_positions(
        one.initial_state, _final_reference(runs["default"]["I"]["coupled"]["smc-bs"]), "coupled"
    )
    out.claims = _claims(met, blocked)
    out.files += [path for future in drawn.files for path in future.result()]
    out.results = results_document(met, mismatch, out.claims, drawn.events, sc, shipped)
    out.files.append(write_json(d / "results.json", out.results))
    table_files, tables = table2_section(met, drawn.plan.shown, d)
    out.files += table_files
    blocks: list[tuple[str, str]] = [
        *introduction(sc, d),
        *claims_blocks(out.claims, shipped, blocked, one.initial_state),
        *tables,
        *scenario_blocks(drawn.plan.shown, _iv_cases(sc["IV"])[1]),
        *_mismatch_blocks(mismatch, sorted(reused)),
        *mismatch_mpc.blocks(mismatch["mpc"]),
        ("h", "Events: what the runs ran into"),
        ("p", _EVENTS_NOTE),
        *drawn.blocks,
        *GLOSSARY_BLOCKS,
    ]
    out.files.append(write_text(d / "report.md", markdown(blocks)))
    out.files.append(write_text(d / "report.html", _html(blocks, "quadtrack reproduction")))
    return out


def summary_lines(rep: Reproduction) -> list[str]:
    """A short terminal summary: one line per claim."""
    return [f"{c.verdict:<18} {c.claim} ({c.where}): {c.how}" for c in rep.claims]


__all__ = [
    "MISMATCH_CONTROLLERS",
    "MISMATCH_SCENARIOS",
    "PAPER_CONTROLLERS",
    "VERDICTS",
    "Claim",
    "Floor",
    "Judgement",
    "MismatchSetting",
    "Ranking",
    "Reproduction",
    "blocked_positions",
    "disturbance_effect",
    "disturbance_invisible",
    "faster_than_lqr",
    "half_time_of_pid",
    "mismatch_setting",
    "model_mismatch",
    "overall_ranking",
    "relative_increase",
    "reproduce",
    "row_change",
    "run_mismatched",
    "scenario_ranking",
    "summary_lines",
    "tracks_better",
    "verdict",
    "verdict_floor",
    "zero_overshoot",
]
