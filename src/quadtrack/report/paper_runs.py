"""The paper's four scenarios flown with one gain set, and what the report measures of them:
step and segment metrics, the disturbance's effect in Scenario IV and the SMC-BS sliding
variables; the shipped tuned gains (``tuned_gains.toml``)."""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Callable, Mapping
from importlib import resources
from typing import Any

import numpy as np

from quadtrack import scenarios
from quadtrack.controllers import SMCBSGains
from quadtrack.engine.result import SimResult
from quadtrack.metrics import (
    SIGNAL_CHANNEL,
    SIGNAL_INDEX,
    integral_errors,
    regulation_metrics,
    signal_segments,
    step_info,
)
from quadtrack.report.table2 import SETTLING_BAND
from quadtrack.scenarios import Case, Scenario

PAPER_CONTROLLERS = ("smc-bs", "lqr", "backstepping", "pid")


GAIN_SETS = ("default", "tuned")


UNITS = {"roll": "rad", "pitch": "rad", "yaw": "rad", "x": "m", "y": "m", "z": "m"}


def disturbance_effect(
    clean: SimResult, disturbed: SimResult, initial: np.ndarray
) -> dict[str, dict[str, Any]]:
    """Per moving signal: the largest |with − without| after the undisturbed transient.

    The transient ends at the undisturbed run's settling time of that signal; the band is the
    signal's settling band, 2 % of its step. Units are the signal's (rad or m).
    """
    out: dict[str, dict[str, Any]] = {}
    clean_metrics = regulation_metrics(clean, initial)
    for signal, m in clean_metrics.items():
        if m.get("moved", True) is False:
            continue
        i = SIGNAL_INDEX[signal]
        step = abs(float(clean.reference[-1, SIGNAL_CHANNEL[signal], 0]) - float(initial[i]))
        after = m["settling_time_s"]
        late = clean.t >= (math.inf if after is None else after)
        gap = np.abs(disturbed.state[late, i] - clean.state[late, i])
        out[signal] = {
            "after_s": after,
            "max_difference": float(gap.max()) if gap.size else None,
            "band": SETTLING_BAND * step,
            "unit": UNITS[signal],
        }
    return out


def segment_metrics(result: SimResult) -> dict[str, Any]:
    """Per reference segment and axis: step metrics (:func:`quadtrack.metrics.signal_segments`,
    as every command measures them); per axis: tracking-error integrals."""
    out: dict[str, Any] = {}
    for signal in ("x", "y", "z", "yaw"):
        i, ch = SIGNAL_INDEX[signal], SIGNAL_CHANNEL[signal]
        ref = result.reference[:, ch, 0]
        y = result.state[:, i]
        out[signal] = {
            "segments": signal_segments(result.t, y, ref, float(y[0])),
            "tracking": integral_errors(result.t, y - ref),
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


def tuned_gains() -> dict[str, Any]:
    """The shipped tuned gains: ``search`` (how), ``objective`` and ``gains`` per controller."""
    text = resources.files("quadtrack.report").joinpath("tuned_gains.toml").read_text("utf-8")
    data: dict[str, Any] = tomllib.loads(text)
    return data


def with_gains(scenario: Scenario, gains: Mapping[str, Mapping[str, Any]]) -> Scenario:
    """``scenario`` with the gains of the controllers in ``gains`` replaced."""
    merged = {**scenario.gains, **{c: dict(g) for c, g in gains.items()}}
    return dataclasses.replace(scenario, gains=merged)


def _run_set(
    gains: Mapping[str, Mapping[str, Any]], progress: Callable[[str], None], tag: str
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Every scenario with one gain set: (metrics, runs and the scenarios they came from)."""
    met: dict[str, Any] = {"I": {}}
    runs: dict[str, Any] = {"I": {}}
    one = with_gains(scenarios.load("I"), gains)
    for variant in ("coupled", "paper-literal"):
        progress(f"Scenario I ({variant}, {tag} gains)")
        r = {c: one.run(c, variant=variant) for c in one.controllers}
        runs["I"][variant] = r
        met["I"][variant] = {c: regulation_metrics(x, one.initial_state) for c, x in r.items()}
    progress(f"Scenario II ({tag} gains)")
    two = with_gains(scenarios.load("II"), gains)
    runs["II"] = {c: two.run(c) for c in two.controllers}
    met["II"] = {c: segment_metrics(x) for c, x in runs["II"].items()}
    progress(f"Scenario III ({tag} gains)")
    three = with_gains(scenarios.load("III"), gains)
    runs["III"] = {c: three.run(c) for c in three.controllers}
    met["III"] = {
        c: {
            "z": step_info(
                x.t,
                x.state[:, 6],
                y_initial=float(three.initial_state[6]),
                y_final=float(x.reference[-1, SIGNAL_CHANNEL["z"], 0]),
            ).as_dict()
        }
        for c, x in runs["III"].items()
    }
    progress(f"Scenario IV ({tag} gains)")
    four = with_gains(scenarios.load("IV"), gains)
    runs["IV"] = {case.name: four.run("smc-bs", case) for case in four.cases}
    clean_case, disturbed_case = _iv_cases(four)
    clean, disturbed = runs["IV"][clean_case.name], runs["IV"][disturbed_case.name]
    met["IV"] = {
        "metrics": {n: regulation_metrics(x, four.initial_state) for n, x in runs["IV"].items()},
        "disturbance_effect": disturbance_effect(clean, disturbed, four.initial_state),
    }
    runs["scenarios"] = {"I": one, "II": two, "III": three, "IV": four}
    return met, runs


def _final_reference(result: SimResult) -> np.ndarray:
    """The state a run's reference ends at (positions and angles; rates 0), shape (12,)."""
    r = result.reference[-1, :, 0]
    target = np.zeros(12)
    for signal, i in SIGNAL_INDEX.items():
        target[i] = r[SIGNAL_CHANNEL[signal]]
    return target


def _iv_cases(four: Scenario) -> tuple[Case, Case]:
    """Scenario IV's case without noise and disturbance, and the first one with them."""
    clean = next(c for c in four.cases if c.noise is None and c.disturbance is None)
    disturbed = next(c for c in four.cases if c is not clean)
    return clean, disturbed


CHANNEL_UNITS = {"phi": "rad/s²", "theta": "rad/s²", "psi": "rad/s²", "z": "m/s²", "x": "m/s²",
                 "y": "m/s²"}  # fmt: skip


SYMBOLS = {"phi": "φ", "theta": "θ", "psi": "ψ", "z": "z", "x": "x", "y": "y"}


def noise_and_disturbance(case: Case) -> str:
    """Scenario IV's noise and disturbance in words, read from the scenario's case."""
    parts = []
    if case.noise is not None:
        variances = ", ".join(
            f"{SYMBOLS.get(k, k)} {v:.3g} rad²" for k, v in case.noise.variance.items()
        )
        period = case.noise.sample_period
        parts.append(
            f"Noise ({case.name!r}): variances {variances} per sample, a new sample every "
            f"{period * 1e3:g} ms ({1.0 / period:g} Hz) on the measured angles (the paper's "
            "'mW' read as variances); its effect scales with the sample rate (power spectral "
            "density = variance × sample period)."
        )
    if case.disturbance is not None:
        terms = [
            f"{w.amplitude:g} sin({w.omega:g} t{f' + {w.phase:g}' if w.phase else ''}) "
            f"{CHANNEL_UNITS.get(w.channel, '')} on the {SYMBOLS.get(w.channel, w.channel)} "
            "acceleration"
            for w in case.disturbance.sinusoids
        ]
        terms += [
            f"a bias of {v:g} {CHANNEL_UNITS.get(k, '')} on the {SYMBOLS.get(k, k)} acceleration"
            for k, v in case.disturbance.bias.items()
        ]
        parts.append(f"Disturbance: {'; '.join(terms) or 'none'}.")
    return " ".join(parts) or f"Case {case.name!r} has neither noise nor disturbance."
