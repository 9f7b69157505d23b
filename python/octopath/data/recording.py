"""The recording format: one drive, simulated or real, as the rest of the pipeline reads it.

A recording is a folder (format version 2)::

    drive/
      manifest.json     what it is: format, version, source, seed, sensor and its mount, the
                        LiDAR's calibration (``lidar``, once), every parameter, counts, and each
                        file's size and SHA-256 (``files``)
      frames.parquet    one row per LiDAR frame (polars): time ``t`` (s), estimated base pose
                        ``x, y, yaw`` (world/odometry frame), ground truth ``gt_x, gt_y, gt_yaw``
                        (null when unknown), ``wheel_l, wheel_r`` (rad/s), ``gyro`` (rad/s),
                        ``scenario``, ``route_id``, ``offset, count`` (the frame's first point
                        and number of points), and where its chunk of ``scans.bin`` is
      scans.bin         one chunk per frame (:mod:`octopath.data.frame_store`): a range image
                        of 40 rings × C columns in 4 mm units when the scan is one (decoded
                        Pandar40P revolutions, simulated scans), else the points themselves;
                        zstd-compressed when that helps, CRC-32 checked on every read
      states.parquet    the high-rate state log (``t, x, y, yaw, v, omega`` at least)
      route.parquet     the reference route ``x, y`` in the world frame

Range images are lossless: points rebuilt from one (in Rust, :class:`octopath.RangeCodec`) are
bit-identical to the decoder's or the simulator's, in the same order, or the frame is stored as
points. A recording is written into a hidden temporary folder beside its destination and
renamed into place when finished, so a folder at the destination is always complete.

Version 1 (``points.npy`` float32 ``(P, 3)``, ``intensity.npy``, ``ring.npy``, memory-mapped)
still reads, checked on open; ``octopath convert`` rewrites it as version 2.

Everything read is checked before it is trusted: the manifest's schema, file sizes and
checksums, the frame table's columns, offsets and counts against the point data, finite poses
and routes, increasing times. Any problem is a :class:`octopath.FormatError` naming the file
(and the frame); errors of the libraries underneath never escape.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, BinaryIO, Iterator, Mapping

import numpy as np

from octopath.data import checks, frame_store
from octopath.errors import FormatError

FORMAT = "octopath-recording"
VERSION = 2
READS = (1, 2)
STATE_COLUMNS = ("t", "x", "y", "yaw", "v", "omega")
_GT = ("gt_x", "gt_y", "gt_yaw")
_FLOATS = ("t", "x", "y", "yaw", *_GT, "wheel_l", "wheel_r", "gyro")
_CHUNK = {"layout": "int", "columns": "int", "has_intensity": "bool", "has_ring": "bool",
          "codec": "int", "chunk_offset": "int", "chunk_bytes": "int", "raw_bytes": "int",
          "crc32": "int"}  # fmt: skip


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
    column: np.ndarray | None = None
    """Writing only, optional: each point's range-image column where the sensor model knows
    it (the simulator does); it saves finding columns from the points' azimuths."""
    units: np.ndarray | None = None
    """Writing only, optional, with ``column``: each point's range in 4 mm units where the
    sensor model knows it (the simulator does); the writer then only checks that the points
    are those cells instead of deriving them."""


@dataclass(frozen=True)
class LidarModel:
    """A spinning 40-laser LiDAR's geometry, stored once in a recording's manifest: per-laser
    elevations and azimuth offsets (deg, laser order) and, for the simulator's grid of columns,
    its azimuth step (deg); without a step each column is a decoded firing."""

    elevation_deg: tuple[float, ...]
    azimuth_offset_deg: tuple[float, ...]
    azimuth_step: float | None = None

    @classmethod
    def from_calibration(cls, csv: str | os.PathLike[str],
                         azimuth_step: float | None = None) -> LidarModel:  # fmt: skip
        """From a Pandar40P calibration CSV."""
        from octopath import PandarDecoder

        dec = PandarDecoder(Path(csv))
        return cls(tuple(map(float, dec.elevations)), tuple(map(float, dec.azimuth_offsets)),
                   azimuth_step)  # fmt: skip

    @classmethod
    def from_json(cls, data: Any, where: Path) -> LidarModel:
        """From a manifest's ``lidar`` entry; ``FormatError`` when it is not one."""
        try:
            step = data["azimuth_step"]
            model = cls(tuple(float(v) for v in data["elevation_deg"]),
                        tuple(float(v) for v in data["azimuth_offset_deg"]),
                        None if step is None else float(step))  # fmt: skip
            model.codec  # noqa: B018 - validates the angles
        except (KeyError, TypeError, ValueError) as e:
            raise FormatError(f"{where}: bad 'lidar' entry: {e}") from None
        return model

    def to_json(self) -> dict[str, Any]:
        """The manifest's ``lidar`` entry."""
        return {"elevation_deg": list(self.elevation_deg),
                "azimuth_offset_deg": list(self.azimuth_offset_deg),
                "azimuth_step": self.azimuth_step, "unit_m": 0.004}  # fmt: skip

    @cached_property
    def codec(self) -> Any:
        """The :class:`octopath.RangeCodec` of this geometry."""
        from octopath import RangeCodec

        return RangeCodec(list(self.elevation_deg), list(self.azimuth_offset_deg),
                          azimuth_step=self.azimuth_step)  # fmt: skip


def _write_parquet(df: Any, path: Path, meta: Mapping[str, Any]) -> None:
    df.write_parquet(path, metadata={"octopath": json.dumps(dict(meta), sort_keys=True)})


def _byte_intensity(intensity: np.ndarray | None, n: int) -> tuple[bool, np.ndarray | None]:
    """(fits an image, uint8 values or None when uninformative) of a scan's intensity."""
    if intensity is None:
        return True, None
    a = np.asarray(intensity)
    if len(a) != n:
        return False, None
    if not a.any():
        return True, None
    b = a.astype(np.uint8)
    return bool(np.array_equal(b, a)), b


class RecordingWriter:
    """Writes a recording frame by frame, then the state log and route, then the manifest.

    With ``lidar`` (a :class:`LidarModel`) each scan that is exactly a range image of that
    sensor is stored as one; every other scan (or all, without ``lidar``) is stored as points.
    ``compress=False`` stores chunks raw. Everything goes to a temporary folder beside ``path``
    that :meth:`finish` renames to ``path``."""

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
        lidar: LidarModel | None = None,
        compress: bool = True,
    ) -> None:
        self.path = Path(path)
        if (self.path / "manifest.json").exists():
            raise FileExistsError(f"{self.path} already holds a recording")
        if self.path.exists() and (not self.path.is_dir() or any(self.path.iterdir())):
            raise FileExistsError(f"{self.path} exists and is not an empty folder")
        if len(sensor_mount) != 6 or not np.all(np.isfinite(sensor_mount)):
            raise ValueError("sensor_mount must be 6 finite numbers: x, y, z, roll, pitch, yaw")
        self.lidar, self.compress = lidar, compress
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", suffix=".partial",
                                          dir=self.path.parent))  # fmt: skip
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
            "lidar": None if lidar is None else lidar.to_json(),
            "compression": "zstd" if compress else "none",
        }
        self._frames: list[dict[str, Any]] = []
        self._bin: BinaryIO = (self._tmp / "scans.bin").open("wb")
        self._at = self._points = 0
        self._last_t = -np.inf

    def _image(self, pts: np.ndarray, scan: Scan) -> frame_store.Chunk | None:
        if self.lidar is None or scan.ring is None:
            return None
        fits, inten = _byte_intensity(scan.intensity, len(pts))
        if not fits:
            return None
        ring = np.ascontiguousarray(scan.ring, np.uint16)
        col = None if scan.column is None else np.ascontiguousarray(scan.column, np.uint16)
        units = None if scan.units is None or col is None else np.ascontiguousarray(
            scan.units, np.uint16)  # fmt: skip
        return frame_store.encoded_image_chunk(self.lidar.codec, pts, ring, col, inten,
                                               self.compress, units)  # fmt: skip

    def add_scan(self, scan: Scan) -> None:
        """Appends a frame; times must increase, points must be finite ``(N, 3)``."""
        pts = np.ascontiguousarray(scan.points, dtype=np.float32)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"scan points must have shape (N, 3), got {pts.shape}")
        if not np.isfinite(pts).all():
            raise ValueError("scan points must be finite")
        if not scan.t > self._last_t or not math.isfinite(scan.t):
            raise ValueError(f"scan times must increase: {scan.t} after {self._last_t}")
        pose = np.asarray(scan.pose, dtype=np.float64)
        if pose.shape != (3,) or not np.isfinite(pose).all():
            raise ValueError(f"scan pose must be 3 finite numbers, got {scan.pose}")
        n = len(pts)
        for name, a in (("intensity", scan.intensity), ("ring", scan.ring),
                        ("column", scan.column), ("units", scan.units)):  # fmt: skip
            if a is not None and len(a) != n:
                raise ValueError(f"scan {name} has {len(a)} values for {n} points")
        chunk = self._image(pts, scan)
        if chunk is None:
            inten = None
            if scan.intensity is not None and np.any(scan.intensity):
                inten = np.asarray(scan.intensity, np.float32)
            ring = None if scan.ring is None else np.asarray(scan.ring, np.uint16)
            chunk = frame_store.points_chunk(pts, inten, ring, self.compress)
        gt, wheels = scan.true_pose, scan.wheel_speeds
        self._frames.append({
            "t": float(scan.t), "x": float(pose[0]), "y": float(pose[1]), "yaw": float(pose[2]),
            **{k: None if gt is None else float(gt[i]) for i, k in enumerate(_GT)},
            "wheel_l": None if wheels is None else float(wheels[0]),
            "wheel_r": None if wheels is None else float(wheels[1]),
            "gyro": None if scan.gyro is None else float(scan.gyro),
            "offset": self._points, "count": n,
            "layout": chunk.layout, "columns": chunk.columns,
            "has_intensity": chunk.has_intensity, "has_ring": chunk.has_ring,
            "codec": chunk.codec, "chunk_offset": self._at, "chunk_bytes": len(chunk.data),
            "raw_bytes": chunk.raw_bytes, "crc32": chunk.crc32,
        })  # fmt: skip
        pad = -len(chunk.data) % frame_store.ALIGN
        self._bin.write(chunk.data + b"\0" * pad)
        self._at += len(chunk.data) + pad
        self._points += n
        self._last_t = scan.t

    def finish(self, states: Mapping[str, np.ndarray], route: np.ndarray) -> None:
        """Writes the state log (``t, x, y, yaw, v, omega`` at least), the reference route
        ``(K, 2)``, the frame table and the manifest, then moves the folder into place."""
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
        self._bin.close()
        chunk = {k: pl.Boolean if v == "bool" else pl.Int64 for k, v in _CHUNK.items()}
        schema = {**dict.fromkeys(_FLOATS, pl.Float64), "offset": pl.Int64, "count": pl.Int64,
                  **chunk}  # fmt: skip
        frames = pl.DataFrame(self._frames, schema=schema).with_columns(
            pl.lit(self.meta["scenario"]).alias("scenario"),
            pl.lit(self.meta["route_id"]).alias("route_id"),
        )
        self.meta.update(frames=len(self._frames), points=self._points)
        tmp = self._tmp
        _write_parquet(frames, tmp / "frames.parquet", self.meta)
        _write_parquet(pl.DataFrame(cols), tmp / "states.parquet", self.meta)
        _write_parquet(pl.DataFrame({"x": route[:, 0], "y": route[:, 1]}),
                       tmp / "route.parquet", self.meta)  # fmt: skip
        names = ("frames.parquet", "states.parquet", "route.parquet", "scans.bin")
        self.meta["files"] = {name: checks.file_entry(tmp / name) for name in names}
        (tmp / "manifest.json").write_text(json.dumps(self.meta, indent=2, sort_keys=True) + "\n")
        if self.path.exists():
            self.path.rmdir()  # an empty folder (checked in __init__)
        os.replace(tmp, self.path)

    def abort(self) -> None:
        """Discards everything written so far."""
        if not self._bin.closed:
            self._bin.close()
        shutil.rmtree(self._tmp, ignore_errors=True)


class Recording:
    """A finished recording, checked on open; frames are read lazily."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        manifest = self.path / "manifest.json"
        if not manifest.is_file():
            raise FormatError(f"{self.path}: not a finished recording (no manifest.json)")
        with checks.reading(manifest):
            text = manifest.read_text()
        try:
            self.meta: dict[str, Any] = json.loads(text)
        except ValueError as e:
            raise FormatError(f"{manifest}: not JSON: {e}") from None
        if not isinstance(self.meta, dict) or self.meta.get("format") != FORMAT:
            fmt = self.meta.get("format") if isinstance(self.meta, dict) else None
            raise FormatError(f"{manifest}: format is {fmt!r}, not {FORMAT}")
        if self.meta.get("version") not in READS:
            raise FormatError(f"{manifest}: version {self.meta.get('version')} is not one of "
                              f"{READS}")  # fmt: skip
        checks.check_manifest(self.meta, manifest)
        self.version = int(self.meta["version"])
        self.lidar: LidarModel | None = None
        self._zeros = np.zeros(0, np.float32)
        if self.version == 1:
            self._open_v1()
        else:
            self._open_v2(manifest)
        self._frames = self._read_frames()
        self._rows: list[dict[str, Any]] = self._frames.to_dicts()  # a polars row costs more

    # ---- opening -----------------------------------------------------------------------------

    def _open_v1(self) -> None:
        p = self.path
        rows = [checks.npy_rows(p / "points.npy", "<f4", (3,)),
                checks.npy_rows(p / "intensity.npy", "<f4", ()),
                checks.npy_rows(p / "ring.npy", "<u2", ())]  # fmt: skip
        if not rows[0] == rows[1] == rows[2] == self.meta["points"]:
            raise FormatError(f"{p}: point files disagree with the manifest "
                              f"({rows} rows, {self.meta['points']} points)")  # fmt: skip
        with checks.reading(p / "points.npy"):
            self._points = np.load(p / "points.npy", mmap_mode="r")
            self._intensity = np.load(p / "intensity.npy", mmap_mode="r")
            self._ring = np.load(p / "ring.npy", mmap_mode="r")

    def _open_v2(self, manifest: Path) -> None:
        files = self.meta.get("files")
        names = ("frames.parquet", "states.parquet", "route.parquet", "scans.bin")
        if not isinstance(files, dict) or any(n not in files for n in names):
            raise FormatError(f"{manifest}: 'files' must list {', '.join(names)}")
        for name in names:
            # scans.bin is checked chunk by chunk as frames are read (CRC-32 in the frame
            # table, itself checksummed); verify() hashes it whole.
            checks.check_file(self.path / name, files[name], hash_it=name != "scans.bin")
        if self.meta.get("lidar") is not None:
            self.lidar = LidarModel.from_json(self.meta["lidar"], manifest)
        self._bin_path = self.path / "scans.bin"
        size = self._bin_path.stat().st_size
        # A plain ndarray view of the mapping: slicing a np.memmap costs 10x more per frame.
        self._bin: Any = (np.memmap(self._bin_path, np.uint8, "r").view(np.ndarray) if size
                          else np.zeros(0, np.uint8))  # fmt: skip

    def _read_frames(self) -> Any:
        pl = _polars()
        where = self.path / "frames.parquet"
        with checks.reading(where):
            df = pl.read_parquet(where)
        need = {**dict.fromkeys(_FLOATS, "float"), "offset": "int", "count": "int"}
        if self.version >= 2:
            need.update(_CHUNK)
        checks.check_columns(df, where, need)
        if len(df) != self.num_scans:
            raise FormatError(f"{where}: {len(df)} frames, the manifest says {self.num_scans}")
        t = df["t"].to_numpy()
        for c in ("t", "x", "y", "yaw"):
            if df[c].null_count():
                raise FormatError(f"{where}: {c} has nulls")
            checks.check_finite(df[c].to_numpy(), where, c)
        for c in (*_GT, "wheel_l", "wheel_r", "gyro"):
            checks.check_finite(df[c].to_numpy(), where, c, nulls=True)
        checks.check_increasing(t, where, "frame times", strict=True)
        count, offset = df["count"].to_numpy(), df["offset"].to_numpy()
        if (count < 0).any():
            raise FormatError(f"{where}: negative count at frame {int(np.argmax(count < 0))}")
        starts = np.concatenate([[0], np.cumsum(count)[:-1]]) if len(count) else count
        bad = offset != starts
        if bad.any():
            raise FormatError(f"{where}: offset of frame {int(np.argmax(bad))} is "
                              "not where the previous frame ends")  # fmt: skip
        if int(count.sum()) != self.meta["points"]:
            raise FormatError(f"{where}: counts add up to {int(count.sum())} points, the "
                              f"manifest says {self.meta['points']}")  # fmt: skip
        if self.version >= 2:
            self._check_chunks(df, where)
        return df

    def _check_chunks(self, df: Any, where: Path) -> None:
        a = {k: df[k].to_numpy() for k in _CHUNK}
        n, layout, cols = df["count"].to_numpy(), a["layout"], a["columns"]
        # Checked for all frames at once; the first bad one is then described on its own.
        # Sizes beyond 2^40 are refused before any product could overflow int64.
        huge = (cols > 2**40) | (n > 2**40) | (a["raw_bytes"] > 2**40)
        end = a["chunk_offset"] + a["chunk_bytes"]
        bad = huge | ~np.isin(layout, (frame_store.POINTS, frame_store.IMAGE))
        bad |= (layout == frame_store.IMAGE) & ((self.lidar is None) | (cols < 0)
                                                | (n > frame_store.RINGS * cols))  # fmt: skip
        bad |= (a["chunk_offset"] < 0) | (a["chunk_bytes"] < 0) | (end > len(self._bin))
        firing = self.lidar is not None and self.lidar.azimuth_step is None
        raw = np.where(huge, -1, frame_store.expected_raw_bytes(
            layout, n, cols, firing, a["has_intensity"], a["has_ring"]))  # fmt: skip
        bad |= a["raw_bytes"] != raw
        if bad.any():
            i = int(np.argmax(bad))
            raise FormatError(f"{where}, frame {i}: {self._chunk_problem(df, a, i)}")

    def _chunk_problem(self, df: Any, a: dict[str, np.ndarray], i: int) -> str:
        """What is wrong with frame ``i``'s chunk (found bad by :meth:`_check_chunks`)."""
        layout, cols, n = int(a["layout"][i]), int(a["columns"][i]), int(df["count"][i])
        if layout not in (frame_store.POINTS, frame_store.IMAGE):
            return f"layout {layout}"
        if layout == frame_store.IMAGE and (self.lidar is None or cols < 0
                                            or n > frame_store.RINGS * cols):  # fmt: skip
            return f"a range image of {cols} columns for {n} points"
        lo, size = int(a["chunk_offset"][i]), int(a["chunk_bytes"][i])
        if lo < 0 or size < 0 or lo + size > len(self._bin):
            return "chunk outside scans.bin"
        return f"raw size {a['raw_bytes'][i]} does not fit its points"

    # ---- reading -----------------------------------------------------------------------------

    @property
    def num_scans(self) -> int:
        """Number of LiDAR frames."""
        return int(self.meta["frames"])

    @property
    def sensor_mount(self) -> np.ndarray:
        """The sensor's pose on the robot: ``x, y, z, roll, pitch, yaw``."""
        return np.asarray(self.meta["sensor_mount"], dtype=np.float64)

    def frames(self) -> Any:
        """The frame table (a polars DataFrame), checked on open."""
        return self._frames

    def _table(self, name: str) -> Any:
        where = self.path / name
        with checks.reading(where):
            return _polars().read_parquet(where)

    def states(self) -> dict[str, np.ndarray]:
        """The state log as float64 columns (checked: finite pose, times not decreasing)."""
        where = self.path / "states.parquet"
        df = self._table("states.parquet")
        checks.check_columns(df, where, dict.fromkeys(STATE_COLUMNS, "float"))
        out = {}
        with checks.reading(where):
            for c in df.columns:
                out[c] = df[c].cast(_polars().Float64).to_numpy()
        for c in ("t", "x", "y", "yaw"):
            checks.check_finite(out[c], where, c)
        checks.check_increasing(out["t"], where, "state times", strict=False)
        return out

    def route(self) -> np.ndarray:
        """The reference route, ``(K, 2)`` world frame (checked finite)."""
        where = self.path / "route.parquet"
        df = self._table("route.parquet")
        checks.check_columns(df, where, {"x": "float", "y": "float"})
        route = np.column_stack([df["x"].to_numpy(), df["y"].to_numpy()]).astype(np.float64)
        checks.check_finite(route, where, "route")
        return route

    def scan_times(self) -> np.ndarray:
        """Times of all frames."""
        return self._frames["t"].to_numpy()

    def _points_v1(self, row: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        lo, hi = row["offset"], row["offset"] + row["count"]
        return self._points[lo:hi], self._intensity[lo:hi], self._ring[lo:hi]

    def _points_v2(self, i: int, row: dict[str, Any]) -> tuple[np.ndarray, np.ndarray,
                                                                np.ndarray]:  # fmt: skip
        where = f"{self._bin_path}, frame {i}"
        lo, n = row["chunk_offset"], row["count"]
        if row["layout"] == frame_store.POINTS:
            stored = memoryview(self._bin[lo : lo + row["chunk_bytes"]])
            raw = frame_store.unpack(stored, row, where)
            pts, inten, ring = frame_store.points_arrays(raw, n, row["has_intensity"],
                                                         row["has_ring"])  # fmt: skip
            return (pts, self._no_intensity(n) if inten is None else inten,
                    np.zeros(n, np.uint16) if ring is None else ring)  # fmt: skip
        assert self.lidar is not None  # checked on open
        try:
            pts, ring, inten = self.lidar.codec.decode_chunk(
                self._bin[lo : lo + row["chunk_bytes"]], codec=row["codec"],
                raw_bytes=row["raw_bytes"], crc32=row["crc32"], columns=row["columns"], count=n,
                has_intensity=row["has_intensity"],
            )  # fmt: skip
        except (ValueError, OverflowError) as e:  # OverflowError: a size or CRC out of range
            raise FormatError(f"{where}: {e}") from None
        return pts, self._no_intensity(n) if inten is None else inten, ring

    def _no_intensity(self, n: int) -> np.ndarray:
        """``n`` zero intensities: a read-only view of one buffer kept for the recording (as
        version 1's mapped arrays are read-only), not a fresh ~0.3 MB array per frame."""
        if len(self._zeros) < n:
            self._zeros = np.zeros(n, np.float32)
            self._zeros.flags.writeable = False
        return self._zeros[:n]

    def scan(self, i: int) -> Scan:
        """Frame ``i``. Version 1 points are views of the memory-mapped files; version 2
        points are rebuilt from the range image (or are views of the chunk when raw)."""
        if not -self.num_scans <= i < self.num_scans:
            raise IndexError(f"frame {i} of a recording with {self.num_scans}")
        i %= max(self.num_scans, 1)
        row = self._rows[i]
        if self.version == 1:
            pts, inten, ring = self._points_v1(row)
        else:
            pts, inten, ring = self._points_v2(i, row)
        gt = None if row["gt_x"] is None else np.array([row[k] for k in _GT])
        wheels = None if row["wheel_l"] is None else (row["wheel_l"], row["wheel_r"])
        return Scan(
            t=row["t"], pose=np.array([row["x"], row["y"], row["yaw"]]), points=pts,
            intensity=inten, ring=ring, true_pose=gt, wheel_speeds=wheels, gyro=row["gyro"],
        )  # fmt: skip

    def scans(self) -> Iterator[Scan]:
        """Yields the frames in time order."""
        for i in range(self.num_scans):
            yield self.scan(i)

    def verify(self) -> None:
        """Checks every file against the manifest's checksums (version 2) and reads every
        frame; raises ``FormatError`` on the first problem."""
        if self.version >= 2:
            checks.check_file(self._bin_path, self.meta["files"]["scans.bin"], hash_it=True)
        for _ in self.scans():
            pass
        self.states()
        self.route()


def layout_counts(rec: Recording) -> dict[str, int]:
    """How many frames of a recording are range images and how many plain points."""
    if rec.version == 1:
        return {"image": 0, "points": rec.num_scans}
    layouts = rec.frames()["layout"].to_numpy()
    return {"image": int((layouts == frame_store.IMAGE).sum()),
            "points": int((layouts == frame_store.POINTS).sum())}  # fmt: skip
