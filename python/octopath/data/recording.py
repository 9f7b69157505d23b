"""The recording format: one drive, simulated or real, as the rest of the pipeline reads it.

A recording is a folder::

    drive/
      manifest.json     what it is: format, version, source, seed, sensor and its mount, every
                        parameter, counts; written last, so a folder without it is unfinished
      frames.parquet    one row per LiDAR frame (polars): time ``t`` (s), estimated base pose
                        ``x, y, yaw`` (world/odometry frame), ground truth ``gt_x, gt_y, gt_yaw``
                        (null when unknown), ``wheel_l, wheel_r`` (rad/s), ``gyro`` (rad/s),
                        ``scenario``, ``route_id``, and where its points are: ``offset, count``
      points.npy        every frame's points, ``(P, 3)`` float32 in the *sensor* frame
      intensity.npy     ``(P,)`` float32;  ring.npy ``(P,)`` uint16
      states.parquet    the high-rate state log (``t, x, y, yaw, v, omega`` at least)
      route.parquet     the reference route ``x, y`` in the world frame

The point files are NumPy ``.npy`` (NEP 1), appended frame by frame behind a header reserved at
the start and completed when the recording is finished; they are read memory-mapped, so a
frame's points come back as a view, without copies. Every Parquet file carries the manifest in
its schema metadata (key ``octopath``). Interrupted recordings are refused, and never touch
other recordings: each lives in its own folder.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO, Iterator, Mapping

import numpy as np

from octopath.errors import FormatError

FORMAT = "octopath-recording"
VERSION = 1
STATE_COLUMNS = ("t", "x", "y", "yaw", "v", "omega")
_GT = ("gt_x", "gt_y", "gt_yaw")
_HEADER_BYTES = 128  # room for any shape up to 10^15 rows


def _polars() -> Any:
    try:
        import polars as pl
    except ImportError as e:  # pragma: no cover - only without the extra
        raise ImportError("recordings need polars: pip install 'octopath[data]'") from e
    return pl


@dataclass
class Scan:
    """One LiDAR frame of a recording."""

    t: float
    pose: np.ndarray
    """Estimated base pose ``(x, y, yaw)`` in the world frame."""
    points: np.ndarray
    """``(N, 3)`` float32 points in the sensor frame."""
    intensity: np.ndarray | None = None
    ring: np.ndarray | None = None
    true_pose: np.ndarray | None = None
    wheel_speeds: tuple[float, float] | None = None
    gyro: float | None = None


class _NpyAppender:
    """Appends rows to a ``.npy`` file whose header is rewritten with the final length."""

    def __init__(self, path: Path, dtype: np.dtype, row: tuple[int, ...]) -> None:
        self.path, self.dtype, self.row, self.rows = path, np.dtype(dtype), row, 0
        self.file: BinaryIO = path.open("wb")
        self.file.write(self._header())

    def _header(self) -> bytes:
        shape = (self.rows, *self.row)
        text = f"{{'descr': '{self.dtype.str}', 'fortran_order': False, 'shape': {shape}, }}"
        pad = _HEADER_BYTES - 10 - len(text) - 1
        return (
            b"\x93NUMPY\x01\x00"
            + (_HEADER_BYTES - 10).to_bytes(2, "little")
            + (text + " " * pad + "\n").encode("latin1")
        )

    def append(self, values: np.ndarray) -> None:
        self.file.write(np.ascontiguousarray(values, dtype=self.dtype).tobytes())
        self.rows += len(values)

    def close(self) -> None:
        self.file.seek(0)
        self.file.write(self._header())
        self.file.close()


def _write_parquet(df: Any, path: Path, meta: Mapping[str, Any]) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    df.write_parquet(tmp, metadata={"octopath": json.dumps(dict(meta), sort_keys=True)})
    os.replace(tmp, path)


def _column(values: np.ndarray | None, n: int, dtype: type) -> np.ndarray:
    """``values`` as ``dtype``, or zeros when absent."""
    return np.zeros(n, dtype) if values is None else np.asarray(values, dtype)


class RecordingWriter:
    """Writes a recording frame by frame, then the state log and route, then the manifest."""

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        source: str,
        sensor_mount: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        sensor: str = "Pandar40P",
        seed: int | None = None,
        scenario: str = "",
        route_id: str = "",
        params: Mapping[str, Any] | None = None,
    ) -> None:
        self.path = Path(path)
        if (self.path / "manifest.json").exists():
            raise FileExistsError(f"{self.path} already holds a recording")
        if len(sensor_mount) != 6 or not np.all(np.isfinite(sensor_mount)):
            raise ValueError("sensor_mount must be 6 finite numbers: x, y, z, roll, pitch, yaw")
        self.path.mkdir(parents=True, exist_ok=True)
        self.meta: dict[str, Any] = {
            "format": FORMAT,
            "version": VERSION,
            "source": source,
            "seed": seed,
            "sensor": sensor,
            "sensor_mount": [float(v) for v in sensor_mount],
            "scenario": scenario,
            "route_id": route_id,
            "params": dict(params or {}),
        }
        self._frames: list[dict[str, Any]] = []
        self._points = _NpyAppender(self.path / "points.npy", np.float32, (3,))
        self._intensity = _NpyAppender(self.path / "intensity.npy", np.float32, ())
        self._ring = _NpyAppender(self.path / "ring.npy", np.uint16, ())
        self._last_t = -np.inf

    def add_scan(self, scan: Scan) -> None:
        """Appends a frame; times must increase, points must be finite ``(N, 3)``."""
        pts = np.asarray(scan.points, dtype=np.float32)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"scan points must have shape (N, 3), got {pts.shape}")
        if not np.isfinite(pts).all():
            raise ValueError("scan points must be finite")
        if not scan.t > self._last_t:
            raise ValueError(f"scan times must increase: {scan.t} after {self._last_t}")
        n = len(pts)
        for name, a in (("intensity", scan.intensity), ("ring", scan.ring)):
            if a is not None and len(a) != n:
                raise ValueError(f"scan {name} has {len(a)} values for {n} points")
        gt, wheels = scan.true_pose, scan.wheel_speeds
        self._frames.append({
            "t": float(scan.t), "x": float(scan.pose[0]), "y": float(scan.pose[1]),
            "yaw": float(scan.pose[2]),
            **{k: None if gt is None else float(gt[i]) for i, k in enumerate(_GT)},
            "wheel_l": None if wheels is None else float(wheels[0]),
            "wheel_r": None if wheels is None else float(wheels[1]),
            "gyro": None if scan.gyro is None else float(scan.gyro),
            "offset": self._points.rows, "count": n,
        })  # fmt: skip
        self._points.append(pts)
        self._intensity.append(_column(scan.intensity, n, np.float32))
        self._ring.append(_column(scan.ring, n, np.uint16))
        self._last_t = scan.t

    def finish(self, states: Mapping[str, np.ndarray], route: np.ndarray) -> None:
        """Writes the state log (``t, x, y, yaw, v, omega`` at least), the reference route
        ``(K, 2)``, the frame table, and last the manifest."""
        pl = _polars()
        missing = [c for c in STATE_COLUMNS if c not in states]
        if missing:
            raise ValueError(f"states lack column(s) {missing}")
        cols = {k: np.asarray(v, dtype=np.float64) for k, v in states.items()}
        n = len(cols["t"])
        if any(len(v) != n for v in cols.values()):
            raise ValueError("all state columns must have the same length")
        route = np.asarray(route, dtype=np.float64)
        if route.ndim != 2 or route.shape[1] != 2 or not np.isfinite(route).all():
            raise ValueError(f"route must be finite with shape (K, 2), got {route.shape}")
        for f in (self._points, self._intensity, self._ring):
            f.close()
        floats = ("t", "x", "y", "yaw", *_GT, "wheel_l", "wheel_r", "gyro")
        schema = {**dict.fromkeys(floats, pl.Float64), "offset": pl.Int64, "count": pl.Int64}
        frames = pl.DataFrame(self._frames, schema=schema).with_columns(
            pl.lit(self.meta["scenario"]).alias("scenario"),
            pl.lit(self.meta["route_id"]).alias("route_id"),
        )
        self.meta.update(frames=len(self._frames), points=self._points.rows)
        _write_parquet(frames, self.path / "frames.parquet", self.meta)
        _write_parquet(pl.DataFrame(cols), self.path / "states.parquet", self.meta)
        route_df = pl.DataFrame({"x": route[:, 0], "y": route[:, 1]})
        _write_parquet(route_df, self.path / "route.parquet", self.meta)
        tmp = self.path / ".manifest.json.tmp"
        tmp.write_text(json.dumps(self.meta, indent=2, sort_keys=True) + "\n")
        os.replace(tmp, self.path / "manifest.json")


class Recording:
    """A finished recording; frames are read lazily and points memory-mapped."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        manifest = self.path / "manifest.json"
        if not manifest.is_file():
            raise FormatError(f"{self.path}: not a finished recording (no manifest.json)")
        try:
            self.meta: dict[str, Any] = json.loads(manifest.read_text())
        except ValueError as e:
            raise FormatError(f"{manifest}: not JSON: {e}") from None
        if self.meta.get("format") != FORMAT:
            raise FormatError(f"{manifest}: format is {self.meta.get('format')!r}, not {FORMAT}")
        if self.meta.get("version") != VERSION:
            raise FormatError(f"{manifest}: version {self.meta.get('version')} is not {VERSION}")
        try:
            self._points = np.load(self.path / "points.npy", mmap_mode="r")
            self._intensity = np.load(self.path / "intensity.npy", mmap_mode="r")
            self._ring = np.load(self.path / "ring.npy", mmap_mode="r")
        except (OSError, ValueError) as e:
            raise FormatError(f"{self.path}: unreadable point files: {e}") from None
        if not (len(self._points) == len(self._intensity) == len(self._ring)
                == self.meta.get("points")):  # fmt: skip
            raise FormatError(f"{self.path}: point files disagree with the manifest")
        self._frames: Any = None

    @property
    def num_scans(self) -> int:
        """Number of LiDAR frames."""
        return int(self.meta["frames"])

    @property
    def sensor_mount(self) -> np.ndarray:
        """The sensor's pose on the robot: ``x, y, z, roll, pitch, yaw``."""
        return np.asarray(self.meta["sensor_mount"], dtype=np.float64)

    def frames(self) -> Any:
        """The frame table (a polars DataFrame)."""
        if self._frames is None:
            self._frames = _polars().read_parquet(self.path / "frames.parquet")
            if len(self._frames) != self.num_scans:
                raise FormatError(f"{self.path}: frames.parquet disagrees with the manifest")
        return self._frames

    def states(self) -> dict[str, np.ndarray]:
        """The state log as float64 columns."""
        df = _polars().read_parquet(self.path / "states.parquet")
        return {c: df[c].to_numpy() for c in df.columns}

    def route(self) -> np.ndarray:
        """The reference route, ``(K, 2)`` world frame."""
        df = _polars().read_parquet(self.path / "route.parquet")
        return np.column_stack([df["x"].to_numpy(), df["y"].to_numpy()])

    def scan_times(self) -> np.ndarray:
        """Times of all frames."""
        return self.frames()["t"].to_numpy()

    def scan(self, i: int) -> Scan:
        """Frame ``i``; its point arrays are views of the memory-mapped files."""
        row = self.frames().row(i, named=True)
        lo, hi = row["offset"], row["offset"] + row["count"]
        gt = None if row["gt_x"] is None else np.array([row[k] for k in _GT])
        wheels = None if row["wheel_l"] is None else (row["wheel_l"], row["wheel_r"])
        return Scan(
            t=row["t"], pose=np.array([row["x"], row["y"], row["yaw"]]),
            points=self._points[lo:hi], intensity=self._intensity[lo:hi],
            ring=self._ring[lo:hi], true_pose=gt, wheel_speeds=wheels, gyro=row["gyro"],
        )  # fmt: skip

    def scans(self) -> Iterator[Scan]:
        """Yields the frames in time order."""
        for i in range(self.num_scans):
            yield self.scan(i)
