"""OctoPath's exceptions."""

from __future__ import annotations


class FormatError(ValueError):
    """A file is truncated, corrupt, or not of the format it claims to be."""
