"""Optional dependencies (the ``mc`` and ``tune`` extras), imported on first use."""

from __future__ import annotations

import importlib
from typing import Any

from quadtrack.errors import MissingExtraError


def require(module: str, extra: str) -> Any:
    """Import ``module`` or raise :class:`MissingExtraError` naming the extra to install."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtraError(
            f"{module} is needed for this command: pip install 'quadtrack[{extra}]'"
        ) from None
