"""Controllers: the interface (:mod:`.base`) and the laws, by name.

=============== ============================================ =====================
name            class                                        gains
=============== ============================================ =====================
``smc-bs``      :class:`~quadtrack.controllers.smc_bs.SMCBS`  :class:`SMCBSGains`
``lqr``         :class:`~quadtrack.controllers.lqr.LQR`       :class:`LQRGains`
``backstepping`` :class:`Backstepping`                        :class:`BacksteppingGains`
``pid``         :class:`~quadtrack.controllers.pid.PID`       :class:`PIDGains`
``pd``          :class:`~quadtrack.controllers.pd.PD`         :class:`PDGains`
``sta-smc``     :class:`~quadtrack.controllers.sta_smc.STASMC` :class:`STASMCGains`
``ntsmc``       :class:`~quadtrack.controllers.ntsmc.NTSMC`   :class:`NTSMCGains`
``geometric``   :class:`Geometric`                            :class:`GeometricGains`
=============== ============================================ =====================
"""

from __future__ import annotations

from typing import Any

from quadtrack.controllers.backstepping import Backstepping, BacksteppingGains
from quadtrack.controllers.base import (
    SIGNALS,
    BoundController,
    Controller,
    FunctionController,
    controlled_signals,
    drives_position,
)
from quadtrack.controllers.geometric import Geometric, GeometricGains
from quadtrack.controllers.lqr import LQR, LQRGains
from quadtrack.controllers.ntsmc import NTSMC, NTSMCGains
from quadtrack.controllers.pd import PD, PDGains
from quadtrack.controllers.pid import PID, PIDGains
from quadtrack.controllers.smc_bs import SMCBS, SMCBSGains
from quadtrack.controllers.sta_smc import STASMC, STASMCGains
from quadtrack.errors import ConfigurationError
from quadtrack.layout import MEMORY_SIZE, ZERO_MEMORY

REGISTRY: dict[str, tuple[type[Any], type[Any]]] = {
    "smc-bs": (SMCBS, SMCBSGains),
    "lqr": (LQR, LQRGains),
    "backstepping": (Backstepping, BacksteppingGains),
    "pid": (PID, PIDGains),
    "pd": (PD, PDGains),
    "sta-smc": (STASMC, STASMCGains),
    "ntsmc": (NTSMC, NTSMCGains),
    "geometric": (Geometric, GeometricGains),
}

# Where each controller's default gains come from: the scenario a random search tuned them on
# (scripts/tune_defaults.py, one procedure for all six), or None for a design rule that saw no
# scenario. The leaderboard says which of its tables are in-sample for which defaults.
DEFAULTS_TUNED_ON: dict[str, str | None] = {
    "smc-bs": "I",
    "lqr": None,  # Bryson's rule on acceptable deviations (controllers/lqr.py)
    "backstepping": "I",
    "pid": "I",
    "pd": None,  # chosen poles: the engine's reference law
    "sta-smc": "I",
    "ntsmc": "I",
    "geometric": "I",
}


def make(name: str, gains: dict[str, Any] | None = None, **options: Any) -> Controller:
    """Build a controller by name with gain overrides, e.g. ``make("smc-bs", {"k2": 9.0})``."""
    if name not in REGISTRY:
        raise ConfigurationError(f"unknown controller {name!r}; allowed: {', '.join(REGISTRY)}")
    cls, gains_cls = REGISTRY[name]
    known = set(gains_cls.__dataclass_fields__)
    unknown = sorted(set(gains or {}) - known)
    if unknown:
        raise ConfigurationError(
            f"unknown {name} gain {unknown[0]!r}; allowed: {', '.join(sorted(known))}"
        )
    controller: Controller = cls(gains=gains_cls(**(gains or {})), **options)
    return controller


__all__ = [
    "DEFAULTS_TUNED_ON",
    "LQR",
    "MEMORY_SIZE",
    "NTSMC",
    "PD",
    "PID",
    "REGISTRY",
    "SIGNALS",
    "SMCBS",
    "STASMC",
    "ZERO_MEMORY",
    "Backstepping",
    "BacksteppingGains",
    "BoundController",
    "Controller",
    "FunctionController",
    "Geometric",
    "GeometricGains",
    "LQRGains",
    "NTSMCGains",
    "PDGains",
    "PIDGains",
    "SMCBSGains",
    "STASMCGains",
    "controlled_signals",
    "drives_position",
    "make",
]
