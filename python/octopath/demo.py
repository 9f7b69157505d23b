"""``octopath demo``: what the library can do today, on built-in defaults.

It drives the default robot (an AgileX Scout 2.0) along an S-curve and a full circle with the
exact kinematic rollout, compares the final poses with the closed-form arc solution computed
here in NumPy, and saves a picture of both paths.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from octopath import SkidSteer


@dataclass
class Drive:
    """One demo drive: its name, controls, rollout and closed-form end pose."""

    name: str
    controls: np.ndarray
    poses: np.ndarray
    expected_end: np.ndarray

    @property
    def end_error(self) -> tuple[float, float]:
        """Position error (m) and heading error (rad) of the rollout's last pose."""
        d = self.poses[-1] - self.expected_end
        return float(math.hypot(d[0], d[1])), float(abs(d[2]))


def closed_form_arc(pose: np.ndarray, v: float, w: float, t: float) -> np.ndarray:
    """End pose after driving ``(v, w)`` for ``t`` seconds from ``pose`` (circle geometry)."""
    x, y, th = pose
    if abs(w) < 1e-12:
        return np.array([x + v * t * math.cos(th), y + v * t * math.sin(th), th])
    r = v / w
    th2 = th + w * t
    return np.array(
        [x + r * (math.sin(th2) - math.sin(th)), y - r * (math.cos(th2) - math.cos(th)), th2]
    )


def kinematics_drives(robot: SkidSteer, dt: float = 0.05) -> list[Drive]:
    """An S-curve (two opposite arcs) and one full circle, within the robot's limits."""
    drives = []
    v, w = 1.0, 0.4
    steps = 60  # 3 s per arc
    s_controls = np.array([[v, w]] * steps + [[v, -w]] * steps)
    start = np.zeros(3)
    mid = closed_form_arc(start, v, w, steps * dt)
    s_end = closed_form_arc(mid, v, -w, steps * dt)
    drives.append(Drive("S-curve", s_controls, robot.rollout(start, s_controls, dt), s_end))

    v, w, n = 0.8, 0.4, 250
    dt_c = 2 * math.pi / w / n
    c_controls = np.tile([v, w], (n, 1))
    c_start = np.array([6.0, -2.0, 0.0])
    c_end = c_start + np.array([0.0, 0.0, 2 * math.pi])
    drives.append(Drive("circle", c_controls, robot.rollout(c_start, c_controls, dt_c), c_end))
    return drives


def save_plot(drives: list[Drive], path: Path) -> None:
    """Draws the drives' paths and their closed-form end points."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 6))
    for d in drives:
        ax.plot(d.poses[:, 0], d.poses[:, 1], label=f"{d.name} (rollout)")
        ax.plot(*d.expected_end[:2], "kx", markersize=10)
        ax.plot(*d.poses[0, :2], "o", color="gray")
    ax.plot([], [], "kx", label="closed-form end pose")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("Scout 2.0 skid-steer rollouts")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=120, bbox_inches="tight")
    plt.close(fig)
    tmp.replace(path)


def run(out_dir: Path) -> list[Drive]:
    """Runs the demo, prints the end-pose errors and writes ``kinematics.png`` to ``out_dir``."""
    robot = SkidSteer.scout2()
    print(f"robot: {robot!r}")
    drives = kinematics_drives(robot)
    for d in drives:
        pos, head = d.end_error
        print(f"{d.name:>8}: {len(d.controls)} steps, end error {pos:.2e} m, {head:.2e} rad")
    png = out_dir / "kinematics.png"
    save_plot(drives, png)
    print(f"wrote {png}")
    return drives
