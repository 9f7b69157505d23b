"""OctoPath: learned local trajectory planning for mobile robots.

The heavy lifting happens in Rust (``octopath._core``); this package re-exports it as the public
API and adds the Python-side workflow (command line, demo). Frames follow ROS REP-103 (x forward,
y left, z up, yaw counter-clockwise) and every quantity is in SI units.
"""

from __future__ import annotations

from octopath._core import (
    DWA,
    MPPI,
    CollisionChecker,
    ControlCommand,
    Dubins,
    Episode,
    FormatError,
    GoalOccupied,
    GoalOutsideMap,
    HybridAStar,
    IcrFit,
    Octree,
    OdometryEKF,
    PandarDecoder,
    PandarReceiver,
    PlanResult,
    RangeCodec,
    ReedsShepp,
    RRTStar,
    Simulator,
    SkidSteer,
    StartOccupied,
    StartOutsideMap,
    __version__,
    grid_astar,
    smooth_path,
    time_parameterise,
)
from octopath.control import TrackingController
from octopath.live import PandarStream
from octopath.planner import LocalPlanner, Plan
from octopath.runner import LiveRunner
from octopath.serve import Predictor

__all__ = [
    "DWA",
    "MPPI",
    "CollisionChecker",
    "ControlCommand",
    "Dubins",
    "Episode",
    "FormatError",
    "GoalOccupied",
    "GoalOutsideMap",
    "HybridAStar",
    "IcrFit",
    "LiveRunner",
    "LocalPlanner",
    "Octree",
    "OdometryEKF",
    "PandarDecoder",
    "PandarReceiver",
    "PandarStream",
    "Plan",
    "PlanResult",
    "Predictor",
    "RRTStar",
    "RangeCodec",
    "ReedsShepp",
    "Simulator",
    "SkidSteer",
    "StartOccupied",
    "StartOutsideMap",
    "TrackingController",
    "__version__",
    "grid_astar",
    "smooth_path",
    "time_parameterise",
]
