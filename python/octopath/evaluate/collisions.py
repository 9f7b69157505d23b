"""Collision rate against the ground truth of simulated scenes.

For a sample at time t of a simulated recording, the scene is rebuilt from the recording's
manifest (:func:`octopath.sim.simulator_of`), and for each future step k the static shapes and
the actors *at t + k·dt* are rasterised around the robot (:meth:`octopath.Episode.
ground_truth_grid`, 0.1 m cells, world-aligned). A predicted point, placed in the world by the
robot's true pose at t and headed along the trajectory, collides when the robot's footprint
there, checked by the shared :class:`~octopath.CollisionChecker` (no safety margin; outside
the raster is free), overlaps an occupied cell. Recordings without a scene (real drives) have
no ground truth, and their collision rate is reported as unknown.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from octopath.grid import ego_to_world

RESOLUTION = 0.1
HALF_SIZE = 14.0
"""Half the side of the raster (m): the local grid's far corners are 12·√2 ≈ 17 m away, but
clamped predictions stay within it and ≥ 14 m would be off the map of any method anyway."""


def headings(start_yaw: float, xy: np.ndarray) -> np.ndarray:
    """The heading of each point of a trajectory ``(τo, 2)``: the direction from the previous
    point (the robot at the first), kept where the robot does not move."""
    prev = np.vstack([[0.0, 0.0], xy[:-1]])
    d = xy - prev
    out = np.empty(len(xy))
    yaw = start_yaw
    for k, (dx, dy) in enumerate(d):
        if dx * dx + dy * dy > 1e-6:
            yaw = float(np.arctan2(dy, dx))
        out[k] = yaw
    return out


class GroundTruth:
    """Ground-truth scenes of the recordings of a dataset, built on demand and cached."""

    def __init__(self, recordings: dict[str, str | Path]) -> None:
        self.paths = {k: Path(v) for k, v in recordings.items()}
        self._cache: dict[str, Any] = {}

    def _episode(self, name: str) -> Any:
        if name not in self._cache:
            from octopath.data.recording import Recording
            from octopath.sim import simulator_of

            entry = None
            path = self.paths.get(name)
            if path is not None:
                rec = Recording(path)
                if rec.meta.get("source") == "octopath-sim":
                    states = rec.states()
                    states["gt_yaw"] = np.unwrap(states["gt_yaw"])
                    entry = (simulator_of(rec).episode(int(rec.meta["seed"])), states)
            self._cache[name] = entry
        return self._cache[name]

    def known(self, name: str) -> bool:
        """Whether recording ``name`` has a ground-truth scene."""
        return self._episode(name) is not None

    def collisions(self, name: str, t: float, dt: float, trajectories: np.ndarray) -> np.ndarray:
        """``(M, τo)`` bools for ``M`` ego trajectories ``(M, τo, 2)`` of the sample at ``t``
        of recording ``name`` (which must be :meth:`known`)."""
        import octopath as op

        episode, st = self._episode(name)
        pose = np.array([np.interp(t, st["t"], st[k]) for k in ("gt_x", "gt_y", "gt_yaw")])
        tau_out = trajectories.shape[1]
        n = round(2 * HALF_SIZE / RESOLUTION)
        origin = (pose[0] - HALF_SIZE, pose[1] - HALF_SIZE)
        times = [t + dt * k for k in range(1, tau_out + 1)]
        grids = episode.ground_truth_grid(times, origin, (n, n), RESOLUTION)
        world = [ego_to_world(traj, pose) for traj in trajectories]
        yaws = [headings(0.0, traj) for traj in trajectories]  # ego headings
        out = np.zeros((len(trajectories), tau_out), bool)
        for k in range(tau_out):
            if not grids[k].any():
                continue
            checker = op.CollisionChecker(
                grids[k],
                origin,
                RESOLUTION,
                safety_margin=0.0,
                unknown_is_occupied=False,
                outside_is_occupied=False,
            )
            poses = np.array([[w[k, 0], w[k, 1], pose[2] + y[k]] for w, y in zip(world, yaws)])
            out[:, k] = checker.collides(poses)
        return out
