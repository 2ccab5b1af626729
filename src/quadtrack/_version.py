"""The release, read by the build (pyproject.toml) and at run time without importlib.metadata
(which alone took half of a command's start-up)."""

__version__ = "0.1.0"
