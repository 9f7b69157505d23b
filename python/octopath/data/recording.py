"""The recording format: one drive, simulated or real, as the rest of the pipeline reads it.

A recording is a folder::

    drive/
      recording.json          what it is: format, version, source, sensor mount, robot, params
      scans-00000.parquet     LiDAR scans, ``SHARD_SCANS`` per shard, in time order
      states.parquet          the robot's state log (estimated pose, speeds, wheel and gyro data,
                              ground truth when known)
      route.parquet           the reference route in the world frame

Each scan row holds its time ``t`` (s), the estimated base pose ``x, y, yaw`` in the world
(odometry) frame at that time, the ground-truth pose ``gt_x, gt_y, gt_yaw`` (null for real
drives), and its points in the *sensor* frame as flat lists: ``xyz`` (3 N float32),
``intensity`` (N float32) and ``ring`` (N uint16). ``recording.json`` is written last, so a
folder without it is an unfinished recording and is refused. Every Parquet file carries the
same description in its schema metadata (key ``octopath``). Shards are written atomically.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Mapping

import numpy as np

from octopath.errors import FormatError

FORMAT = "octopath-recording"
VERSION = 1
SHARD_SCANS = 100
STATE_COLUMNS = ("t", "x", "y", "yaw", "v", "omega")
_GT = ("gt_x", "gt_y", "gt_yaw")


def _polars() -> Any:
    try:
        import polars as pl
    except ImportError as e:  # pragma: no cover - only without the extra
        raise ImportError("recordings need polars: pip install 'octopath[data]'") from e
    return pl


@dataclass
class Scan:
    """One LiDAR scan of a recording."""

    t: float
    pose: np.ndarray
    """Estimated base pose ``(x, y, yaw)`` in the world frame."""
    points: np.ndarray
    """``(N, 3)`` float32 points in the sensor frame."""
    intensity: np.ndarray | None = None
    ring: np.ndarray | None = None
    true_pose: np.ndarray | None = None


def _write_parquet(df: Any, path: Path, meta: Mapping[str, Any]) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    df.write_parquet(tmp, metadata={"octopath": json.dumps(dict(meta), sort_keys=True)})
    os.replace(tmp, path)


def _column(values: np.ndarray | None, n: int, dtype: type) -> np.ndarray:
    """``values`` as ``dtype``, or zeros when absent."""
    return np.zeros(n, dtype) if values is None else np.asarray(values, dtype)


class RecordingWriter:
    """Writes a recording scan by scan (shards of ``SHARD_SCANS``), then states and route.

    Use it as a context manager; leaving the block without an exception finalises the folder.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        source: str,
        sensor_mount: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        sensor: str = "Pandar40P",
        params: Mapping[str, Any] | None = None,
    ) -> None:
        self.path = Path(path)
        if (self.path / "recording.json").exists():
            raise FileExistsError(f"{self.path} already holds a recording")
        self.path.mkdir(parents=True, exist_ok=True)
        if len(sensor_mount) != 6 or not np.all(np.isfinite(sensor_mount)):
            raise ValueError("sensor_mount must be 6 finite numbers: x, y, z, roll, pitch, yaw")
        self.meta: dict[str, Any] = {
            "format": FORMAT,
            "version": VERSION,
            "source": source,
            "sensor": sensor,
            "sensor_mount": [float(v) for v in sensor_mount],
            "params": dict(params or {}),
        }
        self._rows: list[dict[str, Any]] = []
        self._shards = 0
        self._scans = 0
        self._last_t = -np.inf

    def add_scan(self, scan: Scan) -> None:
        """Appends a scan; times must increase, points must be finite ``(N, 3)``."""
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
        gt = scan.true_pose
        self._rows.append({
            "t": float(scan.t),
            "x": float(scan.pose[0]), "y": float(scan.pose[1]), "yaw": float(scan.pose[2]),
            "gt_x": None if gt is None else float(gt[0]),
            "gt_y": None if gt is None else float(gt[1]),
            "gt_yaw": None if gt is None else float(gt[2]),
            "xyz": pts.reshape(-1),
            "intensity": _column(scan.intensity, n, np.float32),
            "ring": _column(scan.ring, n, np.uint16),
        })  # fmt: skip
        self._last_t = scan.t
        self._scans += 1
        if len(self._rows) >= SHARD_SCANS:
            self._flush()

    def _flush(self) -> None:
        if not self._rows:
            return
        pl = _polars()
        schema = {
            "t": pl.Float64, "x": pl.Float64, "y": pl.Float64, "yaw": pl.Float64,
            "gt_x": pl.Float64, "gt_y": pl.Float64, "gt_yaw": pl.Float64,
            "xyz": pl.List(pl.Float32), "intensity": pl.List(pl.Float32),
            "ring": pl.List(pl.UInt16),
        }  # fmt: skip
        columns = {k: [r[k] for r in self._rows] for k in schema}
        df = pl.DataFrame({k: pl.Series(k, v, dtype=schema[k]) for k, v in columns.items()})
        _write_parquet(df, self.path / f"scans-{self._shards:05d}.parquet", self.meta)
        self._shards += 1
        self._rows = []

    def finish(self, states: Mapping[str, np.ndarray], route: np.ndarray) -> None:
        """Writes the state log (columns ``t, x, y, yaw, v, omega`` at least), the reference
        route ``(K, 2)``, and finally ``recording.json``."""
        pl = _polars()
        self._flush()
        missing = [c for c in STATE_COLUMNS if c not in states]
        if missing:
            raise ValueError(f"states lack column(s) {missing}")
        n = len(states["t"])
        cols = {k: np.asarray(v, dtype=np.float64) for k, v in states.items()}
        if any(len(v) != n for v in cols.values()):
            raise ValueError("all state columns must have the same length")
        route = np.asarray(route, dtype=np.float64)
        if route.ndim != 2 or route.shape[1] != 2 or not np.isfinite(route).all():
            raise ValueError(f"route must be finite with shape (K, 2), got {route.shape}")
        _write_parquet(pl.DataFrame(cols), self.path / "states.parquet", self.meta)
        _write_parquet(
            pl.DataFrame({"x": route[:, 0], "y": route[:, 1]}),
            self.path / "route.parquet",
            self.meta,
        )
        self.meta["scans"] = self._scans
        self.meta["shards"] = self._shards
        tmp = self.path / ".recording.json.tmp"
        tmp.write_text(json.dumps(self.meta, indent=2, sort_keys=True) + "\n")
        os.replace(tmp, self.path / "recording.json")


class Recording:
    """A finished recording, read lazily (scans shard by shard)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        meta_path = self.path / "recording.json"
        if not meta_path.is_file():
            raise FormatError(f"{self.path}: not a finished recording (no recording.json)")
        try:
            self.meta: dict[str, Any] = json.loads(meta_path.read_text())
        except ValueError as e:
            raise FormatError(f"{meta_path}: not JSON: {e}") from None
        if self.meta.get("format") != FORMAT:
            raise FormatError(f"{meta_path}: format is {self.meta.get('format')!r}, not {FORMAT}")
        if self.meta.get("version") != VERSION:
            raise FormatError(f"{meta_path}: version {self.meta.get('version')} is not {VERSION}")
        self.shards = sorted(self.path.glob("scans-*.parquet"))
        if len(self.shards) != self.meta.get("shards"):
            raise FormatError(
                f"{self.path}: {len(self.shards)} scan shards, recording.json says "
                f"{self.meta.get('shards')}"
            )

    @property
    def num_scans(self) -> int:
        """Number of scans."""
        return int(self.meta["scans"])

    @property
    def sensor_mount(self) -> np.ndarray:
        """The sensor's pose on the robot: ``x, y, z, roll, pitch, yaw``."""
        return np.asarray(self.meta["sensor_mount"], dtype=np.float64)

    def states(self) -> dict[str, np.ndarray]:
        """The state log as float64 columns."""
        df = _polars().read_parquet(self.path / "states.parquet")
        return {c: df[c].to_numpy() for c in df.columns}

    def route(self) -> np.ndarray:
        """The reference route, ``(K, 2)`` world frame."""
        df = _polars().read_parquet(self.path / "route.parquet")
        return np.column_stack([df["x"].to_numpy(), df["y"].to_numpy()])

    def scan_times(self) -> np.ndarray:
        """Times of all scans, without reading their points."""
        pl = _polars()
        if not self.shards:
            return np.zeros(0)
        return pl.concat([pl.read_parquet(s, columns=["t"]) for s in self.shards])["t"].to_numpy()

    def scans(self) -> Iterator[Scan]:
        """Yields the scans in time order."""
        pl = _polars()
        for shard in self.shards:
            df = pl.read_parquet(shard)
            for row in df.iter_rows(named=True):
                gt = (
                    None
                    if row["gt_x"] is None
                    else np.array([row["gt_x"], row["gt_y"], row["gt_yaw"]])
                )
                yield Scan(
                    t=row["t"],
                    pose=np.array([row["x"], row["y"], row["yaw"]]),
                    points=np.asarray(row["xyz"], dtype=np.float32).reshape(-1, 3),
                    intensity=np.asarray(row["intensity"], dtype=np.float32),
                    ring=np.asarray(row["ring"], dtype=np.uint16),
                    true_pose=gt,
                )
