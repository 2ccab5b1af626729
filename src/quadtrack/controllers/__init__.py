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
``mpc``         :class:`~quadtrack.controllers.mpc.LinearMPC` :class:`LQRGains` (Q, R)
``mpc-path``    :class:`~quadtrack.controllers.mpc_path.PathMPC` :class:`LQRGains` (Q, R)
``nmpc``        :class:`~quadtrack.controllers.nmpc.NonlinearMPC` :class:`LQRGains` (Q, R)
=============== ============================================ =====================

Each name's :class:`~quadtrack.controllers.registry.Entry` in :data:`REGISTRY` builds it; the
eight compiled laws (:data:`LAWS`) run inside the engine's loop, the three MPCs from Python
once per sample for the whole batch. A user's own controller is named by a reference
(:func:`resolve`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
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
from quadtrack.controllers.mpc_options import MPCOptions, NMPCOptions
from quadtrack.controllers.ntsmc import NTSMC, NTSMCGains
from quadtrack.controllers.pd import PD, PDGains
from quadtrack.controllers.pid import PID, PIDGains
from quadtrack.controllers.registry import REFERENCE_FORMS, Entry, law_entry, load
from quadtrack.controllers.smc_bs import SMCBS, SMCBSGains
from quadtrack.controllers.sta_smc import STASMC, STASMCGains
from quadtrack.errors import ConfigurationError
from quadtrack.layout import MEMORY_SIZE, ZERO_MEMORY

# The compiled laws, flown inside the engine's loop (what `compare` ranks by default).
LAWS = ("smc-bs", "lqr", "backstepping", "pid", "pd", "sta-smc", "ntsmc", "geometric")


def _mpc(
    name: str, module: str, cls: str, options: type[Any], extra: str, unused: tuple[str, ...] = ()
) -> Entry:
    """A model predictive controller's entry: ``[gains.NAME]`` its Q and R (the LQR's
    weights), ``[options.NAME]`` the rest of its options but the ``unused`` ones; its module
    imported when built."""

    def build(gains: LQRGains, **chosen: Any) -> Any:
        import importlib

        return getattr(importlib.import_module(module), cls)(
            options(weights=gains, **chosen), name=name
        )

    defaults = {
        f.name: f.default
        for f in dataclasses.fields(options)
        if f.name != "weights" and f.name not in unused
    }
    return Entry(name, build, LQRGains, defaults, python=True, requires=extra)


# The OSQP options NMPCOptions inherits and IPOPT does not read: not offered in [options.nmpc].
NLP_UNUSED = ("eps_abs", "eps_rel", "max_iter", "polishing", "unconstrained_first")

# Every controller a scenario or a command can name without a reference to a file.
REGISTRY: dict[str, Entry] = {
    "smc-bs": law_entry(SMCBS, SMCBSGains),
    "lqr": law_entry(LQR, LQRGains),
    "backstepping": law_entry(Backstepping, BacksteppingGains),
    "pid": law_entry(PID, PIDGains),
    "pd": law_entry(PD, PDGains),
    "sta-smc": law_entry(STASMC, STASMCGains),
    "ntsmc": law_entry(NTSMC, NTSMCGains),
    "geometric": law_entry(Geometric, GeometricGains),
    "mpc": _mpc("mpc", "quadtrack.controllers.mpc", "LinearMPC", MPCOptions, "mpc"),
    "mpc-path": _mpc("mpc-path", "quadtrack.controllers.mpc_path", "PathMPC", MPCOptions, "mpc"),
    "nmpc": _mpc(
        "nmpc", "quadtrack.controllers.nmpc", "NonlinearMPC", NMPCOptions, "nmpc", NLP_UNUSED
    ),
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
    "mpc": None,  # the LQR's weights
    "mpc-path": None,
    "nmpc": None,
}


def resolve(name: str, known: Mapping[str, Entry] | None = None, base: Path | None = None) -> Entry:
    """The entry ``name`` stands for: a built-in name, one of ``known`` (a scenario's own), or a
    reference ``path/to/file.py:ATTRIBUTE`` / ``package.module:ATTRIBUTE``
    (:func:`quadtrack.controllers.registry.load`, a relative path from ``base``)."""
    if name in REGISTRY:
        return REGISTRY[name]
    if known is not None and name in known:
        return known[name]
    if ":" in name:
        return load(name, base)
    allowed = [*REGISTRY, *(known or {})]
    raise ConfigurationError(
        f"unknown controller {name!r}; allowed: {', '.join(allowed)}, or your own as "
        f"{REFERENCE_FORMS}"
    )


def make(name: str, gains: dict[str, Any] | None = None, **options: Any) -> Any:
    """Build a controller by name (or reference: :func:`resolve`) with gain overrides, e.g.
    ``make("smc-bs", {"k2": 9.0})``."""
    return resolve(name).make(gains, **options)


__all__ = [
    "DEFAULTS_TUNED_ON",
    "LAWS",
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
    "Entry",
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
    "resolve",
]
