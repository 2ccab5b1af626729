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

import csv
import multiprocessing
import os
import platform
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np

import quadtrack
from quadtrack import scenarios
from quadtrack.controllers import SMCBSGains
from quadtrack.io import atomic_path, write_json, write_text
from quadtrack.metrics import (
    SIGNAL_INDEX,
)
from quadtrack.report import figures

# The sections of the report, one module each; the names the package's callers and tests use
# from here stay importable from here.
from quadtrack.report.claims import (
    VERDICTS,
    Claim,
    Judgement,
    _claims,
    _gain_sets_text,
    _objective_rows,
    _objective_text,
    blocked_positions,
    disturbance_invisible,
    faster_than_lqr,
    half_time_of_pid,
    tracks_better,
    verdict,
    zero_overshoot,
)
from quadtrack.report.claims import _proof as _proof
from quadtrack.report.events import (
    _EVENTS_NOTE,
    _event_blocks,
    _events,
    _figure_options,
    _segments_settled,
)
from quadtrack.report.events import commanded_attitude as commanded_attitude
from quadtrack.report.events import commands as commands
from quadtrack.report.events import event_masks as event_masks
from quadtrack.report.events import event_rows as event_rows
from quadtrack.report.events import event_sentence as event_sentence
from quadtrack.report.formatting import LABELS as LABELS
from quadtrack.report.formatting import _fmt as _fmt
from quadtrack.report.formatting import _markdown_table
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
from quadtrack.report.paper_runs import GAIN_SETS as GAIN_SETS
from quadtrack.report.paper_runs import (
    PAPER_CONTROLLERS,
    _final_reference,
    _iv_cases,
    _run_set,
    disturbance_effect,
    sliding_variables,
    tuned_gains,
)
from quadtrack.report.paper_runs import noise_and_disturbance as noise_and_disturbance
from quadtrack.report.paper_runs import segment_metrics as segment_metrics
from quadtrack.report.paper_runs import with_gains as with_gains
from quadtrack.report.table2 import TABLE2_NOTE, _table2_rows, _table2_wide
from quadtrack.report.writers import _gains, _html


@dataclass
class Reproduction:
    """Everything ``reproduce`` computed and wrote."""

    directory: Path
    results: dict[str, Any] = field(default_factory=dict)
    claims: list[Claim] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


def reproduce(
    directory: Path, progress: Callable[[str], None] = lambda message: None
) -> Reproduction:
    """Run the four scenarios with both gain sets; write figures, tables and the report."""
    out = Reproduction(Path(directory))
    d = out.directory
    shipped = tuned_gains()
    tuned = {c: shipped["gains"][c] for c in PAPER_CONTROLLERS}
    # Scenario I's coupled runs with the default gains are the model-mismatch section's Euler
    # runs of Scenario I: they are reused, not run again.
    reused = {("I", c) for c in scenarios.load("I").controllers if c in MISMATCH_CONTROLLERS}
    workers = min(4, os.cpu_count() or 1)
    context = multiprocessing.get_context("spawn")  # as figures.draw_all: no fork of numba
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        pending = _start_mismatch(pool, reused)
        met, runs = {}, {}
        for tag, gains in (("default", {}), ("tuned", tuned)):
            met[tag], runs[tag] = _run_set(gains, progress, tag)
        progress("model mismatch")
        done = {job: future.result() for job, future in pending.items()}
    euler = {(n, c): r for (n, c, m), r in done.items() if not m}
    euler.update({(n, c): runs["default"]["I"]["coupled"][c] for n, c in reused})
    mismatch = model_mismatch(
        {name: scenarios.load(name) for name in MISMATCH_SCENARIOS},
        {name: MISMATCH_CONTROLLERS for name in MISMATCH_SCENARIOS},
        euler,
        {(n, c): r for (n, c, m), r in done.items() if m},
    )
    sc = runs["default"]["scenarios"]
    one, four = sc["I"], sc["IV"]
    blocked = blocked_positions(
        one.initial_state, _final_reference(runs["default"]["I"]["coupled"]["smc-bs"]), "coupled"
    )
    out.claims = _claims(met, blocked)

    progress("figures and events")
    drawings: list[figures.Drawing] = []

    def draw(function: Callable[..., list[Path]], *args: Any, **kwargs: Any) -> None:
        drawings.append((function, args, kwargs))

    blocks_events: list[tuple[str, str]] = []
    tables: list[tuple[str, str]] = []
    figs: dict[str, Path] = {}
    for variant, tag in (("coupled", "coupled"), ("paper-literal", "literal")):
        r = runs["default"]["I"][variant]
        ev = _events(one, r, variant, None)
        opts = _figure_options(ev)
        untracked = (0, 2) if variant == "coupled" else ()
        draw(
            figures.plot_responses,
            r, d / f"fig2_{tag}",
            title=f"Fig. 2 — {one.title}\n{variant} model, default gains",
            untracked=untracked, **opts,
        )  # fmt: skip
        draw(
            figures.plot_inputs,
            r, d / f"inputs_I_{tag}",
            title=f"Inputs — {one.title}\n{variant} model, default gains",
            shading=opts["shading"], params=one.params,
        )  # fmt: skip
        figs[f"fig2_{tag}"] = d / f"fig2_{tag}.png"
        figs[f"inputs_I_{tag}"] = d / f"inputs_I_{tag}.png"
        blocks_events += _event_blocks(
            f"Scenario I, {variant} model", ev, met["default"]["I"][variant], {}
        )
    rt = runs["tuned"]["I"]["coupled"]
    ev_t = _events(runs["tuned"]["scenarios"]["I"], rt, "coupled", None)
    draw(
            figures.plot_responses,
        rt, d / "fig2_coupled_tuned", title=f"{one.title}\ncoupled model, tuned gains",
        untracked=(0, 2), **_figure_options(ev_t),
    )  # fmt: skip
    figs["fig2_coupled_tuned"] = d / "fig2_coupled_tuned.png"

    two = sc["II"]
    r2 = runs["default"]["II"]
    ev2 = _events(two, r2, "coupled", None)
    opts2 = _figure_options(ev2)
    draw(
            figures.plot_responses,
        r2, d / "fig3_positions", title=f"Fig. 3 — positions\n{two.title}",
        signals=[figures.SIGNALS[i] for i in (5, 3, 4)], shading=opts2["shading"],
    )  # fmt: skip
    draw(
            figures.plot_responses,
        r2, d / "fig4_angles", title=f"Fig. 4 — angles\n{two.title}",
        signals=figures.SIGNALS[:3],
        untracked=(0, 2), **opts2,
    )  # fmt: skip
    figs["fig3_positions"], figs["fig4_angles"] = d / "fig3_positions.png", d / "fig4_angles.png"
    seg_settle = {
        c: {s: {"settling_time_s": _segments_settled(m[s])} for s in ("x", "y", "z", "yaw")}
        for c, m in met["default"]["II"].items()
    }
    blocks_events += _event_blocks("Scenario II", ev2, seg_settle, {})

    three = sc["III"]
    r3 = runs["default"]["III"]
    ev3 = _events(three, r3, "coupled", None)
    draw(
            figures.plot_responses,
        r3, d / "fig5_altitude", title=f"Fig. 5 — altitude\n{three.title}",
        signals=[figures.SIGNALS[5]], shading=_figure_options(ev3)["shading"],
    )  # fmt: skip
    figs["fig5_altitude"] = d / "fig5_altitude.png"
    blocks_events += _event_blocks("Scenario III", ev3, met["default"]["III"], {})

    r4 = runs["default"]["IV"]
    clean_case, disturbed_case = _iv_cases(four)
    ev4 = _events(four, r4, four.variant, "smc-bs")
    effect = met["default"]["IV"]["disturbance_effect"]
    bands = {SIGNAL_INDEX[s]: e["band"] for s, e in effect.items()}
    after = {SIGNAL_INDEX[s]: e["after_s"] for s, e in effect.items()}
    for stem, title, signals in (
        ("fig6_angles", f"Fig. 6 — angles, SMC-BS\n{four.title}", figures.SIGNALS[:3]),
        ("fig7_altitude", f"Fig. 7 — altitude, SMC-BS\n{four.title}", [figures.SIGNALS[5]]),
    ):
        draw(
            figures.plot_difference,
            r4, d / stem, baseline=clean_case.name, title=title, signals=signals,
            bands=bands, after=after,
        )  # fmt: skip
        figs[stem] = d / f"{stem}.png"
    sliding = {name: sliding_variables(x, SMCBSGains()) for name, x in r4.items()}
    draw(
        figures.plot_series,
        r4[clean_case.name].t,
        sliding,
        d / "sliding_IV",
        title=f"SMC-BS sliding variables s = ė + α e\n{four.title}",
        units={"roll": "rad/s", "pitch": "rad/s", "yaw": "rad/s", "z": "m/s"},
        controller="smc-bs",
    )
    draw(
        figures.plot_inputs,
        r4,
        d / "inputs_IV",
        title=f"Inputs, SMC-BS\n{four.title}",
        shading=_figure_options(ev4)["shading"],
        params=four.params,
    )
    figs["sliding_IV"], figs["inputs_IV"] = d / "sliding_IV.png", d / "inputs_IV.png"
    noisy = {c.name: c.noise is not None for c in four.cases}
    blocks_events += _event_blocks("Scenario IV (SMC-BS)", ev4, met["default"]["IV"]["metrics"],
                                   noisy)  # fmt: skip

    out.files += figures.draw_all(drawings)

    res_json = {
        "gain_sets": {
            tag: {
                "scenarios": {
                    "I": met[tag]["I"]["coupled"],
                    "I-paper-literal": met[tag]["I"]["paper-literal"],
                    "II": met[tag]["II"],
                    "III": met[tag]["III"],
                    "IV": met[tag]["IV"]["metrics"],
                },
                "scenario_IV_disturbance_effect": met[tag]["IV"]["disturbance_effect"],
            }
            for tag in GAIN_SETS
        },
        "scenarios": {
            "I": met["default"]["I"]["coupled"],
            "I-paper-literal": met["default"]["I"]["paper-literal"],
            "II": met["default"]["II"],
            "III": met["default"]["III"],
            "IV": met["default"]["IV"]["metrics"],
        },
        "scenario_IV_disturbance_effect": effect,
        "model_mismatch": mismatch,
        "claims": [asdict(c) for c in out.claims],
        "events": {
            "I": {
                v: {k: e["rows"] for k, e in _events(one, runs["default"]["I"][v], v, None).items()}
                for v in ("coupled", "paper-literal")
            },
            "II": {k: e["rows"] for k, e in ev2.items()},
            "III": {k: e["rows"] for k, e in ev3.items()},
            "IV": {k: e["rows"] for k, e in ev4.items()},
        },
        "model_variants": ["coupled", "paper-literal"],
        "parameters": asdict(one.params),
        "gains": {c: _gains(one.controller(c)) for c in PAPER_CONTROLLERS},
        "tuned": shipped,
        "seeds": {"IV": four.seed},
        "versions": {
            "quadtrack": quadtrack.__version__,
            "numpy": np.__version__,
            "numba": version("numba"),
            "python": platform.python_version(),
        },
    }
    out.results = res_json
    out.files.append(write_json(d / "results.json", res_json))

    for variant, tag in (("coupled", "coupled"), ("paper-literal", "literal")):
        rows = _table2_rows(met["default"]["I"][variant])
        with atomic_path(d / f"table2_{tag}.csv") as tmp, tmp.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        out.files.append(d / f"table2_{tag}.csv")
        table = _markdown_table(_table2_wide(rows), ["quantity", "controller", *SIGNAL_INDEX])
        out.files.append(
            write_text(
                d / f"table2_{tag}.md",
                f"# Table 2, {variant} model\n\n{table}\n\n{TABLE2_NOTE}\n",
            )
        )
        tables += [
            ("h", f"Table 2 — Scenario I, {variant} model, default gains"),
            ("table", table),
            ("p", TABLE2_NOTE),
            ("img", str(figs[f"fig2_{tag}"])),
            ("img", str(figs[f"inputs_I_{tag}"])),
        ]
    tuned_rows = _table2_rows(met["tuned"]["I"]["coupled"])
    tables += [
        ("h", "Table 2 — Scenario I, coupled model, tuned gains"),
        (
            "table",
            _markdown_table(_table2_wide(tuned_rows), ["quantity", "controller", *SIGNAL_INDEX]),
        ),
        ("p", TABLE2_NOTE),
        ("img", str(figs["fig2_coupled_tuned"])),
    ]
    claim_rows = [
        {
            "claim": f"{c.claim} ({c.where})",
            "rule": c.rule,
            "verdict": f"**{c.verdict}**: {c.how}",
            "default gains": c.default,
            "tuned gains": c.tuned,
        }
        for c in out.claims
    ]
    blocks: list[tuple[str, str]] = [
        ("h", "The paper's claims"),
        ("p", _gain_sets_text(shipped)),
        (
            "table",
            _markdown_table(
                claim_rows, ["claim", "rule", "verdict", "default gains", "tuned gains"]
            ),
        ),
        ("p", _proof(blocked, one.initial_state)),
        ("p", _objective_text(shipped)),
        (
            "table",
            _markdown_table(
                _objective_rows(shipped), ["controller", "objective, default", "objective, tuned"]
            ),
        ),
        *tables,
        ("h", "Scenario II — tracking"),
        ("img", str(figs["fig3_positions"])),
        ("img", str(figs["fig4_angles"])),
        ("h", "Scenario III — altitude"),
        ("img", str(figs["fig5_altitude"])),
        ("h", "Scenario IV — noise and disturbance"),
        ("p", noise_and_disturbance(disturbed_case)),
        ("img", str(figs["fig6_angles"])),
        ("img", str(figs["fig7_altitude"])),
        ("img", str(figs["sliding_IV"])),
        ("img", str(figs["inputs_IV"])),
        *_mismatch_blocks(mismatch, sorted(reused)),
        ("h", "Events: what the runs ran into"),
        ("p", _EVENTS_NOTE),
        *blocks_events,
    ]
    blocks = [*introduction(sc, d), *blocks, *GLOSSARY_BLOCKS]
    md = ["# quadtrack reproduction of 'Tracking Control Design for Quadrotor UAV'", ""]
    md += ["Contents: " + " · ".join(text for kind, text in blocks if kind == "h"), ""]
    for kind, text in blocks:
        if kind == "img":
            stem = Path(text).stem
            md.append(f"![{stem}]({Path(text).name})")
            md.append("")
            md.append(f"*{stem}.* {FIGURE_CAPTIONS.get(stem, '')}".rstrip())
        elif kind == "list":
            md.append("\n".join(f"- {line}" for line in text.splitlines()))
        else:
            md.append(f"## {text}" if kind == "h" else text)
        md.append("")
    out.files.append(write_text(d / "report.md", "\n".join(md)))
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
