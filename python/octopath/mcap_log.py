"""MCAP logs of drives for Foxglove (or RViz through rosbag2), in standard ROS 2 messages.

:class:`McapLog` writes one MCAP file (ROS 2 profile, CDR messages, zstd chunks) with the
``mcap`` and ``mcap-ros2-support`` packages; the message definitions are ROS 2 Humble's, from
the ``rosbags`` type store. Topics, all in REP-105 frames (``odom`` the world, ``base_link``
the robot, ``lidar`` the sensor):

========================  =================================  ====================================
topic                     type                               what
========================  =================================  ====================================
``/scan``                 ``sensor_msgs/msg/PointCloud2``    each scan, x y z (+ intensity), in
                                                             ``lidar``
``/map/occupied``         ``sensor_msgs/msg/PointCloud2``    occupied octree leaves' centres near
                                                             the robot, in ``odom``
``/route``                ``nav_msgs/msg/Path``              the reference route
``/plan``                 ``nav_msgs/msg/Path``              each plan's τo points (yaw along it)
``/pose``                 ``geometry_msgs/msg/PoseStamped``  the robot's estimated pose
``/tf``                   ``tf2_msgs/msg/TFMessage``         ``odom`` → ``base_link`` per pose
``/tf_static``            ``tf2_msgs/msg/TFMessage``         ``base_link`` → ``lidar`` (the mount)
``/cmd_vel``              ``geometry_msgs/msg/TwistStamped`` the command sent to the robot
========================  =================================  ====================================

Log times are the data's own (simulated drives start at 0 s; live runs use the host clock).
The file is written beside its destination and renamed into place by :meth:`McapLog.close`,
so a crashed drive leaves no torn log. :func:`read_log` reads one back and :func:`top_view`
draws it, from the file alone.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Iterator

import numpy as np

SCAN, MAP, ROUTE, PLAN, POSE, TF, TF_STATIC, CMD = (
    "/scan", "/map/occupied", "/route", "/plan", "/pose", "/tf", "/tf_static", "/cmd_vel",
)  # fmt: skip
ODOM, BASE, LIDAR = "odom", "base_link", "lidar"

_TYPES = {
    SCAN: "sensor_msgs/msg/PointCloud2", MAP: "sensor_msgs/msg/PointCloud2",
    ROUTE: "nav_msgs/msg/Path", PLAN: "nav_msgs/msg/Path",
    POSE: "geometry_msgs/msg/PoseStamped", TF: "tf2_msgs/msg/TFMessage",
    TF_STATIC: "tf2_msgs/msg/TFMessage", CMD: "geometry_msgs/msg/TwistStamped",
}  # fmt: skip
_FLOAT32 = 7  # sensor_msgs/PointField.FLOAT32


def _packages() -> tuple[Any, Any]:
    try:
        import mcap_ros2.writer as ros2_writer
        from mcap.writer import CompressionType
    except ImportError as e:  # pragma: no cover - exercised only without the extra
        raise ImportError(
            "MCAP logs need `mcap` and `mcap-ros2-support`: pip install 'octopath[robot]'"
        ) from e
    return ros2_writer, CompressionType


def _stamp(t: float) -> dict[str, int]:
    ns = max(round(t * 1e9), 0)
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _header(t: float, frame: str) -> dict[str, Any]:
    return {"stamp": _stamp(t), "frame_id": frame}


def quaternion(roll: float, pitch: float, yaw: float) -> dict[str, float]:
    """The unit quaternion of ``R_z(yaw) R_y(pitch) R_x(roll)`` (ROS's fixed-axis RPY)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return {"x": sr * cp * cy - cr * sp * sy, "y": cr * sp * cy + sr * cp * sy,
            "z": cr * cp * sy - sr * sp * cy, "w": cr * cp * cy + sr * sp * sy}  # fmt: skip


def _pose(x: float, y: float, yaw: float, z: float = 0.0) -> dict[str, Any]:
    return {"position": {"x": float(x), "y": float(y), "z": float(z)},
            "orientation": quaternion(0.0, 0.0, float(yaw))}  # fmt: skip


def point_cloud(t: float, frame: str, xyz: Any, intensity: Any = None) -> dict[str, Any]:
    """A ``sensor_msgs/PointCloud2`` message (as a dict) of float32 ``x, y, z`` and, when
    given, ``intensity``: one row, little-endian, dense."""
    xyz = np.asarray(xyz, dtype=np.float32).reshape(-1, 3)
    cols = [xyz]
    names = ["x", "y", "z"]
    if intensity is not None:
        cols.append(np.asarray(intensity, dtype=np.float32).reshape(-1, 1))
        names.append("intensity")
    data = np.ascontiguousarray(np.hstack(cols), dtype="<f4")
    step = 4 * len(names)
    fields = [{"name": n, "offset": 4 * i, "datatype": _FLOAT32, "count": 1}
              for i, n in enumerate(names)]  # fmt: skip
    return {"header": _header(t, frame), "height": 1, "width": len(data), "fields": fields,
            "is_bigendian": False, "point_step": step, "row_step": step * len(data),
            "data": data.tobytes(), "is_dense": True}  # fmt: skip


def path_message(t: float, xy: Any, frame: str = ODOM, times: Any = None) -> dict[str, Any]:
    """A ``nav_msgs/Path`` through points ``(K, 2)``, each pose facing the next point (the
    last keeps the previous heading); ``times`` stamps each pose (default ``t``)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    d = np.diff(xy, axis=0)
    yaw = np.arctan2(d[:, 1], d[:, 0]) if len(d) else np.zeros(0)
    yaw = np.concatenate([yaw, yaw[-1:]]) if len(yaw) else np.zeros(len(xy))
    ts = np.full(len(xy), t) if times is None else np.asarray(times, dtype=np.float64)
    poses = [{"header": _header(float(s), frame), "pose": _pose(p[0], p[1], a)}
             for p, a, s in zip(xy, yaw, ts)]  # fmt: skip
    return {"header": _header(t, frame), "poses": poses}


def occupied_cells(tree: Any, center: Any, radius: float = 20.0) -> np.ndarray:
    """Centres ``(N, 3)`` of the occupied leaves of ``tree`` (an :class:`~octopath.Octree`)
    within ``radius`` m of ``center`` ``(x, y)`` in x and y (a pruned leaf is one point)."""
    cx, cy = (float(v) for v in np.asarray(center, dtype=np.float64)[:2])
    lo, hi = (cx - radius, cy - radius, -1e4), (cx + radius, cy + radius, 1e4)
    centres, _, logodds = tree.leaves_in_bbox(lo, hi)
    return centres[np.asarray(logodds) >= 0.0]  # OctoMap's default threshold 0.5


class McapLog:
    """One drive's MCAP log (see the module docs). ``mount`` is the sensor's pose on the base
    ``(x, y, z, roll, pitch, yaw)``, written once on ``/tf_static``; ``metadata`` (text
    values) goes into the file's ``octopath`` metadata record beside the package version.
    Use as a context manager: leaving on an exception discards the file."""

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        mount: Any = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        metadata: dict[str, str] | None = None,
        t0: float = 0.0,
    ) -> None:
        import octopath
        from octopath.data import rosbag

        ros2_writer, compression = _packages()
        mount = np.asarray(mount, dtype=np.float64)
        if mount.shape != (6,) or not np.all(np.isfinite(mount)):
            raise ValueError(f"`mount` must be 6 finite numbers, got {mount!r}")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        self._file = open(self._tmp, "wb")
        self._writer = ros2_writer.Writer(self._file, compression=compression.ZSTD)
        store = rosbag.typestore()
        self._schemas: dict[str, Any] = {}
        for msgtype in sorted(set(_TYPES.values())):
            text, _ = store.generate_msgdef(msgtype, ros_version=2)
            self._schemas[msgtype] = self._writer.register_msgdef(msgtype, text)
        self.counts: dict[str, int] = dict.fromkeys(_TYPES, 0)
        meta = {"octopath": octopath.__version__, **(metadata or {})}
        self._writer.add_metadata("octopath", {k: str(v) for k, v in meta.items()})
        self.mount = mount
        x, y, z, roll, pitch, yaw = (float(v) for v in mount)
        tf = {"header": _header(t0, BASE), "child_frame_id": LIDAR,
              "transform": {"translation": {"x": x, "y": y, "z": z},
                            "rotation": quaternion(roll, pitch, yaw)}}  # fmt: skip
        self._write(TF_STATIC, t0, {"transforms": [tf]})

    def _write(self, topic: str, t: float, message: dict[str, Any]) -> None:
        ns = max(round(t * 1e9), 0)
        self._writer.write_message(topic, self._schemas[_TYPES[topic]], message, log_time=ns,
                                   publish_time=ns, sequence=self.counts[topic])  # fmt: skip
        self.counts[topic] += 1

    def route(self, t: float, route: Any) -> None:
        """The reference route ``(M, 2)`` (world frame)."""
        self._write(ROUTE, t, path_message(t, route))

    def pose(self, t: float, pose: Any) -> None:
        """The robot's world pose ``(x, y, yaw)`` at ``t``: ``/pose`` and ``/tf``."""
        x, y, yaw = (float(v) for v in np.asarray(pose, dtype=np.float64)[:3])
        self._write(POSE, t, {"header": _header(t, ODOM), "pose": _pose(x, y, yaw)})
        q = quaternion(0.0, 0.0, yaw)
        tf = {
            "header": _header(t, ODOM),
            "child_frame_id": BASE,
            "transform": {"translation": {"x": x, "y": y, "z": 0.0}, "rotation": q},
        }
        self._write(TF, t, {"transforms": [tf]})

    def scan(self, t: float, points: Any, intensity: Any = None) -> None:
        """A scan ``(N, 3)`` in the sensor frame."""
        self._write(SCAN, t, point_cloud(t, LIDAR, points, intensity))

    def frame(self, t: float, pose: Any, points: Any, intensity: Any = None) -> None:
        """One LiDAR frame: its pose (``/pose``, ``/tf``) and its scan (``/scan``)."""
        self.pose(t, pose)
        self.scan(t, points, intensity)

    def plan(self, plan: Any) -> None:
        """A :class:`~octopath.Plan`: its world points from the ego origin, stamped with their
        times."""
        xy = np.vstack([np.asarray(plan.pose, np.float64)[None, :2], plan.world])
        times = np.concatenate([[plan.t], plan.times])
        self._write(PLAN, float(plan.t), path_message(float(plan.t), xy, times=times))

    def occupied(self, t: float, tree: Any, center: Any, radius: float = 20.0) -> int:
        """The :func:`occupied_cells` of ``tree`` near ``center`` at ``t``; returns how many."""
        cells = occupied_cells(tree, center, radius)
        self.cells(t, cells)
        return len(cells)

    def cells(self, t: float, centres: Any) -> None:
        """Occupied cell centres ``(N, 3)`` (world frame) on ``/map/occupied``."""
        self._write(MAP, t, point_cloud(t, ODOM, centres))

    def command(self, t: float, v: float, omega: float) -> None:
        """The ``(v, ω)`` command sent to the robot at ``t`` (``/cmd_vel``)."""
        twist = {"linear": {"x": float(v), "y": 0.0, "z": 0.0},
                 "angular": {"x": 0.0, "y": 0.0, "z": float(omega)}}  # fmt: skip
        self._write(CMD, t, {"header": _header(t, BASE), "twist": twist})

    def close(self) -> Path:
        """Finishes the file and moves it into place; returns its path."""
        if self._file.closed:
            return self.path
        self._writer.finish()
        self._file.flush()
        os.fsync(self._file.fileno())
        self._file.close()
        os.replace(self._tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Discards the file."""
        if not self._file.closed:
            self._file.close()
        self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> McapLog:
        return self

    def __exit__(self, kind: object, *rest: object) -> None:
        if kind is None:
            self.close()
        else:
            self.abort()


def read_log(path: str | os.PathLike[str]) -> Iterator[tuple[str, int, Any]]:
    """Yields ``(topic, log time ns, decoded message)`` of an MCAP file in log-time order;
    a file that is not a readable MCAP log raises :class:`~octopath.FormatError` naming it."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from octopath.errors import FormatError

    with open(path, "rb") as f:
        try:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
                yield channel.topic, int(message.log_time), decoded
        except Exception as e:  # the mcap reader's own errors (bad magic, torn chunk, ...)
            raise FormatError(f"{path}: not a readable MCAP log: {type(e).__name__}: {e}") from None


def export_recording(
    recording: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    map_every: float = 0.5,
    resolution: float = 0.1,
    max_range: float = 20.0,
) -> dict[str, int]:
    """Writes an ``octopath`` recording as an MCAP log: every frame's scan and pose, the route,
    and, every ``map_every`` seconds (0: never), the occupied cells of an octree of
    ``resolution`` m built from the scans (rays cut at ``max_range`` m). Returns the message
    count per topic."""
    import octopath as op
    from octopath.data.inputs import sensor_to_world
    from octopath.data.recording import Recording

    if not (math.isfinite(map_every) and map_every >= 0):
        raise ValueError(f"`map_every` must be finite and >= 0 (s), got {map_every}")
    rec = Recording(recording)
    mount = rec.sensor_mount
    tree = op.Octree(resolution) if map_every > 0 else None
    times = rec.scan_times()
    t0 = float(times[0]) if len(times) else 0.0
    with McapLog(
        out, mount=mount, t0=t0, metadata={"source": str(recording), "resolution": str(resolution)}
    ) as log:
        log.route(t0, rec.route())
        next_map = t0
        for scan in rec.scans():
            log.frame(scan.t, scan.pose, scan.points, scan.intensity)
            if tree is None:
                continue
            world, origin = sensor_to_world(scan.points, scan.pose, mount)
            tree.insert_point_cloud(world, origin, max_range=max_range)
            if scan.t >= next_map - 1e-9:
                log.occupied(scan.t, tree, scan.pose[:2])
                next_map = scan.t + map_every
        return dict(log.counts)


def _as_array(data: Any) -> np.ndarray:
    if isinstance(data, (bytes, bytearray, memoryview)):
        return np.frombuffer(data, dtype=np.uint8)
    return np.asarray(data, dtype=np.uint8)


def cloud_fields(msg: Any) -> dict[str, np.ndarray]:
    """The fields of a ``PointCloud2`` read back from a log, as arrays."""
    from types import SimpleNamespace

    from octopath.data import rosbag

    shim = SimpleNamespace(**{k: getattr(msg, k) for k in (
        "fields", "is_bigendian", "point_step", "row_step", "width", "height")})  # fmt: skip
    shim.data = _as_array(msg.data)
    return rosbag.pointcloud2_fields(shim)


def path_points(msg: Any) -> np.ndarray:
    """The ``(K, 2)`` points of a ``nav_msgs/Path`` read back from a log."""
    return np.array([(p.pose.position.x, p.pose.position.y) for p in msg.poses]).reshape(-1, 2)


def top_view(
    log: str | os.PathLike[str],
    png: str | os.PathLike[str],
    z_band: tuple[float, float] = (0.15, 2.0),
) -> Path:
    """Draws a log from the file alone, seen from above: the last occupied cells within the
    height band ``z_band`` (m; floor and ceiling left out, as the planner's windows do), the
    route, the driven poses and every plan; writes ``png`` and returns its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    route = occupied = None
    poses: list[tuple[float, float]] = []
    plans: list[np.ndarray] = []
    for topic, _, msg in read_log(log):
        if topic == ROUTE:
            route = path_points(msg)
        elif topic == PLAN:
            plans.append(path_points(msg))
        elif topic == POSE:
            poses.append((msg.pose.position.x, msg.pose.position.y))
        elif topic == MAP:
            f = cloud_fields(msg)
            occupied = np.column_stack([f["x"], f["y"], f["z"]])
    shown = [np.asarray(poses).reshape(-1, 2), *plans]
    if route is not None:
        shown.append(route)
    if occupied is not None:
        occupied = occupied[(occupied[:, 2] >= z_band[0]) & (occupied[:, 2] <= z_band[1])]
        shown.append(occupied[:, :2])
    xy = np.vstack([a for a in shown if len(a)] or [np.zeros((1, 2))])
    span = np.maximum(xy.max(axis=0) - xy.min(axis=0), 1.0)
    height = float(np.clip(10.0 * span[1] / span[0], 2.5, 10.0)) + 1.2
    fig, ax = plt.subplots(figsize=(10.0, height), dpi=110)
    if occupied is not None and len(occupied):
        label = f"occupied cells, z in [{z_band[0]:g}, {z_band[1]:g}] m (last /map/occupied)"
        ax.scatter(occupied[:, 0], occupied[:, 1], s=2.0, color="0.35", marker="s",
                   linewidths=0, label=label)  # fmt: skip
    if route is not None:
        ax.plot(route[:, 0], route[:, 1], "k--", lw=1, label="/route")
    for i, p in enumerate(plans):
        ax.plot(p[:, 0], p[:, 1], "-", color="tab:orange", lw=0.8, alpha=0.7,
                label="/plan" if i == 0 else None)  # fmt: skip
    if poses:
        driven = np.asarray(poses)
        ax.plot(driven[:, 0], driven[:, 1], "-", color="tab:blue", lw=1.5, label="/pose")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, odom)")
    ax.set_ylabel("y (m, odom)")
    ax.set_title(f"{Path(log).name}: {len(poses)} poses, {len(plans)} plans (read back from MCAP)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.6), ncol=4, fontsize=8)
    fig.tight_layout()
    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png)
    plt.close(fig)
    return png
