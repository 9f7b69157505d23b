"""``octopath import``: a ROS 2 bag with LiDAR and odometry (and optionally an IMU) becomes a
recording (:mod:`octopath.data.recording`), so a real drive is used exactly like a simulated one.

* LiDAR: a ``sensor_msgs/PointCloud2`` topic, or the Hesai driver's raw packets
  (``pandar_msgs/msg/PandarScan``), decoded here into whole revolutions.
* Each scan's time is its message's header stamp (the host clock, which stays right when the
  sensor's own clock is not synchronised); its pose is the odometry interpolated linearly at that
  time (yaw unwrapped first). Scans outside the odometry's time span are dropped and counted.
* The state log is the odometry (``t, x, y, yaw, v, omega``) plus the gyro's yaw rate
  interpolated at the odometry's times when an IMU topic exists.
* A bag has no reference route: unless one is given, the driven path resampled every 0.5 m is
  used, which makes "follow the route" the driven trajectory itself.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from octopath import PandarDecoder
from octopath.data import rosbag
from octopath.data.recording import LidarModel, RecordingWriter, Scan
from octopath.errors import FormatError
from octopath.progress import progress as progress_bar

HESAI_MOUNT = (0.0, 0.0, 0.0, 0.0, 0.0, -math.pi / 2)
"""Hesai's sensor frame has y towards azimuth 0 (forward) and x to the right: a yaw of −90°
takes it to REP-103's x forward, y left."""


@dataclass
class ImportReport:
    """What an import did."""

    scans: int = 0
    dropped_outside_odometry: int = 0
    odometry_samples: int = 0
    imu_samples: int = 0
    topics: dict[str, str] = field(default_factory=dict)


def interpolate_pose(t: float, times: np.ndarray, x: np.ndarray, y: np.ndarray,
                     yaw_unwrapped: np.ndarray) -> np.ndarray:  # fmt: skip
    """The pose at ``t`` by linear interpolation (yaw given unwrapped, returned in (−π, π])."""
    yaw = float(np.interp(t, times, yaw_unwrapped))
    yaw = math.atan2(math.sin(yaw), math.cos(yaw))
    return np.array([np.interp(t, times, x), np.interp(t, times, y), yaw])


def resample_path(xy: np.ndarray, spacing: float = 0.5) -> np.ndarray:
    """Points every ``spacing`` metres along a polyline (its first and last points kept)."""
    if len(xy) < 2:
        return xy.copy()
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    if s[-1] == 0:
        return xy[:1].copy()
    at = np.append(np.arange(0.0, s[-1], spacing), s[-1])
    return np.column_stack([np.interp(at, s, xy[:, 0]), np.interp(at, s, xy[:, 1])])


def _pick(info: rosbag.BagInfo, given: str | None, types: Sequence[str], what: str,
          required: bool = True) -> tuple[str | None, str | None]:  # fmt: skip
    by_name = {t.name: t.msgtype for t in info.topics}
    if given is not None:
        if given not in by_name:  # a wrong argument: ValueError, as every bad argument
            raise ValueError(f"{info.path}: no {what} topic {given!r}; the bag has "
                             f"{sorted(by_name)}")  # fmt: skip
        if by_name[given] not in types:
            raise ValueError(f"topic {given!r} is {by_name[given]}, not one of {list(types)}")
        return given, by_name[given]
    for msgtype in types:
        topic = info.topic_of_type(msgtype)
        if topic is not None:
            return topic, msgtype
    if required:  # the bag lacks what a recording needs
        raise FormatError(f"{info.path}: no {what} topic ({' or '.join(types)}); the bag has "
                          f"{sorted(by_name)}")  # fmt: skip
    return None, None


def import_bag(
    bag: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    lidar_topic: str | None = None,
    odom_topic: str | None = None,
    imu_topic: str | None = None,
    calibration: str | os.PathLike[str] | None = None,
    sensor_mount: Sequence[float] | None = None,
    route: np.ndarray | None = None,
    progress: bool = True,
) -> ImportReport:
    """Converts a bag into a recording at ``out``; see the module docs for what is done."""
    info = rosbag.inspect_bag(bag)
    lidar, lidar_type = _pick(info, lidar_topic, (rosbag.POINTCLOUD2, rosbag.PANDAR_SCAN), "LiDAR")
    odom, _ = _pick(info, odom_topic, (rosbag.ODOMETRY,), "odometry")
    imu, _ = _pick(info, imu_topic, (rosbag.IMU,), "IMU", required=False)
    report = ImportReport(topics={"lidar": str(lidar), "odometry": str(odom), "imu": str(imu)})

    od = rosbag.read_odometry(bag, str(odom))
    order = np.argsort(od["t"], kind="stable")
    od = {k: v[order] for k, v in od.items()}
    if len(od["t"]) < 2:
        raise ValueError(f"{bag}: odometry topic {odom!r} has {len(od['t'])} messages; need 2+")
    yaw_u = np.unwrap(od["yaw"])
    states: dict[str, np.ndarray] = {
        "t": od["t"], "x": od["x"], "y": od["y"], "yaw": od["yaw"], "v": od["v_x"],
        "omega": od["omega_z"],
    }  # fmt: skip
    bad = ~np.all([np.isfinite(v) for v in od.values()], axis=0)
    if bad.any():
        raise FormatError(f"{bag}: odometry topic {odom!r} has {int(bad.sum())} message(s) with "
                          "non-finite stamps, poses or speeds")  # fmt: skip
    report.odometry_samples = len(od["t"])
    gyro_at = None
    if imu is not None:
        im = rosbag.read_imu(bag, imu)
        report.imu_samples = len(im["t"])
        if len(im["t"]):
            states["gyro"] = np.interp(od["t"], im["t"], im["yaw_rate"])
            gyro_at = lambda t: float(np.interp(t, im["t"], im["yaw_rate"]))  # noqa: E731

    if lidar_type == rosbag.PANDAR_SCAN and calibration is None:
        raise ValueError("raw Pandar packets need the sensor's calibration CSV (calibration=...)")
    mount = sensor_mount or (HESAI_MOUNT if lidar_type == rosbag.PANDAR_SCAN else (0.0,) * 6)
    params = {"bag": str(Path(bag).resolve()), "topics": report.topics,
              "route": "given" if route is not None else "driven path, 0.5 m"}  # fmt: skip
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise FileExistsError(f"{out} already exists and is not an empty folder")
    if out.exists():
        out.rmdir()  # the empty folder checked above; the writer renames its own into place
    # Decoded Pandar revolutions are stored as range images of its calibration (lossless).
    model = None if lidar_type != rosbag.PANDAR_SCAN else LidarModel.from_calibration(calibration)
    writer = RecordingWriter(out, source="rosbag2", sensor_mount=tuple(mount), params=params,
                             lidar=model)  # fmt: skip

    total = next(t.count for t in info.topics if t.name == lidar)
    bar = progress_bar(total, "import", progress, unit="msg")
    try:
        for t_ns, points in _lidar_scans(bag, str(lidar), str(lidar_type), calibration, bar):
            t = t_ns * 1e-9
            if not (od["t"][0] <= t <= od["t"][-1]):
                report.dropped_outside_odometry += 1
                continue
            pose = interpolate_pose(t, od["t"], od["x"], od["y"], yaw_u)
            gyro = None if gyro_at is None else gyro_at(t)
            writer.add_scan(Scan(t, pose, points["xyz"], points.get("intensity"),
                                 points.get("ring"), gyro=gyro))  # fmt: skip
            report.scans += 1
        if report.scans == 0:
            raise ValueError(
                f"{bag}: no scan of {lidar!r} lies in the odometry's time span "
                f"[{od['t'][0]:.3f}, {od['t'][-1]:.3f}] s ({report.dropped_outside_odometry} "
                "outside it); check the topics and their clocks"
            )
        path_xy = np.column_stack([od["x"], od["y"]])
        writer.finish(states, resample_path(path_xy) if route is None else np.asarray(route))
    except BaseException:
        writer.abort()  # no unfinished folder is left behind
        raise
    finally:
        bar.close()
    return report


def _lidar_scans(bag, topic: str, msgtype: str, calibration, bar) -> Any:
    """Yields ``(stamp ns, {"xyz", "intensity", "ring"})`` per scan of the LiDAR topic."""
    if msgtype == rosbag.PANDAR_SCAN:
        decoder = PandarDecoder(Path(calibration))
        for _, _, msg in rosbag.iter_messages(bag, [topic]):
            bar.update(1)
            decoder.push(rosbag.pandar_packets(msg))
            while (rev := decoder.pop()) is not None:
                yield rosbag.stamp_ns(msg.header), rev
        return
    for _, _, msg in rosbag.iter_messages(bag, [topic]):
        bar.update(1)
        fields = rosbag.pointcloud2_fields(msg)
        xyz = np.column_stack([fields[k].astype(np.float32) for k in ("x", "y", "z")])
        keep = np.isfinite(xyz).all(axis=1)
        scan = {"xyz": np.ascontiguousarray(xyz[keep])}
        if "intensity" in fields:
            scan["intensity"] = fields["intensity"].astype(np.float32)[keep]
        for ring in ("ring", "channel"):
            if ring in fields:
                scan["ring"] = fields[ring].astype(np.uint16)[keep]
        yield rosbag.stamp_ns(msg.header), scan
