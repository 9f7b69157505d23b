"""OctoPath's exceptions, all ``ValueError`` subclasses.

They are defined once, in the Rust extension, so that the core's errors and the Python code
raise one and the same class:

* ``FormatError`` — a file is truncated, corrupt or not of the format it claims (octree files,
  calibration CSVs, recordings, datasets, ...);
* ``StartOccupied``, ``GoalOccupied``, ``StartOutsideMap``, ``GoalOutsideMap`` — a start or goal
  pose that no planner can use (named after Nav2's planner exceptions): raised by
  ``HybridAStar.plan`` / ``plan_local``, ``RRTStar.plan`` and ``grid_astar``.
"""

from __future__ import annotations

from octopath._core import (
    FormatError,
    GoalOccupied,
    GoalOutsideMap,
    StartOccupied,
    StartOutsideMap,
)

__all__ = ["FormatError", "GoalOccupied", "GoalOutsideMap", "StartOccupied", "StartOutsideMap"]
