"""Which built-in scenario saved runs flew: a results file records neither the scenario's name
nor its vehicle, but the initial state, the duration and the reference identify a built-in one
(the figures of ``quadtrack plot`` and ``animate`` are then titled and scaled by it)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from quadtrack.engine.result import SimResult
from quadtrack.scenarios.builtins import BUILTIN
from quadtrack.scenarios.model import Scenario
from quadtrack.scenarios.schema import load


def match_builtin(results: Mapping[str, SimResult]) -> Scenario | None:
    """The built-in scenario the runs of a saved file flew, or None.

    A built-in matches when every run starts from its initial state, lasts its duration and
    follows its reference at every recorded sample (to 1e-9): a saved file records neither
    the scenario's name nor its vehicle, but these identify a built-in one.
    """
    runs = [r for r in results.values() if not r.is_batch and r.t.size]
    if not runs:
        return None
    for name in BUILTIN:
        scenario = load(name)
        if all(_flies(scenario, r) for r in runs):
            return scenario
    return None


def _flies(scenario: Scenario, result: SimResult) -> bool:
    duration = result.metadata.get("duration")
    if duration is not None and abs(float(duration) - scenario.duration) > 1e-9:
        return False
    if not np.allclose(result.state[0], scenario.initial_state, atol=1e-9, rtol=0.0):
        return False
    expected = np.asarray(scenario.reference.evaluate(result.t, scenario.params))
    return expected.shape == result.reference.shape and bool(
        np.allclose(expected, result.reference, atol=1e-9, rtol=0.0)
    )
