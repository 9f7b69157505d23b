"""Builders of ROS 2 messages for tests (through rosbags' type store)."""

from __future__ import annotations

import math

import numpy as np

from octopath.data import rosbag


def _types():
    return rosbag.typestore().types


def header(t_ns: int, frame: str = "base_link"):
    m = _types()
    stamp = m["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9)
    return m["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)


def _v3(x: float = 0.0, y: float = 0.0, z: float = 0.0):
    return _types()["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))


def _yaw_quat(yaw: float):
    q = _types()["geometry_msgs/msg/Quaternion"]
    return q(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def odometry(t_ns: int, x: float, y: float, yaw: float, v: float = 0.0, w: float = 0.0):
    m = _types()
    point = m["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0)
    pose = m["geometry_msgs/msg/Pose"](position=point, orientation=_yaw_quat(yaw))
    twist = m["geometry_msgs/msg/Twist"](linear=_v3(v), angular=_v3(z=w))
    return m[rosbag.ODOMETRY](
        header=header(t_ns, "odom"),
        child_frame_id="base_link",
        pose=m["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=m["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
    )


def imu(t_ns: int, yaw_rate: float, yaw: float = 0.0):
    return _types()[rosbag.IMU](
        header=header(t_ns, "imu"),
        orientation=_yaw_quat(yaw),
        orientation_covariance=np.zeros(9),
        angular_velocity=_v3(z=yaw_rate),
        angular_velocity_covariance=np.zeros(9),
        linear_acceleration=_v3(z=9.81),
        linear_acceleration_covariance=np.zeros(9),
    )


def pointcloud2(t_ns: int, xyz: np.ndarray, intensity: np.ndarray):
    """A PointCloud2 with x, y, z, a padding float and intensity (20-byte points)."""
    m = _types()
    n = len(xyz)
    point = np.zeros(n, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("_", "<f4"),
                               ("intensity", "<f4")])  # fmt: skip
    point["x"], point["y"], point["z"], point["intensity"] = *xyz.T, intensity
    pf = m["sensor_msgs/msg/PointField"]
    fields = [pf(name=k, offset=o, datatype=7, count=1)
              for k, o in (("x", 0), ("y", 4), ("z", 8), ("intensity", 16))]  # fmt: skip
    return m[rosbag.POINTCLOUD2](header=header(t_ns, "lidar"), height=1, width=n, fields=fields,
                                 is_bigendian=False, point_step=20, row_step=20 * n,
                                 data=point.view(np.uint8), is_dense=False)  # fmt: skip
