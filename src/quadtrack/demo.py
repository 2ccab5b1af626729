"""A short demonstration: the PD controller's take-off, yaw step and attitude recovery.

PD controls the attitude and the altitude and leaves x and y free, so the demo flies only what
it is built for: from a tilted start it levels out, climbs 1 m and turns 0.5 rad, and it is
judged on those four signals by their own step metrics (its horizontal drift is reported, not
plotted against a reference it does not follow).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import quadtrack as qt
from quadtrack.controllers import PD
from quadtrack.io import write_json
from quadtrack.metrics import step_info
from quadtrack.report.figures import SIGNALS, plot_inputs, plot_responses

# The signals PD tracks: roll, pitch, yaw and altitude (not x, y).
TRACKED = [SIGNALS[i] for i in (0, 1, 2, 5)]
STEP_AT = {"z": 0.0, "yaw": 3.0}  # when the climb and the yaw step start [s]


@dataclass
class DemoOutput:
    """Where the demo wrote its files, and a few summary lines."""

    directory: Path
    files: list[Path] = field(default_factory=list)
    summary: list[str] = field(default_factory=list)


def run_demo(directory: Path) -> DemoOutput:
    """Fly PD from a 0.1 rad tilt through a 1 m climb and a 0.5 rad yaw step; write files."""
    params = qt.QuadrotorParams.preset("paper")
    reference = qt.Reference(
        segments={
            "z": [qt.Segment(STEP_AT["z"], 1.0, 2.0, "minimum-jerk")],
            "psi": [qt.Segment(STEP_AT["yaw"], 0.5)],
        }
    )
    x0 = np.zeros(12)
    x0[[0, 2]] = (0.1, -0.1)
    results = {
        "pd": qt.simulate(
            PD(),
            params=params,
            initial_state=x0,
            reference=reference,
            duration=8.0,
            record_every=10,
        )
    }
    out = DemoOutput(directory)
    out.files += plot_responses(
        results, directory / "demo_responses", title="quadtrack demo: PD take-off and yaw step",
        signals=TRACKED,
    )  # fmt: skip
    out.files += plot_inputs(results, directory / "demo_inputs", title="quadtrack demo: inputs")
    summary = {}
    for name, result in results.items():
        final = result.state[-1]
        steps = {}
        lines = []
        for label, index, channel in (("z", 6, 3), ("yaw", 4, 2)):
            start = int(np.searchsorted(result.t, STEP_AT[label] - 1e-9))
            target = float(result.reference[-1, channel, 0])
            info = step_info(
                result.t[start:] - result.t[start],
                result.state[start:, index],
                y_initial=float(result.state[start, index]),
                y_final=target,
            ).as_dict()
            info["final_error"] = abs(float(final[index]) - target)
            steps[label] = info
            settled = info["settling_time_s"]
            lines.append(
                f"  {label} step from t = {result.t[start]:g} s: "
                + ("never settles" if settled is None else f"settles in {settled:.2f} s")
                + f", overshoot {info['overshoot_pct']:.2g} %, final error "
                f"{info['final_error']:.2g} {'m' if label == 'z' else 'rad'}"
            )
        tilt = float(np.abs(final[[0, 2]]).max())
        drift = float(np.hypot(final[8], final[10]))
        summary[name] = {
            "status": result.statuses()[0].name.lower(),
            "steps": steps,
            "final_tilt_rad": tilt,
            "horizontal_drift_m": drift,
            "final_state": dict(zip(qt.dynamics.STATE_NAMES, final.tolist(), strict=True)),
        }
        out.summary += [
            f"{name}: {result.message()}",
            *lines,
            f"  attitude levelled to {tilt:.2g} rad; x, y not controlled by PD (drifted "
            f"{drift:.2g} m while levelling)",
        ]
    out.files.append(write_json(directory / "demo.json", summary))
    return out
