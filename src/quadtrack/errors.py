"""Exceptions raised for bad user input.

Every user-facing failure is a :class:`QuadtrackError`; each subclass also derives from the
builtin that fits (``ValueError``, ``TypeError``) so that callers who catch builtins keep working.
"""

from __future__ import annotations


class QuadtrackError(Exception):
    """Base class of every error quadtrack raises for bad input."""


class ParameterError(QuadtrackError, ValueError):
    """A numeric argument or field is out of its allowed range."""


class ConfigurationError(QuadtrackError, TypeError):
    """An argument has the wrong type, an unknown name, or an unsupported combination."""


class MissingExtraError(QuadtrackError, ImportError):
    """An optional dependency is not installed; the message names the extra to install."""


class ScenarioError(QuadtrackError, ValueError):
    """A scenario file is malformed; the message names the file and the key."""
