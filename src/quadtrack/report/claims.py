"""The paper's claims, the rule that judges each (a rule that can go either way), the verdict
from the default and the tuned gains, and the report's section that states them.

Holds with both gain sets: *reproduced*; fails with both: *refuted*; otherwise *depends on
tuning*, saying which way."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadtrack.metrics import (
    SIGNAL_INDEX,
)
from quadtrack.report.formatting import _fmt, _label, _list, _markdown_table
from quadtrack.report.paper_runs import PAPER_CONTROLLERS
from quadtrack.report.table2 import PAPER_TABLE2, SETTLING_BAND

VERDICTS = ("reproduced", "refuted", "depends on tuning")


# The paper prints overshoot to one decimal: its "0.0 %" means below 0.05 %. Our raw values are
# reported as measured (a 1e-8 % crossing shows as such); verdicts compare at the paper's precision.
ZERO_OVERSHOOT_PCT = 0.05


@dataclass(frozen=True)
class Judgement:
    """Whether a claim's rule holds for one set of metrics, and the numbers that decide it."""

    holds: bool
    evidence: str


@dataclass
class Claim:
    """One claim of the paper, its rule, and what our numbers say about it."""

    claim: str
    where: str
    rule: str
    verdict: str  # one of VERDICTS
    how: str  # which way a "depends on tuning" goes, or "holds/fails with both gain sets"
    default: str  # evidence with the default gains
    tuned: str  # evidence with the tuned gains


def _settling(m: Mapping[str, Any]) -> float:
    """Settling time [s]; a signal that never settles counts as infinitely slow."""
    value = m.get("settling_time_s")
    return math.inf if value is None else float(value)


def faster_than_lqr(smc: Mapping[str, Any], lqr: Mapping[str, Any]) -> Judgement:
    """Every one of the six settling times of SMC-BS shorter than LQR's."""
    faster: list[str] = []
    slower: list[str] = []
    for s in SIGNAL_INDEX:
        a, b = _settling(smc[s]), _settling(lqr[s])
        (faster if a < b else slower).append(f"{s} {_fmt_time(a)} vs {_fmt_time(b)} s")
    return Judgement(
        not slower,
        f"SMC-BS shorter in {len(faster)} of 6 ({_list(faster)}); not shorter: {_list(slower)}.",
    )


def _fmt_time(value: float) -> str:
    return "not settled" if math.isinf(value) else _fmt(value)


def zero_overshoot(smc: Mapping[str, Any], table2_settling: bool = False) -> Judgement:
    """Every overshoot of SMC-BS 0.0 % at the paper's printed precision (below 0.05 %).

    With ``table2_settling`` every settling time must also be within Table 2's SMC-BS value.
    """
    worst = max(SIGNAL_INDEX, key=lambda s: float(smc[s]["overshoot_pct"]))
    over = [s for s in SIGNAL_INDEX if float(smc[s]["overshoot_pct"]) >= ZERO_OVERSHOOT_PCT]
    text = (
        f"largest overshoot {_fmt(float(smc[worst]['overshoot_pct']))} % ({worst}); "
        f"0.0 % at one decimal fails in: {_list(over)}"
    )
    holds = not over
    if table2_settling:
        late = [
            f"{s} {_fmt_time(_settling(smc[s]))} > {PAPER_TABLE2[s]['smc-bs'][0]} s"
            for s in SIGNAL_INDEX
            if _settling(smc[s]) > PAPER_TABLE2[s]["smc-bs"][0]
        ]
        text += f"; slower than Table 2: {_list(late)}"
        holds = holds and not late
    return Judgement(holds, text + ".")


def tracks_better(smc: Mapping[str, Any], other: Mapping[str, Any]) -> Judgement:
    """Sum of the x, y, z RMS tracking errors of SMC-BS below backstepping's."""
    a = sum(float(smc[s]["tracking"]["rms"]) for s in ("x", "y", "z"))
    b = sum(float(other[s]["tracking"]["rms"]) for s in ("x", "y", "z"))
    return Judgement(
        a < b,
        f"sum of x, y, z RMS errors: SMC-BS {_fmt(a)} m, backstepping {_fmt(b)} m "
        f"(ratio {_fmt(a / b)}).",
    )


def half_time_of_pid(smc: Mapping[str, Any], pid: Mapping[str, Any]) -> Judgement:
    """SMC-BS's altitude settling time at most half PID's, with zero overshoot."""
    a, b = _settling(smc), _settling(pid)
    ratio = a / b if math.isfinite(b) else (0.0 if math.isfinite(a) else math.inf)
    overshoot = float(smc["overshoot_pct"])
    return Judgement(
        ratio <= 0.5 and overshoot < ZERO_OVERSHOOT_PCT,
        f"settling SMC-BS {_fmt_time(a)} s, PID {_fmt_time(b)} s: ratio {_fmt_time(ratio)} "
        f"(needs ≤ 0.5); SMC-BS overshoot {_fmt(overshoot)} % (needs < {ZERO_OVERSHOOT_PCT} %), "
        f"PID {_fmt(float(pid['overshoot_pct']))} %.",
    )


def disturbance_invisible(effect: Mapping[str, Mapping[str, Any]]) -> Judgement:
    """After the transient, every signal's largest with/without difference inside its band."""
    parts, visible = [], []
    for signal, e in effect.items():
        gap, band, unit = e["max_difference"], float(e["band"]), e["unit"]
        if gap is None:
            parts.append(f"{signal} never settles without disturbance")
            visible.append(signal)
            continue
        parts.append(
            f"{signal} {_fmt(float(gap))} {unit} against {_fmt(band)} {unit} after "
            f"{_fmt(float(e['after_s']))} s"
        )
        if gap >= band:
            visible.append(signal)
    return Judgement(
        not visible,
        f"largest difference with − without disturbance: {'; '.join(parts)}; "
        f"visible (not below the band): {_list(visible)}.",
    )


def verdict(default: Judgement, tuned: Judgement) -> tuple[str, str]:
    """The verdict of a claim judged with the default and the tuned gains, and which way."""
    if default.holds and tuned.holds:
        return "reproduced", "holds with the default and with the tuned gains"
    if not default.holds and not tuned.holds:
        return "refuted", "fails with the default and with the tuned gains"
    if default.holds:
        return "depends on tuning", "holds with the default gains, fails with the tuned gains"
    return "depends on tuning", "fails with the default gains, holds with the tuned gains"


def blocked_positions(initial: np.ndarray, target: np.ndarray, variant: str) -> list[str]:
    """Position axes that cannot reach their target unless some angle overshoots.

    In the coupled model ``ẍ = u_x U1/m − c ẋ`` and ``ÿ = u_y U1/m − c ẏ`` with
    ``u_x = cφ sθ cψ + sφ sψ`` and ``u_y = cφ sθ sψ − sφ cψ``. Without overshoot each angle
    stays between its start and its target; if that interval lies within ``[−π/2, 0]`` or
    ``[0, π/2]`` the sign of its sine is fixed, and if both terms of ``u_x`` (or ``u_y``) then
    share one sign σ, ``σ u ≥ 0`` throughout. With ``U1 ≥ 0`` (rotors cannot pull) and a start
    with ``σ v ≥ 0`` the axis can only move towards σ: a target on the other side is out of
    reach. In the paper-literal model ``u_x, u_y`` are inputs and nothing is blocked.

    Parameters
    ----------
    initial, target : ndarray, shape (12,)
        Initial state and the regulation target (eq. 5 order).
    variant : str
        Model variant.

    Returns
    -------
    list of str
        ``"x"`` and/or ``"y"``.
    """
    if variant != "coupled":
        return []
    signs = []
    for i in (0, 2, 4):
        lo, hi = sorted((float(initial[i]), float(target[i])))
        if lo >= -math.pi / 2 and hi <= 0.0:
            signs.append(-1)
        elif lo >= 0.0 and hi <= math.pi / 2:
            signs.append(1)
        else:
            return []
    s_phi, s_theta, s_psi = signs
    terms = {"x": ((8, 9), (s_theta, s_phi * s_psi)), "y": ((10, 11), (s_theta * s_psi, -s_phi))}
    blocked = []
    for axis, ((p, v), (a, b)) in terms.items():
        if a == b and a * float(initial[v]) >= 0.0 and a * (target[p] - initial[p]) < 0.0:
            blocked.append(axis)
    return blocked


def _claims(res: Mapping[str, Any], blocked: list[str]) -> list[Claim]:
    """Judge every claim with both gain sets."""
    specs: list[tuple[str, str, str, Callable[[Mapping[str, Any]], Judgement]]] = [
        (
            "SMC-BS settles faster than LQR in every angle and position",
            "Scenario I, coupled model",
            "every one of the six 2 % settling times of SMC-BS shorter than LQR's",
            lambda g: faster_than_lqr(g["I"]["coupled"]["smc-bs"], g["I"]["coupled"]["lqr"]),
        ),
        (
            "SMC-BS has 0 % overshoot in all six signals",
            "Scenario I, coupled model",
            f"every overshoot below {ZERO_OVERSHOOT_PCT} % (0.0 % at the paper's one decimal)",
            lambda g: zero_overshoot(g["I"]["coupled"]["smc-bs"]),
        ),
        (
            "SMC-BS has 0 % overshoot in all six signals, within Table 2's settling times",
            "Scenario I, paper-literal eq. (6) reading",
            f"every overshoot below {ZERO_OVERSHOOT_PCT} % and every settling time at most "
            "Table 2's SMC-BS value",
            lambda g: zero_overshoot(g["I"]["paper-literal"]["smc-bs"], table2_settling=True),
        ),
        (
            "SMC-BS tracks better than classical backstepping",
            "Scenario II",
            "sum of the x, y, z RMS tracking errors of SMC-BS lower than backstepping's",
            lambda g: tracks_better(g["II"]["smc-bs"], g["II"]["backstepping"]),
        ),
        (
            "SMC-BS reaches the altitude in half the time of PID, with zero overshoot",
            "Scenario III",
            "z settling-time ratio SMC-BS / PID ≤ 0.5 and SMC-BS overshoot below "
            f"{ZERO_OVERSHOOT_PCT} %",
            lambda g: half_time_of_pid(g["III"]["smc-bs"]["z"], g["III"]["pid"]["z"]),
        ),
        (
            "noise and disturbance are invisible in the states",
            "Scenario IV",
            "after each signal's undisturbed settling time, the largest absolute with − without "
            f"difference below that signal's settling band ({SETTLING_BAND:.0%} of its step, in "
            "its unit)",
            lambda g: disturbance_invisible(g["IV"]["disturbance_effect"]),
        ),
    ]
    claims = []
    for claim, where, rule, judge in specs:
        d, t = judge(res["default"]), judge(res["tuned"])
        v, how = verdict(d, t)
        evidence_d = d.evidence
        if claim == "SMC-BS has 0 % overshoot in all six signals" and blocked:
            evidence_d += (
                f" From this initial state {' and '.join(blocked)} cannot reach its target "
                "unless an angle overshoots (proof below), so the rule must fail here."
            )
        claims.append(Claim(claim, where, rule, v, how, evidence_d, t.evidence))
    return claims


def _proof(blocked: list[str], initial: np.ndarray) -> str:
    """The impossibility argument, stated for the axes :func:`blocked_positions` found."""
    if not blocked:
        return (
            "**Zero overshoot in every signal is not ruled out** from this initial state: the "
            "sign argument of the coupled model (each angle's sine keeps its sign without "
            "overshoot, which fixes the sign of a thrust direction) blocks no position axis."
        )
    angles = ", ".join(
        f"{n} = {_fmt(float(initial[i]))}" for n, i in (("φ", 0), ("θ", 2), ("ψ", 4))
    )
    axes = " and ".join(blocked)
    return (
        f"**Why zero overshoot in every signal is impossible in the coupled model "
        f"(Scenario I).** From {angles} rad, no overshoot keeps each angle between its start and "
        "0, so each sine keeps the sign it starts with and every cosine stays positive. Then "
        "in u_x = cφ sθ cψ + sφ sψ and u_y = cφ sθ sψ − sφ cψ a direction whose two terms share "
        "one sign σ keeps it: σ u ≥ 0. With U1 ≥ 0 (rotors cannot pull), ÿ = u_y U1/m − "
        "(K6 l/m) ẏ from rest gives σ ẏ ≥ 0: the axis can only move towards σ. This blocks "
        f"{axes}, whose target lies the other way, so some angle must overshoot for it to "
        "return. In the paper-literal reading u_x, u_y are inputs and the argument does not "
        "apply."
    )


def _gain_sets_text(shipped: Mapping[str, Any]) -> str:
    s = shipped["search"]
    return (
        "Each claim is judged by its rule twice: with every controller's default gains, and "
        f"with every controller tuned by the same search ({s['sampler'].upper()}, seed "
        f"{s['seed']}, {s['trials']} trials from its defaults, objective {s['objective']!r} on "
        f"Scenario {s['scenario']}; gains shipped in tuned_gains.toml, regenerated by "
        "scripts/tune_paper_gains.py). Holds both times: reproduced; fails both times: refuted; "
        "otherwise: depends on tuning, which way said."
    )


def _objective_text(shipped: Mapping[str, Any]) -> str:
    """What the table of objective values below it holds."""
    s = shipped["search"]
    what = (
        ": the longest settling time of the signals that move [s] (the run's duration where one "
        "never settles) plus 0.1 × the largest overshoot [%]"
        if s["objective"] == "settling+overshoot"
        else ""
    )
    return (
        f"The search's objective, {s['objective']!r} on Scenario {s['scenario']}{what}; lower "
        "is better. Each controller's value with its default and with its tuned gains:"
    )


def _objective_rows(shipped: Mapping[str, Any]) -> list[dict[str, Any]]:
    return [
        {
            "controller": _label(c),
            "objective, default": float(shipped["objective"][c]["default"]),
            "objective, tuned": float(shipped["objective"][c]["tuned"]),
        }
        for c in PAPER_CONTROLLERS
    ]


def claims_blocks(
    claims: list[Claim], shipped: Mapping[str, Any], blocked: list[str], initial: np.ndarray
) -> list[tuple[str, str]]:
    """The report's section on the paper's claims: the verdicts, the impossibility argument
    (for the axes in ``blocked``, from the ``initial`` state of Scenario I) and the tuning
    search's objective with both gain sets (``shipped``: :func:`tuned_gains`)."""
    claim_rows = [
        {
            "claim": f"{c.claim} ({c.where})",
            "rule": c.rule,
            "verdict": f"**{c.verdict}**: {c.how}",
            "default gains": c.default,
            "tuned gains": c.tuned,
        }
        for c in claims
    ]
    return [
        ("h", "The paper's claims"),
        ("p", _gain_sets_text(shipped)),
        (
            "table",
            _markdown_table(
                claim_rows, ["claim", "rule", "verdict", "default gains", "tuned gains"]
            ),
        ),
        ("p", _proof(blocked, initial)),
        ("p", _objective_text(shipped)),
        (
            "table",
            _markdown_table(
                _objective_rows(shipped), ["controller", "objective, default", "objective, tuned"]
            ),
        ),
    ]
