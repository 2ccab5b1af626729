"""Property tests: random valid scenarios never crash; random gains never give a NaN metric."""

from __future__ import annotations

import json
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quadtrack import controllers, scenarios
from quadtrack.engine.result import Status
from quadtrack.metrics import regulation_metrics

SETTINGS = settings(max_examples=25, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
angle = st.floats(-1.2, 1.2)
offset = st.floats(-3.0, 3.0)


@st.composite
def valid_scenarios(draw: st.DrawFn) -> dict[str, object]:
    dt = draw(st.sampled_from([0.001, 0.002, 0.005]))
    data: dict[str, object] = {
        "name": "random",
        "duration": dt * draw(st.integers(10, 300)),
        "dt": dt,
        "integrator": draw(st.sampled_from(["rk4", "rk2", "euler"])),
        "record_every": draw(st.integers(1, 5)),
        # The compiled laws: they take every setting drawn here (a Python controller refuses
        # disturbances, the literal variant and a control period of its own in one line).
        "controllers": [draw(st.sampled_from(controllers.LAWS))],
        "variant": draw(st.sampled_from(["coupled", "paper-literal"])),
        "seed": draw(st.integers(0, 2**31)),
        "vehicle": {"preset": draw(st.sampled_from(["paper", "os4"]))},
        "initial": {
            "phi": draw(angle),
            "theta": draw(angle),
            "psi": draw(angle),
            "x": draw(offset),
            "y": draw(offset),
            "z": draw(offset),
        },
        "reference": [
            {
                "channel": "z",
                "segments": [
                    {
                        "start": 0.0,
                        "target": draw(offset),
                        "duration": draw(st.floats(0.01, 1.0)),
                        "shape": draw(st.sampled_from(["step", "ramp", "minimum-jerk"])),
                    }
                ],
            }
        ],
    }
    if draw(st.booleans()):
        data["control_period"] = dt * draw(st.integers(1, 5))
    if draw(st.booleans()):
        data["noise"] = {"sample_period": dt, "variance": {"phi": draw(st.floats(0.0, 1e-3))}}
    if draw(st.booleans()):
        data["disturbance"] = {"sinusoids": [{"channel": draw(st.sampled_from(["z", "x", "phi"])),
                                              "amplitude": draw(st.floats(-5.0, 5.0)),
                                              "omega": draw(st.floats(0.0, 20.0))}]}  # fmt: skip
    if data["controllers"] == ["pd"]:
        data["position_control"] = False
    return data


def _assert_reported(result: object, scenario: scenarios.Scenario) -> None:
    status = result.statuses()[0]  # type: ignore[attr-defined]
    assert isinstance(status, Status)
    assert np.all(np.isfinite(result.state))  # type: ignore[attr-defined]
    assert result.message()  # type: ignore[attr-defined]
    if status is Status.COMPLETED:
        metrics = regulation_metrics(result, scenario.initial_state)  # type: ignore[arg-type]
        json.dumps(metrics, allow_nan=False)  # raises on NaN or infinity


@SETTINGS
@given(valid_scenarios())
def test_random_valid_scenarios_never_crash(data: dict[str, object]) -> None:
    scenario = scenarios.parse(data, "random")
    _assert_reported(scenario.run(scenario.controllers[0]), scenario)


@SETTINGS
@given(
    st.sampled_from(["smc-bs", "backstepping", "pid", "pd"]),
    st.lists(st.floats(-3.0, 3.0), min_size=30, max_size=30),
)
def test_random_gains_run_or_are_reported_never_nan(name: str, logs: list[float]) -> None:
    gains_cls = controllers.REGISTRY[name].gains
    skip = {"switching", "max_tilt_deg", "min_tilt_cos", "min_thrust", "filter_hz"}
    fields = [f for f in gains_cls.__dataclass_fields__ if f not in skip]
    defaults = gains_cls()
    gains = {f: getattr(defaults, f) * math.exp(logs[k % 30]) for k, f in enumerate(fields)
             if isinstance(getattr(defaults, f), float)}  # fmt: skip
    data = {"name": "gains", "duration": 2.0, "record_every": 10, "controllers": [name],
            "position_control": name != "pd", "gains": {name: gains},
            "initial": {"phi": -0.8, "theta": 0.6, "x": 1.0, "z": -1.0}}  # fmt: skip
    scenario = scenarios.parse(data, "gains")
    _assert_reported(scenario.run(name), scenario)
