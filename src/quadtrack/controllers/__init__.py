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
import importlib
from collections.abc import Callable, Iterator, Mapping, MutableMapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from quadtrack.controllers.base import (
    SIGNALS,
    BoundController,
    Controller,
    FunctionController,
    controlled_signals,
    drives_position,
)
from quadtrack.controllers.registry import REFERENCE_FORMS, Entry, law_entry, load
from quadtrack.errors import ConfigurationError
from quadtrack.layout import MEMORY_SIZE, ZERO_MEMORY

if TYPE_CHECKING:
    from quadtrack.controllers.backstepping import Backstepping, BacksteppingGains
    from quadtrack.controllers.geometric import Geometric, GeometricGains
    from quadtrack.controllers.lqr import LQR, LQRGains
    from quadtrack.controllers.mpc_options import MPCOptions, NMPCOptions
    from quadtrack.controllers.ntsmc import NTSMC, NTSMCGains
    from quadtrack.controllers.pd import PD, PDGains
    from quadtrack.controllers.pid import PID, PIDGains
    from quadtrack.controllers.smc_bs import SMCBS, SMCBSGains
    from quadtrack.controllers.sta_smc import STASMC, STASMCGains

# name -> module of this package that defines it: imported on first use, so that naming a
# controller, or a scenario file refused before its controllers, imports no law.
_EXPORTS = {
    **dict.fromkeys(("Backstepping", "BacksteppingGains"), "backstepping"),
    **dict.fromkeys(("Geometric", "GeometricGains"), "geometric"),
    **dict.fromkeys(("LQR", "LQRGains"), "lqr"),
    **dict.fromkeys(("MPCOptions", "NMPCOptions"), "mpc_options"),
    **dict.fromkeys(("NTSMC", "NTSMCGains"), "ntsmc"),
    **dict.fromkeys(("PD", "PDGains"), "pd"),
    **dict.fromkeys(("PID", "PIDGains"), "pid"),
    **dict.fromkeys(("SMCBS", "SMCBSGains"), "smc_bs"),
    **dict.fromkeys(("STASMC", "STASMCGains"), "sta_smc"),
}


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# The compiled laws, flown inside the engine's loop (what `compare` ranks by default).
LAWS = ("smc-bs", "lqr", "backstepping", "pid", "pd", "sta-smc", "ntsmc", "geometric")


def _law(cls: str, gains: str) -> Callable[[], Entry]:
    """What makes a built-in law's entry from its class and gains dataclass, by name."""
    return lambda: law_entry(__getattr__(cls), __getattr__(gains))


def _mpc(
    name: str, module: str, cls: str, options: str, extra: str, unused: tuple[str, ...] = ()
) -> Callable[[], Entry]:
    """What makes a model predictive controller's entry: ``[gains.NAME]`` its Q and R (the
    LQR's weights), ``[options.NAME]`` the rest of its ``options`` but the ``unused`` ones;
    its ``module`` imported when built."""

    def entry() -> Entry:
        chosen_options = __getattr__(options)

        def build(gains: LQRGains, **chosen: Any) -> Any:
            return getattr(importlib.import_module(module), cls)(
                chosen_options(weights=gains, **chosen), name=name
            )

        defaults = {
            f.name: f.default
            for f in dataclasses.fields(chosen_options)
            if f.name != "weights" and f.name not in unused
        }
        return Entry(name, build, __getattr__("LQRGains"), defaults, python=True, requires=extra)

    return entry


class _Registry(MutableMapping[str, Entry]):
    """The controllers that can be named, each entry made (its module imported) when it is
    first looked up; names can be listed and tested without importing any law."""

    def __init__(self, makers: Mapping[str, Callable[[], Entry]]) -> None:
        self._makers: dict[str, Callable[[], Entry] | None] = dict(makers)
        self._made: dict[str, Entry] = {}

    def __getitem__(self, name: str) -> Entry:
        if name not in self._made:
            make = self._makers[name]  # KeyError for a name not registered
            assert make is not None  # set entries are made
            self._made[name] = make()
        return self._made[name]

    def __setitem__(self, name: str, entry: Entry) -> None:
        self._makers[name] = None
        self._made[name] = entry

    def __delitem__(self, name: str) -> None:
        del self._makers[name]
        self._made.pop(name, None)

    def __iter__(self) -> Iterator[str]:
        return iter(self._makers)

    def __len__(self) -> int:
        return len(self._makers)

    def __contains__(self, name: object) -> bool:
        return name in self._makers

    def __repr__(self) -> str:
        return f"REGISTRY({', '.join(self._makers)})"


# The OSQP options NMPCOptions inherits and IPOPT does not read: not offered in [options.nmpc].
NLP_UNUSED = ("eps_abs", "eps_rel", "max_iter", "polishing", "unconstrained_first")

# Every controller a scenario or a command can name without a reference to a file.
REGISTRY: MutableMapping[str, Entry] = _Registry({
    "smc-bs": _law("SMCBS", "SMCBSGains"),
    "lqr": _law("LQR", "LQRGains"),
    "backstepping": _law("Backstepping", "BacksteppingGains"),
    "pid": _law("PID", "PIDGains"),
    "pd": _law("PD", "PDGains"),
    "sta-smc": _law("STASMC", "STASMCGains"),
    "ntsmc": _law("NTSMC", "NTSMCGains"),
    "geometric": _law("Geometric", "GeometricGains"),
    "mpc": _mpc("mpc", "quadtrack.controllers.mpc", "LinearMPC", "MPCOptions", "mpc"),
    "mpc-path": _mpc("mpc-path", "quadtrack.controllers.mpc_path", "PathMPC", "MPCOptions", "mpc"),
    "nmpc": _mpc(
        "nmpc", "quadtrack.controllers.nmpc", "NonlinearMPC", "NMPCOptions", "nmpc", NLP_UNUSED
    ),
})  # fmt: skip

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
    "MPCOptions",
    "NMPCOptions",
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
