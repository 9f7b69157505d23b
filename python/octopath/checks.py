"""Field checks for the configuration dataclasses: each takes a value and the name to blame,
returns the value as a plain Python ``int`` / ``float`` / ``bool`` (so NumPy scalars become
JSON-ready), and raises ``ValueError`` naming the field otherwise. ``bool`` is not accepted as a
number, floats are not accepted as whole numbers (``rows=2.5`` nor ``rows=2.0``), and NaN and
infinities are refused everywhere."""

from __future__ import annotations

import math
import numbers
from typing import Any


def integer(value: Any, name: str, minimum: int | None = None) -> int:
    """``value`` as an ``int`` of at least ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be a whole number, got {value!r}")
    value = int(value)
    if minimum is not None and value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return value


def real(
    value: Any,
    name: str,
    *,
    above: float | None = None,
    minimum: float | None = None,
    below: float | None = None,
) -> float:
    """``value`` as a finite ``float``, ``> above``, ``>= minimum`` and ``< below`` where given."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    if above is not None and not value > above:
        raise ValueError(f"{name} must be > {above}, got {value}")
    if minimum is not None and not value >= minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    if below is not None and not value < below:
        raise ValueError(f"{name} must be < {below}, got {value}")
    return value


def boolean(value: Any, name: str) -> bool:
    """``value`` as a ``bool`` (``True``/``False`` or a NumPy bool only, not 0 or "yes")."""
    if type(value).__name__ not in ("bool", "bool_"):
        raise ValueError(f"{name} must be true or false, got {value!r}")
    return bool(value)


def reals(value: Any, name: str, length: int) -> tuple[float, ...]:
    """``value`` as a tuple of ``length`` finite floats."""
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__"):
        raise ValueError(f"{name} must be a sequence of {length} numbers, got {value!r}")
    if len(value) != length:
        raise ValueError(f"{name} must have {length} numbers, got {len(value)}")
    return tuple(real(v, f"{name}[{i}]") for i, v in enumerate(value))


def assign(obj: Any, **values: Any) -> None:
    """Stores checked values on a frozen dataclass (from ``__post_init__``)."""
    for key, value in values.items():
        object.__setattr__(obj, key, value)
