"""Controllers: the interface (:mod:`.base`) and the laws."""

from quadtrack.controllers.base import (
    MEMORY_SIZE,
    ZERO_MEMORY,
    BoundController,
    Controller,
    FunctionController,
)
from quadtrack.controllers.pd import PD, PDGains

__all__ = [
    "MEMORY_SIZE",
    "PD",
    "ZERO_MEMORY",
    "BoundController",
    "Controller",
    "FunctionController",
    "PDGains",
]
