"""The ego-centred local grid: network input windows and output classes share it.

Ego frame: the robot body frame at time t (x forward, y left). The grid covers
``x ∈ [x_min, x_min + rows·cell)`` and ``y ∈ [y_min, y_min + cols·cell)``; row 0 is its front
edge and column 0 its left edge, exactly like :meth:`octopath.Octree.dense_window`. A trajectory
point is the class ``row · cols + col`` of the cell it falls in (paper §3.1: "N classes given by
the resolution"); points outside are clamped to the border cell and counted.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from octopath.checks import assign, integer, real


@dataclass(frozen=True)
class GridSpec:
    """Extent and resolution of the local grid (defaults: 64 × 64 cells of 0.25 m, 16 × 16 m,
    from 4 m behind to 12 m ahead and 8 m to each side)."""

    cell: float = 0.25
    rows: int = 64
    cols: int = 64
    x_min: float = -4.0
    y_min: float = -8.0

    def __post_init__(self) -> None:
        assign(
            self,
            cell=real(self.cell, "GridSpec.cell", above=0.0),
            rows=integer(self.rows, "GridSpec.rows", 1),
            cols=integer(self.cols, "GridSpec.cols", 1),
            x_min=real(self.x_min, "GridSpec.x_min"),
            y_min=real(self.y_min, "GridSpec.y_min"),
        )

    @property
    def num_classes(self) -> int:
        """Number of cells, the network's output classes."""
        return self.rows * self.cols

    @property
    def center(self) -> tuple[float, float]:
        """The grid centre in the ego frame (what ``dense_window`` is centred on)."""
        return (self.x_min + 0.5 * self.rows * self.cell, self.y_min + 0.5 * self.cols * self.cell)

    def to_dict(self) -> dict[str, float]:
        """Plain values, for metadata."""
        return asdict(self)

    def classes(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Class of each ego point ``(..., 2)`` and whether it had to be clamped into the grid."""
        xy = np.asarray(xy, dtype=np.float64)
        cx, cy = self.center
        r = np.floor(self.rows / 2 - (xy[..., 0] - cx) / self.cell).astype(np.int64)
        c = np.floor(self.cols / 2 - (xy[..., 1] - cy) / self.cell).astype(np.int64)
        clamped = (r < 0) | (r >= self.rows) | (c < 0) | (c >= self.cols)
        r, c = np.clip(r, 0, self.rows - 1), np.clip(c, 0, self.cols - 1)
        return r * self.cols + c, clamped

    def centres(self, classes: np.ndarray) -> np.ndarray:
        """Ego ``(x, y)`` of the centres of cells ``classes`` (any shape; adds a last axis)."""
        classes = np.asarray(classes, dtype=np.int64)
        r, c = np.divmod(classes, self.cols)
        cx, cy = self.center
        return np.stack(
            [
                cx + (self.rows / 2 - r - 0.5) * self.cell,
                cy + (self.cols / 2 - c - 0.5) * self.cell,
            ],
            axis=-1,
        )

    def origin_class(self) -> int:
        """The class of the ego origin (the robot's own cell), the decoder's start token."""
        return int(self.classes(np.zeros(2))[0])

    def planner_view(self, window: np.ndarray) -> tuple[np.ndarray, tuple[float, float]]:
        """A window ``(rows, cols)`` (or a stack ``(..., rows, cols)``) in the planners' layout.

        The planners index ``grid[iy, ix]`` with x growing with the column, y with the row and
        ``origin`` the ego ``(x, y)`` of cell (0, 0)'s outer corner; windows have row 0 at the
        front and column 0 at the left. Returns the re-indexed view (no copy) and the origin;
        the resolution is :attr:`cell`. Window values stay as they are: > 0 occupied, < 0 free,
        0 unknown (see :meth:`octopath.Octree.dense_window`)."""
        window = np.asarray(window)
        if window.shape[-2:] != (self.rows, self.cols):
            raise ValueError(f"window must end in ({self.rows}, {self.cols}), got {window.shape}")
        view = np.swapaxes(window[..., ::-1, ::-1], -1, -2)
        return view, (self.x_min, self.y_min)

    def planner_grid(self, window: np.ndarray) -> tuple[np.ndarray, tuple[float, float]]:
        """:meth:`planner_view` as the planners' int8 grid: 1 occupied (window > 0), 0 free
        (< 0), -1 unknown (exactly 0). Returns ``(grid, origin)``, resolution :attr:`cell`."""
        view, origin = self.planner_view(window)
        grid = np.where(view > 0, 1, np.where(view < 0, 0, -1)).astype(np.int8)
        return grid, origin


def world_to_ego(xy: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """World points ``(..., 2)`` in the ego frame of ``pose = (x, y, yaw)``."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    d = np.asarray(xy, dtype=np.float64) - np.asarray(pose[:2], dtype=np.float64)
    return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)


def ego_to_world(xy: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Ego points ``(..., 2)`` of ``pose = (x, y, yaw)`` in the world frame."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    p = np.asarray(xy, dtype=np.float64)
    x = pose[0] + c * p[..., 0] - s * p[..., 1]
    y = pose[1] + s * p[..., 0] + c * p[..., 1]
    return np.stack([x, y], axis=-1)
