"""What the network reads, and how the runtime makes it: the parameters of windows, routes
and labels (:class:`DatasetConfig`), scan points from the sensor into the world
(:func:`sensor_to_world`), and the reference route as a time sequence (:func:`route_points`).

The dataset builder (:mod:`octopath.data.dataset`) and the runtime loop
(:class:`octopath.LocalPlanner`) both build on this module, so training and serving share one
definition of the inputs.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from octopath import checks
from octopath.grid import GridSpec, world_to_ego


@dataclass(frozen=True)
class DatasetConfig:
    """Every parameter of a dataset build."""

    grid: GridSpec = field(default_factory=GridSpec)
    resolution: float = 0.1
    """Octree resolution (m)."""
    max_range: float = -1.0
    """Rays longer than this (m) are cut there and end free, OctoMap's ``maxrange``; -1 keeps
    every ray whole. The window reaches about 14 m, so 20 m loses nothing it shows."""
    tau_in: int = 5
    tau_out: int = 10
    dt: float = 0.5
    """Time between snapshots and between future points (s)."""
    z_band: tuple[float, float] = (0.15, 2.0)
    """Height band above the ground (world z) projected into the 2-D windows (m)."""
    route_spacing: float = 0.5
    """Spacing of the route points (m) when ``route_speed`` is off."""
    route_speed: bool = True
    """Route points ``v·dt`` apart (the robot's current speed ``v``); see the module docs."""
    stride: int = 1
    """Take a sample at every ``stride``-th snapshot."""
    use_true_pose: bool = False
    """Build maps and labels from ground-truth poses instead of the robot's estimate."""
    splits: tuple[float, float, float] = (0.8, 0.1, 0.1)
    seed: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.grid, GridSpec):
            raise ValueError(f"DatasetConfig.grid must be a GridSpec, got {self.grid!r}")
        max_range = checks.real(self.max_range, "DatasetConfig.max_range")
        if not (max_range > 0 or max_range == -1.0):
            raise ValueError(f"DatasetConfig.max_range must be > 0 or -1 (unlimited), "
                             f"got {max_range}")  # fmt: skip
        z_band = checks.reals(self.z_band, "DatasetConfig.z_band", 2)
        if not z_band[0] < z_band[1]:
            raise ValueError(f"DatasetConfig.z_band must be increasing, got {z_band}")
        splits = checks.reals(self.splits, "DatasetConfig.splits", 3)
        if abs(sum(splits) - 1.0) > 1e-9 or min(splits) < 0:
            raise ValueError(f"DatasetConfig.splits must be non-negative and sum to 1, "
                             f"got {splits}")  # fmt: skip
        checks.assign(
            self,
            resolution=checks.real(self.resolution, "DatasetConfig.resolution", above=0.0),
            max_range=max_range,
            tau_in=checks.integer(self.tau_in, "DatasetConfig.tau_in", 1),
            tau_out=checks.integer(self.tau_out, "DatasetConfig.tau_out", 1),
            dt=checks.real(self.dt, "DatasetConfig.dt", above=0.0),
            z_band=z_band,
            route_spacing=checks.real(self.route_spacing, "DatasetConfig.route_spacing", above=0.0),
            route_speed=checks.boolean(self.route_speed, "DatasetConfig.route_speed"),
            stride=checks.integer(self.stride, "DatasetConfig.stride", 1),
            use_true_pose=checks.boolean(self.use_true_pose, "DatasetConfig.use_true_pose"),
            splits=splits,
            seed=checks.integer(self.seed, "DatasetConfig.seed", 0),
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain values, for metadata."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> DatasetConfig:
        """Inverse of :meth:`to_dict`."""
        d = dict(d)
        d["grid"] = GridSpec(**d["grid"])
        d["z_band"] = tuple(d["z_band"])
        d["splits"] = tuple(d["splits"])
        d.setdefault("max_range", -1.0)  # datasets written before these existed
        d.setdefault("route_speed", False)
        return cls(**d)


def rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """The rotation matrix ``R_z(yaw) R_y(pitch) R_x(roll)``."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))  # fmt: skip
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])  # fmt: skip


def sensor_to_world(
    points: np.ndarray, pose: np.ndarray, mount: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Sensor-frame points in the world frame, and the sensor's world position.

    ``pose`` is the base pose ``(x, y, yaw)`` on flat ground; ``mount`` the sensor's pose on the
    base ``(x, y, z, roll, pitch, yaw)``."""
    base_rot = rotation(0.0, 0.0, float(pose[2]))
    rot = base_rot @ rotation(*mount[3:])
    origin = base_rot @ mount[:3] + np.array([pose[0], pose[1], 0.0])
    world = np.asarray(points, dtype=np.float64) @ rot.T + origin
    return np.ascontiguousarray(world, dtype=np.float32), origin


def route_points(
    route: np.ndarray, pose: np.ndarray, cfg: DatasetConfig, speed: float = 0.0
) -> np.ndarray:
    """The ``τi + τo`` reference points around the robot, ego frame at ``pose``: ``speed·dt``
    apart with ``cfg.route_speed`` (a robot at rest gets them all at its nearest route
    point), else ``cfg.route_spacing``. This is what a robot feeds its network at run time."""
    seg = np.diff(route, axis=0)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(seg[:, 0], seg[:, 1]))])
    s0 = s[int(np.argmin(np.hypot(*(route - pose[:2]).T)))]
    step = max(float(speed), 0.0) * cfg.dt if cfg.route_speed else cfg.route_spacing
    at = s0 + step * np.arange(-(cfg.tau_in - 1), cfg.tau_out + 1)
    at = np.clip(at, 0.0, s[-1])
    xy = np.column_stack([np.interp(at, s, route[:, 0]), np.interp(at, s, route[:, 1])])
    return world_to_ego(xy, pose)
