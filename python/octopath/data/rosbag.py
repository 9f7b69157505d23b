"""ROS 2 bags, in sqlite3 or MCAP storage, through the maintained ``rosbags`` library.

This module is the one place that knows ROS message layouts. It registers the Hesai driver's
packet messages (``pandar_msgs/msg/PandarScan``, a header plus a sequence of ``PandarPacket``:
a stamp, a fixed ``uint8[1500]`` buffer and the valid ``size``) from their message definitions,
and turns ``sensor_msgs/PointCloud2``, ``nav_msgs/Odometry`` and ``sensor_msgs/Imu`` into NumPy.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Iterable, Iterator

import numpy as np

from octopath.errors import FormatError

PANDAR_PACKET_MSG = "builtin_interfaces/Time stamp\nuint8[1500] data\nuint32 size\n"
PANDAR_SCAN_MSG = "std_msgs/Header header\npandar_msgs/PandarPacket[] packets\n"

POINTCLOUD2 = "sensor_msgs/msg/PointCloud2"
ODOMETRY = "nav_msgs/msg/Odometry"
IMU = "sensor_msgs/msg/Imu"
PANDAR_SCAN = "pandar_msgs/msg/PandarScan"

# sensor_msgs/PointField datatypes.
_POINTFIELD_DTYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}


def _rosbags() -> Any:
    try:
        import rosbags.rosbag2 as rosbag2
        import rosbags.typesys as typesys
    except ImportError as e:  # pragma: no cover - exercised only without the extra
        raise ImportError(
            "ROS 2 bags need the `rosbags` package: pip install 'octopath[data]'"
        ) from e
    return rosbag2, typesys


@lru_cache(maxsize=1)
def typestore() -> Any:
    """A ROS 2 Humble type store with the Hesai ``pandar_msgs`` types registered."""
    _, typesys = _rosbags()
    store = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
    types = {}
    types.update(typesys.get_types_from_msg(PANDAR_PACKET_MSG, "pandar_msgs/msg/PandarPacket"))
    types.update(typesys.get_types_from_msg(PANDAR_SCAN_MSG, PANDAR_SCAN))
    store.register(types)
    return store


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag."""

    name: str
    msgtype: str
    count: int


@dataclass(frozen=True)
class BagInfo:
    """What a bag holds."""

    path: Path
    storage: str
    topics: tuple[TopicInfo, ...]
    start_ns: int
    end_ns: int

    @property
    def duration_s(self) -> float:
        """Time from the first to the last message (s)."""
        return (self.end_ns - self.start_ns) * 1e-9

    def topic_of_type(self, msgtype: str) -> str | None:
        """The first topic carrying ``msgtype``, if any."""
        return next((t.name for t in self.topics if t.msgtype == msgtype), None)


def _open(path: str | os.PathLike[str]) -> Any:
    rosbag2, _ = _rosbags()
    path = Path(path)
    if path.is_file() and path.suffix in (".db3", ".mcap"):
        path = path.parent
    try:
        reader = rosbag2.Reader(path)
        reader.open()
    except Exception as e:
        raise FormatError(f"{path}: not a readable ROS 2 bag: {e}") from None
    return reader


def inspect_bag(path: str | os.PathLike[str]) -> BagInfo:
    """Topics, message counts and time span of a bag (a folder with ``metadata.yaml``)."""
    reader = _open(path)
    try:
        topics = tuple(
            TopicInfo(c.topic, c.msgtype, c.msgcount)
            for c in sorted(reader.connections, key=lambda c: c.topic)
        )
        folder = Path(reader.path)
        storage = "mcap" if any(folder.glob("*.mcap")) else "sqlite3"
        return BagInfo(Path(path), storage, topics, reader.start_time, reader.end_time)
    except Exception as e:  # the storage's own errors (sqlite's CorruptError, MCAP's ...)
        raise FormatError(f"{path}: not a readable ROS 2 bag: {e}") from None
    finally:
        reader.close()


def iter_messages(
    path: str | os.PathLike[str], topics: Iterable[str] | None = None
) -> Iterator[tuple[str, int, Any]]:
    """Yields ``(topic, receive time ns, message)`` in time order, deserialised."""
    store = typestore()
    reader = _open(path)
    try:
        wanted = set(topics) if topics is not None else None
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        if wanted is not None and len({c.topic for c in conns}) != len(wanted):
            missing = wanted - {c.topic for c in conns}
            have = sorted({c.topic for c in reader.connections})
            raise ValueError(f"{path}: no topic(s) {sorted(missing)}; the bag has {have}")
        for conn, t_ns, raw in _storage_errors(reader.messages(connections=conns), path):
            try:
                msg = store.deserialize_cdr(raw, conn.msgtype)
            except Exception as e:
                what = f"a {conn.msgtype} on {conn.topic}"
                raise FormatError(f"{path}: cannot decode {what}: {e}") from None
            yield conn.topic, t_ns, msg
    finally:
        reader.close()


def _storage_errors(items: Iterator[Any], path: str | os.PathLike[str]) -> Iterator[Any]:
    """The items, with the storage's own errors (a corrupt sqlite page, a torn MCAP chunk)
    raised as ``FormatError`` naming the bag."""
    try:
        yield from items
    except Exception as e:
        raise FormatError(f"{path}: unreadable messages: {type(e).__name__}: {e}") from None


def stamp_ns(header: Any) -> int:
    """A ``std_msgs/Header``'s stamp in nanoseconds."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def pandar_packets(scan: Any) -> list[bytes]:
    """The valid bytes of each packet of a ``PandarScan``."""
    return [bytes(p.data[: min(int(p.size), len(p.data))]) for p in scan.packets]


def pointcloud2_fields(msg: Any) -> dict[str, np.ndarray]:
    """The fields of a ``PointCloud2`` as arrays (views into the message buffer)."""
    order = ">" if msg.is_bigendian else "<"
    names, formats, offsets = [], [], []
    for f in msg.fields:
        if f.datatype not in _POINTFIELD_DTYPES:
            raise FormatError(f"PointCloud2 field {f.name!r} has unknown datatype {f.datatype}")
        base = np.dtype(order + _POINTFIELD_DTYPES[f.datatype])
        names.append(f.name)
        formats.append(base if f.count <= 1 else np.dtype((base, (f.count,))))
        offsets.append(f.offset)
    dtype = np.dtype({"names": names, "formats": formats, "offsets": offsets,
                      "itemsize": msg.point_step})  # fmt: skip
    n = int(msg.width) * int(msg.height)
    data = np.asarray(msg.data, dtype=np.uint8)
    if msg.row_step * msg.height > len(data) or msg.point_step * msg.width > msg.row_step:
        raise FormatError(f"PointCloud2 of {n} points has only {len(data)} data bytes")
    rows = data[: msg.row_step * msg.height].reshape(msg.height, msg.row_step)
    packed = np.ascontiguousarray(rows[:, : msg.point_step * msg.width]).reshape(-1)
    records = packed.view(dtype)
    return {name: records[name] for name in names}


def pointcloud2_xyz(msg: Any) -> np.ndarray:
    """A ``PointCloud2``'s ``x, y, z`` as ``(N, 3)`` float32, non-finite points dropped."""
    fields = pointcloud2_fields(msg)
    xyz = np.column_stack([fields[k].astype(np.float32) for k in ("x", "y", "z")])
    return np.ascontiguousarray(xyz[np.isfinite(xyz).all(axis=1)])


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rad) of a quaternion, ZYX convention."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def read_odometry(path: str | os.PathLike[str], topic: str) -> dict[str, np.ndarray]:
    """A ``nav_msgs/Odometry`` topic as arrays: ``t`` (s, header stamps), ``x``, ``y``, ``yaw``,
    ``v_x``, ``omega_z``."""
    rows = []
    for _, _, m in iter_messages(path, [topic]):
        p, q, tw = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist
        rows.append((stamp_ns(m.header) * 1e-9, p.x, p.y, yaw_from_quaternion(q.x, q.y, q.z, q.w),
                     tw.linear.x, tw.angular.z))  # fmt: skip
    a = np.array(rows, dtype=np.float64).reshape(-1, 6)
    return dict(zip(("t", "x", "y", "yaw", "v_x", "omega_z"), a.T.copy()))


def read_imu(path: str | os.PathLike[str], topic: str) -> dict[str, np.ndarray]:
    """A ``sensor_msgs/Imu`` topic as arrays: ``t`` (s), ``yaw_rate`` (rad/s), ``accel_x``."""
    rows = [
        (stamp_ns(m.header) * 1e-9, m.angular_velocity.z, m.linear_acceleration.x)
        for _, _, m in iter_messages(path, [topic])
    ]
    a = np.array(rows, dtype=np.float64).reshape(-1, 3)
    return dict(zip(("t", "yaw_rate", "accel_x"), a.T.copy()))
