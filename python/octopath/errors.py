"""OctoPath's exceptions.

``FormatError`` is defined in the Rust extension so that the octree's file readers and the
Python readers raise one and the same class.
"""

from __future__ import annotations

from octopath._core import FormatError

__all__ = ["FormatError"]
