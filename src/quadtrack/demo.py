"""A short demonstration job: take-off, yaw step and hover recovery with each controller."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import quadtrack as qt
from quadtrack.controllers import PD
from quadtrack.io import write_json
from quadtrack.report.figures import plot_inputs, plot_responses


@dataclass
class DemoOutput:
    """Where the demo wrote its files, and a few summary lines."""

    directory: Path
    files: list[Path] = field(default_factory=list)
    summary: list[str] = field(default_factory=list)


def run_demo(directory: Path) -> DemoOutput:
    """Simulate a tilted start, a 1 m climb and a 0.5 rad yaw step; write figures and JSON."""
    params = qt.QuadrotorParams.preset("paper")
    reference = qt.Reference(
        segments={
            "z": [qt.Segment(0.0, 1.0, 2.0, "minimum-jerk")],
            "psi": [qt.Segment(3.0, 0.5)],
        }
    )
    x0 = np.zeros(12)
    x0[[0, 2]] = (0.3, -0.2)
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
    out.files += plot_responses(results, directory / "demo_responses", title="quadtrack demo")
    out.files += plot_inputs(results, directory / "demo_inputs", title="quadtrack demo: inputs")
    summary = {}
    for name, result in results.items():
        final = result.state[-1]
        summary[name] = {
            "status": result.statuses()[0].name.lower(),
            "final_state": dict(zip(qt.dynamics.STATE_NAMES, final.tolist(), strict=True)),
        }
        out.summary.append(
            f"{name}: {result.message()}, z = {final[6]:.4f} m, psi = {final[4]:.4f} rad"
        )
    out.files.append(write_json(directory / "demo.json", summary))
    return out
