"""quadtrack: design, simulate and compare quadrotor flight controllers.

The names below are imported on first use (PEP 562), so ``import quadtrack`` and the command
line start without loading numba, SciPy or Matplotlib.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from quadtrack._version import __version__

# name -> (module, its name there)
_EXPORTS = {
    "Disturbance": ("quadtrack.disturbances", "Disturbance"),
    "Event": ("quadtrack.engine.result", "Event"),
    "Ground": ("quadtrack.ground", "Ground"),
    "MeasurementNoise": ("quadtrack.disturbances", "MeasurementNoise"),
    "QuadrotorParams": ("quadtrack.params", "QuadrotorParams"),
    "Reference": ("quadtrack.references", "Reference"),
    "Segment": ("quadtrack.references", "Segment"),
    "SimResult": ("quadtrack.engine.result", "SimResult"),
    "Status": ("quadtrack.engine.result", "Status"),
    "Stepper": ("quadtrack.engine.stepper", "Stepper"),
    "load_results": ("quadtrack.storage", "load"),
    "save_results": ("quadtrack.storage", "save"),
    "simulate": ("quadtrack.engine.simulate", "simulate"),
    "step_info": ("quadtrack.metrics", "step_info"),
    "tracking_metrics": ("quadtrack.metrics", "tracking_metrics"),
    "Trajectory": ("quadtrack.references", "Trajectory"),
}
_MODULES = ("controllers", "dynamics", "interop", "metrics", "references", "scenarios")

if TYPE_CHECKING:
    from quadtrack import controllers, dynamics, interop, metrics, references, scenarios
    from quadtrack.disturbances import Disturbance, MeasurementNoise
    from quadtrack.engine.result import Event, SimResult, Status
    from quadtrack.engine.simulate import simulate
    from quadtrack.engine.stepper import Stepper
    from quadtrack.ground import Ground
    from quadtrack.metrics import step_info, tracking_metrics
    from quadtrack.params import QuadrotorParams
    from quadtrack.references import Reference, Segment, Trajectory
    from quadtrack.storage import load as load_results
    from quadtrack.storage import save as save_results


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        module, attr = _EXPORTS[name]
        value = getattr(importlib.import_module(module), attr)
    elif name in _MODULES:
        value = importlib.import_module(f"quadtrack.{name}")
    else:
        raise AttributeError(f"module 'quadtrack' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_EXPORTS, *_MODULES])


__all__ = [
    "Disturbance",
    "Event",
    "Ground",
    "MeasurementNoise",
    "QuadrotorParams",
    "Reference",
    "Segment",
    "SimResult",
    "Status",
    "Stepper",
    "Trajectory",
    "__version__",
    "controllers",
    "dynamics",
    "interop",
    "load_results",
    "metrics",
    "references",
    "save_results",
    "scenarios",
    "simulate",
    "step_info",
    "tracking_metrics",
]
