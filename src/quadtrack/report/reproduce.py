"""``quadtrack reproduce``: the paper's scenarios, Table 2, Figures 2-7 and a verdict per claim."""

from __future__ import annotations

import base64
import csv
import itertools
import platform
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numba
import numpy as np

import quadtrack
from quadtrack import scenarios
from quadtrack.controllers import SMCBSGains
from quadtrack.engine.result import SimResult
from quadtrack.io import atomic_path, write_json, write_text
from quadtrack.metrics import (
    SIGNAL_CHANNEL,
    SIGNAL_INDEX,
    integral_errors,
    regulation_metrics,
    step_info,
)
from quadtrack.report import figures

# The paper's Table 2: signal -> controller -> (settling time s, overshoot %, steady-state error %).
PAPER_TABLE2 = {
    "roll": {"lqr": (5.9, 0.0, 0.0041), "smc-bs": (3.7, 0.0, 0.0014)},
    "pitch": {"lqr": (6.5, 0.0, 0.0032), "smc-bs": (3.8, 0.0, 0.0012)},
    "yaw": {"lqr": (6.9, 0.0, 0.0054), "smc-bs": (4.5, 0.0, 0.0023)},
    "x": {"lqr": (7.6, 1.8, 0.0056), "smc-bs": (4.2, 0.0, 0.0016)},
    "y": {"lqr": (5.5, 1.9, 0.0071), "smc-bs": (3.0, 0.0, 0.0027)},
    "z": {"lqr": (4.8, 1.8, 0.0064), "smc-bs": (3.5, 0.0, 0.0021)},
}
VERDICTS = ("reproduced", "refuted", "depends on tuning")
PAPER_CONTROLLERS = ("smc-bs", "lqr", "backstepping", "pid")
# The paper prints overshoot to one decimal: its "0.0 %" means below 0.05 %. Our raw values are
# reported as measured (a 1e-8 % crossing shows as such); verdicts compare at the paper's precision.
ZERO_OVERSHOOT_PCT = 0.05


@dataclass
class Claim:
    """One claim of the paper and what our numbers say about it."""

    claim: str
    where: str
    verdict: str
    evidence: str


@dataclass
class Reproduction:
    """Everything ``reproduce`` computed and wrote."""

    directory: Path
    results: dict[str, Any] = field(default_factory=dict)
    claims: list[Claim] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


def segment_metrics(result: SimResult) -> dict[str, Any]:
    """Per reference segment and axis: step metrics; per axis: tracking-error integrals."""
    out: dict[str, Any] = {}
    for signal in ("x", "y", "z", "yaw"):
        i, ch = SIGNAL_INDEX[signal], SIGNAL_CHANNEL[signal]
        ref = result.reference[:, ch, 0]
        starts: list[int] = [0, *(int(k) + 1 for k in np.flatnonzero(np.diff(ref) != 0)), len(ref)]
        segments = []
        for a, b in itertools.pairwise(starts):
            y0 = float(result.state[max(a - 1, 0), i])
            if b - a < 2 or y0 == ref[a]:
                continue
            info = step_info(
                result.t[a:b] - result.t[a],
                result.state[a:b, i],
                y_initial=y0,
                y_final=float(ref[a]),
            )
            segments.append(
                {"from_s": float(result.t[a]), "target": float(ref[a]), **info.as_dict()}
            )
        out[signal] = {
            "segments": segments,
            "tracking": integral_errors(result.t, result.state[:, i] - ref),
        }
    return out


def sliding_variables(result: SimResult, gains: SMCBSGains) -> dict[str, np.ndarray]:
    """SMC-BS sliding variables s = q̇ − q̇_d − α (q_d − q) of the attitude and altitude."""
    alphas = {
        "roll": gains.alpha_phi,
        "pitch": gains.alpha_theta,
        "yaw": gains.alpha_psi,
        "z": gains.alpha_z,
    }
    out = {}
    for signal, alpha in alphas.items():
        i, ch = SIGNAL_INDEX[signal], SIGNAL_CHANNEL[signal]
        e = result.reference[:, ch, 0] - result.state[:, i]
        out[signal] = result.state[:, i + 1] - result.reference[:, ch, 1] - alpha * e
    return out


def _gains(controller: Any) -> dict[str, Any]:
    """The gains dataclass of a built-in controller, as a dictionary."""
    return asdict(controller.gains)


def _settling(m: dict[str, Any]) -> float | None:
    return m.get("settling_time_s")


def _table2_rows(metrics: dict[str, dict[str, dict[str, Any]]]) -> list[dict[str, Any]]:
    rows = []
    for signal, by_ctrl in PAPER_TABLE2.items():
        for ctrl, (ts, os_, sse) in by_ctrl.items():
            ours = metrics[ctrl][signal]
            for quantity, paper_value, key in (
                ("settling time (s)", ts, "settling_time_s"),
                ("overshoot (%)", os_, "overshoot_pct"),
                ("steady-state error (%)", sse, "steady_state_error_pct"),
            ):
                value = ours.get(key)
                rows.append(
                    {
                        "signal": signal,
                        "controller": ctrl,
                        "quantity": quantity,
                        "paper": paper_value,
                        "ours": value,
                        "difference": None if value is None else value - paper_value,
                    }
                )
    return rows


def _table2_wide(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Table 2's layout: a row per quantity and controller, a column per signal, with cells
    "paper → ours (difference)"."""
    wide: dict[tuple[str, str], dict[str, Any]] = {}
    for r in rows:
        key = (r["quantity"], r["controller"])
        row = wide.setdefault(key, {"quantity": r["quantity"], "controller": r["controller"]})
        diff = "" if r["difference"] is None else f" ({r['difference']:+.3g})"
        row[r["signal"]] = f"{_fmt(r['paper'])} → {_fmt(r['ours'])}{diff}"
    return list(wide.values())


def _fmt(value: Any) -> str:
    if value is None:
        return "not settled"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _markdown_table(rows: list[dict[str, Any]], columns: list[str]) -> str:
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_fmt(r[c]) for c in columns) + " |" for r in rows]
    return "\n".join(lines)


def _claims(res: dict[str, Any]) -> list[Claim]:
    claims = []
    coupled, literal = res["I"]["coupled"]["metrics"], res["I"]["paper-literal"]["metrics"]
    faster = [
        s
        for s in SIGNAL_INDEX
        if (_settling(coupled["smc-bs"][s]) or 1e9) <= (_settling(coupled["lqr"][s]) or 1e9)
    ]
    claims.append(
        Claim(
            "SMC-BS settles faster than LQR in every angle and position",
            "Scenario I, Table 2",
            "reproduced" if len(faster) == 6 else "depends on tuning",
            f"SMC-BS is faster in {len(faster)} of 6 signals ({', '.join(faster) or 'none'}) "
            "against an LQR with Bryson-rule weights; the paper gives no LQR weights, and a "
            "better-tuned LQR narrows the gap.",
        )
    )
    worst = max(coupled["smc-bs"][s]["overshoot_pct"] for s in SIGNAL_INDEX)
    claims.append(
        Claim(
            "SMC-BS has 0 % overshoot in all six signals",
            "Scenario I, coupled model",
            "refuted" if worst >= ZERO_OVERSHOOT_PCT else "reproduced",
            f"largest overshoot {worst:.1f} % (roll/pitch); zero overshoot in every signal is "
            "impossible in "
            "the coupled model from this initial state (proof in the report).",
        )
    )
    worst_lit = max(literal["smc-bs"][s]["overshoot_pct"] for s in SIGNAL_INDEX)
    slower = [
        s
        for s in SIGNAL_INDEX
        if (_settling(literal["smc-bs"][s]) or 1e9) > PAPER_TABLE2[s]["smc-bs"][0]
    ]
    claims.append(
        Claim(
            "SMC-BS has 0 % overshoot in all six signals, within Table 2's settling times",
            "Scenario I, paper-literal eq. (6) reading",
            "reproduced" if worst_lit < ZERO_OVERSHOOT_PCT and not slower else "refuted",
            f"largest overshoot {worst_lit:.3g} %; signals slower than Table 2: "
            f"{', '.join(slower) or 'none'}.",
        )
    )
    two = res["II"]["metrics"]
    rms = {
        c: sum(two[c][s]["tracking"]["rms"] for s in ("x", "y", "z"))
        for c in ("smc-bs", "backstepping")
    }
    claims.append(
        Claim(
            "SMC-BS tracks better than classical backstepping",
            "Scenario II",
            "reproduced" if rms["smc-bs"] < rms["backstepping"] else "depends on tuning",
            f"sum of x, y, z RMS tracking errors: SMC-BS {rms['smc-bs']:.3f} m, backstepping "
            f"{rms['backstepping']:.3f} m; both tuned by the same search on Scenario I.",
        )
    )
    three = res["III"]["metrics"]
    ts_s, ts_p = _settling(three["smc-bs"]["z"]), _settling(three["pid"]["z"])
    ratio = None if ts_s is None or ts_p is None else ts_s / ts_p
    os_s = three["smc-bs"]["z"]["overshoot_pct"]
    verdict = (
        "reproduced"
        if ratio is not None and ratio <= 0.5 and os_s < ZERO_OVERSHOOT_PCT
        else "depends on tuning"
    )
    claims.append(
        Claim(
            "SMC-BS reaches the altitude in half the time of PID, with zero overshoot",
            "Scenario III",
            verdict,
            f"settling SMC-BS {_fmt(ts_s)} s, PID {_fmt(ts_p)} s (ratio {_fmt(ratio)}); "
            "SMC-BS overshoot "
            f"{os_s:.3g} %, PID {three['pid']['z']['overshoot_pct']:.3g} %.",
        )
    )
    gap = res["IV"]["disturbance_effect"]
    visible = {k: v for k, v in gap.items() if v > 0.02}
    claims.append(
        Claim(
            "noise and disturbance are invisible in the states",
            "Scenario IV",
            "refuted" if visible else "reproduced",
            "largest difference between the runs with and without disturbance after 3 s: "
            + ", ".join(f"{k} {v:.3g}" for k, v in gap.items())
            + " (rad or m); over 0.02 counts as visible.",
        )
    )
    return claims


def _proof() -> str:
    return (
        "**Why zero overshoot in every signal is impossible in the coupled model (Scenario I).** "
        "No overshoot means φ, θ, ψ each stay in [−1, 0] rad on their way from −1 to 0. There "
        "sin θ ≤ 0, sin ψ ≤ 0, sin φ ≤ 0 and cos ψ > 0, so the y thrust direction "
        "u_y = cos φ sin θ sin ψ − sin φ cos ψ is a sum of two non-negative terms: u_y ≥ 0. With "
        "U1 ≥ 0, ÿ = u_y U1/m − (K6 l/m) ẏ ≥ −(K6 l/m) ẏ, and from rest (ẏ(0) = 0) this gives "
        "ẏ(t) ≥ 0 for all t: y never falls below its initial 1 m and cannot be regulated to 0. "
        "So some angle must cross zero — overshoot — for y to return; the figures show roll and "
        "pitch doing exactly that. In the paper-literal reading u_y is an input and the argument "
        "does not apply."
    )


def _image_html(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img alt="{path.stem}" src="data:image/png;base64,{data}" style="max-width:100%">'


def _html(markdown_blocks: list[tuple[str, str]], title: str) -> str:
    body = []
    for kind, text in markdown_blocks:
        if kind == "h":
            body.append(f"<h2>{text}</h2>")
        elif kind == "p":
            body.append(f"<p>{text.replace('**', '')}</p>")
        elif kind == "img":
            body.append(_image_html(Path(text)))
        elif kind == "table":
            lines = [ln for ln in text.splitlines() if not ln.startswith("|---")]
            cells = [[c.strip() for c in ln.strip("|").split("|")] for ln in lines]
            head = "".join(f"<th>{c}</th>" for c in cells[0])
            rows = "".join(
                "<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in cells[1:]
            )
            body.append(f"<table><tr>{head}</tr>{rows}</table>")
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.45}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px}"
        "th{background:#eee}"
    )
    return (
        f"<!doctype html><html><head><meta charset='utf-8'><title>{title}</title>"
        f"<style>{style}</style></head><body><h1>{title}</h1>{''.join(body)}</body></html>\n"
    )


def reproduce(
    directory: Path, progress: Callable[[str], None] = lambda message: None
) -> Reproduction:
    """Run the four scenarios, compute the metrics and write figures, tables and the report."""
    out = Reproduction(Path(directory))
    d = out.directory
    res: dict[str, Any] = {}

    one = scenarios.load("I")
    res["I"] = {}
    for variant in ("coupled", "paper-literal"):
        progress(f"Scenario I ({variant})")
        runs = {c: one.run(c, variant=variant) for c in one.controllers}
        res["I"][variant] = {
            "metrics": {c: regulation_metrics(r, one.initial_state) for c, r in runs.items()},
            "status": {c: r.message() for c, r in runs.items()},
        }
        tag = "coupled" if variant == "coupled" else "literal"
        out.files += figures.plot_responses(
            runs, d / f"fig2_{tag}", title=f"Fig. 2 — Scenario I, {variant} model"
        )
        out.files += figures.plot_inputs(
            runs, d / f"inputs_I_{tag}", title=f"Scenario I inputs, {variant} model"
        )

    progress("Scenario II")
    two = scenarios.load("II")
    runs = {c: two.run(c) for c in two.controllers}
    res["II"] = {
        "metrics": {c: segment_metrics(r) for c, r in runs.items()},
        "status": {c: r.message() for c, r in runs.items()},
    }
    out.files += figures.plot_responses(
        runs,
        d / "fig3_positions",
        title="Fig. 3 — Scenario II positions",
        signals=[figures.SIGNALS[i] for i in (5, 3, 4)],
    )
    out.files += figures.plot_responses(
        runs, d / "fig4_angles", title="Fig. 4 — Scenario II angles", signals=figures.SIGNALS[:3]
    )

    progress("Scenario III")
    three = scenarios.load("III")
    runs = {c: three.run(c) for c in three.controllers}
    res["III"] = {
        "metrics": {
            c: {"z": step_info(r.t, r.state[:, 6], y_initial=0.0, y_final=2.0).as_dict()}
            for c, r in runs.items()
        }
    }
    out.files += figures.plot_responses(
        runs,
        d / "fig5_altitude",
        title="Fig. 5 — Scenario III altitude",
        signals=[figures.SIGNALS[5]],
    )

    progress("Scenario IV")
    four = scenarios.load("IV")
    runs = {case.name: four.run("smc-bs", case) for case in four.cases}
    clean, noisy = runs["without disturbance"], runs["with disturbance"]
    late = clean.t >= 3.0
    gap = {
        s: float(
            np.abs(noisy.state[late, SIGNAL_INDEX[s]] - clean.state[late, SIGNAL_INDEX[s]]).max()
        )
        for s in ("roll", "pitch", "yaw", "z")
    }
    res["IV"] = {
        "metrics": {name: regulation_metrics(r, four.initial_state) for name, r in runs.items()},
        "disturbance_effect": gap,
        "noise": {"variance_rad2": [7.90e-3, 8.80e-3, 8.99e-3], "sample_period_s": 1e-3},
    }
    out.files += figures.plot_responses(
        runs, d / "fig6_angles", title="Fig. 6 — Scenario IV angles", signals=figures.SIGNALS[:3]
    )
    out.files += figures.plot_responses(
        runs,
        d / "fig7_altitude",
        title="Fig. 7 — Scenario IV altitude",
        signals=[figures.SIGNALS[5]],
    )
    sliding = {name: sliding_variables(r, SMCBSGains()) for name, r in runs.items()}
    out.files += figures.plot_series(
        clean.t, sliding, d / "sliding_IV", title="Scenario IV sliding variables"
    )
    out.files += figures.plot_inputs(runs, d / "inputs_IV", title="Scenario IV inputs")

    out.claims = _claims(res)
    res_json = {
        "scenarios": {
            "I": res["I"]["coupled"]["metrics"],
            "I-paper-literal": res["I"]["paper-literal"]["metrics"],
            "II": res["II"]["metrics"],
            "III": res["III"]["metrics"],
            "IV": res["IV"]["metrics"],
        },
        "scenario_IV_disturbance_effect": gap,
        "claims": [asdict(c) for c in out.claims],
        "model_variants": ["coupled", "paper-literal"],
        "parameters": asdict(one.params),
        "gains": {c: _gains(one.controller(c)) for c in PAPER_CONTROLLERS},
        "seeds": {"IV": four.seed},
        "versions": {
            "quadtrack": quadtrack.__version__,
            "numpy": np.__version__,
            "numba": numba.__version__,
            "python": platform.python_version(),
        },
    }
    out.results = res_json
    out.files.append(write_json(d / "results.json", res_json))

    blocks: list[tuple[str, str]] = []
    for variant, tag in (("coupled", "coupled"), ("paper-literal", "literal")):
        rows = _table2_rows(res["I"][variant]["metrics"])
        with atomic_path(d / f"table2_{tag}.csv") as tmp, tmp.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        out.files.append(d / f"table2_{tag}.csv")
        table = _markdown_table(_table2_wide(rows), ["quantity", "controller", *SIGNAL_INDEX])
        out.files.append(
            write_text(d / f"table2_{tag}.md", f"# Table 2, {variant} model\n\n{table}\n")
        )
        blocks += [
            ("h", f"Table 2 — Scenario I, {variant} model"),
            ("table", table),
            ("img", str(d / f"fig2_{tag}.png")),
        ]
    claim_rows = [asdict(c) for c in out.claims]
    blocks = [
        ("h", "The paper's claims"),
        ("table", _markdown_table(claim_rows, ["claim", "where", "verdict", "evidence"])),
        ("p", _proof()),
        *blocks,
    ]
    blocks += [
        ("h", "Scenario II — tracking"),
        ("img", str(d / "fig3_positions.png")),
        ("img", str(d / "fig4_angles.png")),
        ("h", "Scenario III — altitude"),
        ("img", str(d / "fig5_altitude.png")),
        ("h", "Scenario IV — noise and disturbance"),
        (
            "p",
            "Noise: variances 7.90e-3, 8.80e-3, 8.99e-3 rad² per sample at 1 kHz on the measured "
            "φ, θ, ψ (the paper's 'mW'); its effect scales with the sample rate "
            "(power spectral density = variance × sample period). Disturbance: sin(2t) m/s² on z̈.",
        ),
        ("img", str(d / "fig6_angles.png")),
        ("img", str(d / "fig7_altitude.png")),
        ("img", str(d / "sliding_IV.png")),
        ("img", str(d / "inputs_IV.png")),
    ]
    md = ["# quadtrack reproduction of 'Tracking Control Design for Quadrotor UAV'", ""]
    for kind, text in blocks:
        md.append(
            {
                "h": f"## {text}",
                "p": text,
                "table": text,
                "img": f"![{Path(text).stem}]({Path(text).name})",
            }[kind]
        )
        md.append("")
    out.files.append(write_text(d / "report.md", "\n".join(md)))
    out.files.append(write_text(d / "report.html", _html(blocks, "quadtrack reproduction")))
    return out


def summary_lines(rep: Reproduction) -> list[str]:
    """A short terminal summary: one line per claim."""
    return [f"{c.verdict:<18} {c.claim} ({c.where})" for c in rep.claims]


__all__ = ["VERDICTS", "Claim", "Reproduction", "reproduce", "summary_lines"]
