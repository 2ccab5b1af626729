"""quadtrack: design, simulate and compare quadrotor flight controllers."""

from importlib.metadata import PackageNotFoundError, version

from quadtrack import dynamics
from quadtrack.engine.result import Event, SimResult, Status
from quadtrack.engine.simulate import simulate
from quadtrack.params import QuadrotorParams
from quadtrack.references import Reference, Segment
from quadtrack.storage import load, save

try:
    __version__ = version("quadtrack")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"

__all__ = [
    "Event",
    "QuadrotorParams",
    "Reference",
    "Segment",
    "SimResult",
    "Status",
    "__version__",
    "dynamics",
    "load",
    "save",
    "simulate",
]
