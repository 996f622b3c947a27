"""The library's version, declared once: the workspace's Cargo.toml, through the native core
(pyproject.toml reads it from there too)."""

from ._native import VERSION as __version__

__all__ = ["__version__"]
