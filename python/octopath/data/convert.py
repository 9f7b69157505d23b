"""``octopath convert REC OUT``: rewrites a recording (any version this build reads) in the
current format, with range images wherever a scan is exactly one of its sensor."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from octopath.data.recording import LidarModel, Recording, RecordingWriter, layout_counts


def _lidar_of(rec: Recording, calibration: str | os.PathLike[str] | None) -> LidarModel | None:
    """The sensor geometry to encode with: the recording's own, the simulator's grid for a
    simulated recording, else the firings of ``calibration`` (a Pandar40P CSV) if given."""
    if rec.lidar is not None:
        return rec.lidar
    params = rec.meta["params"]
    if rec.meta["source"] == "octopath-sim" and "azimuth_step" in params:
        cal = calibration or params.get("calibration")
        if cal is not None and Path(cal).is_file():
            return LidarModel.from_calibration(cal, float(params["azimuth_step"]))
    if calibration is not None:
        return LidarModel.from_calibration(calibration)
    return None


def folder_bytes(path: str | os.PathLike[str]) -> int:
    """Total size of the files in a folder."""
    return sum(p.stat().st_size for p in Path(path).rglob("*") if p.is_file())


def convert(src: str | os.PathLike[str], out: str | os.PathLike[str], *,
            calibration: str | os.PathLike[str] | None = None) -> dict[str, Any]:  # fmt: skip
    """Reads ``src`` (checked) and writes it to ``out`` in the current format. Scans that are
    exact range images of the sensor become images; the rest stay points. Simulated
    recordings written before the simulator's 4 mm range unit have ranges that are not whole
    units, so their scans stay points (compressed). Returns ``frames``, ``image``, ``points``
    (frames per layout), ``bytes_in`` and ``bytes_out``."""
    rec = Recording(src)
    meta = rec.meta
    writer = RecordingWriter(
        out, source=meta["source"], sensor_mount=tuple(meta["sensor_mount"]),
        sensor=meta["sensor"], seed=meta.get("seed"), scenario=meta["scenario"],
        route_id=meta["route_id"], params=meta["params"], lidar=_lidar_of(rec, calibration),
    )  # fmt: skip
    try:
        for scan in rec.scans():
            writer.add_scan(scan)
        writer.finish(rec.states(), rec.route())
    except BaseException:
        writer.abort()
        raise
    done = Recording(out)
    return {"frames": done.num_scans, **layout_counts(done), "bytes_in": folder_bytes(src),
            "bytes_out": folder_bytes(out)}  # fmt: skip
