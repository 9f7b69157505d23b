"""``octopath drive``: one closed-loop drive of a simulated episode with the models of an
``octopath evaluate`` run folder (the same planner and controller settings the evaluation's
closed-loop stage uses, :func:`octopath.evaluate.closed_loop.run_planner`)."""

from __future__ import annotations

from typing import Any

from octopath.closed_loop import DriveResult, drive, drive_metrics, expert_drive
from octopath.evaluate.closed_loop import run_planner

__all__ = ["drive_from_run"]


def drive_from_run(
    run: str | Any,
    family: str,
    seed: int,
    method: str,
    *,
    out: str | Any = None,
    picture: str | Any = None,
    shape: str | None = None,
    duration: float | None = None,
    mask_occupied: bool = False,
    calibration: str | Any = None,
    show: bool = True,
    mcap: str | Any = None,
) -> DriveResult:
    """``octopath drive``: one closed-loop drive of episode ``seed`` of ``family`` with
    ``method``, using the models of an ``octopath evaluate`` run folder ``run`` and its
    simulator settings (``duration``, LiDAR azimuth step). With ``out`` the drive is written
    as an ordinary recording (``octopath replay`` re-derives its scans); ``picture`` is its
    top-view PNG; ``mcap`` an MCAP log of it for Foxglove (:mod:`octopath.mcap_log`). Returns
    the drive with its metrics (and the expert's progress on the seed)."""
    import json
    from pathlib import Path

    import octopath as op
    from octopath.control import TrackingController
    from octopath.data.recording import LidarModel, RecordingWriter
    from octopath.evaluate.config import config_from_dict, dataset_config
    from octopath.planners import METHODS
    from octopath.progress import progress
    from octopath.sim import RATE_HZ, default_calibration, top_view

    run = Path(run)
    try:
        cfg = config_from_dict(json.loads((run / "config.json").read_text())["config"])
    except (OSError, ValueError, KeyError) as e:
        raise ValueError(f"{run}: not an `octopath evaluate` run folder ({e})") from None
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    if not isinstance(seed, int) or seed < 0:
        raise ValueError(f"`seed` must be a whole number >= 0, got {seed!r}")
    cal = calibration or default_calibration()
    if cal is None:
        raise ValueError("no Pandar40P calibration CSV (pass --calibration)")
    duration = duration or cfg.closed_loop.duration or cfg.duration
    sim = op.Simulator(family, cal, duration=duration, azimuth_step=cfg.azimuth_step,
                       route_shape=shape)  # fmt: skip
    planner = run_planner(method, cfg, run, dataset_config(cfg), mask_occupied)
    writer = None
    if out is not None:
        params = sim.params
        writer = RecordingWriter(
            out, source="octopath-sim", sensor_mount=sim.mount, seed=int(seed),
            scenario=sim.family, route_id=f"{sim.family}/drive/{method}/{seed}",
            params=params,
            lidar=LidarModel.from_calibration(params["calibration"], params["azimuth_step"]),
        )  # fmt: skip
    log = None
    if mcap is not None:
        from octopath.mcap_log import McapLog

        log = McapLog(mcap, mount=sim.mount, metadata={
            "command": "octopath drive", "run": str(run), "family": family, "seed": str(seed),
            "method": method})  # fmt: skip
    bar = progress(round(duration * RATE_HZ), f"drive {method}", show, "frame")
    try:
        result = drive(sim, seed, planner, TrackingController(**cfg.closed_loop.controller),
                       control_rate=cfg.closed_loop.control_rate,
                       on_frame=lambda _f: bar.update(1), writer=writer, log=log)  # fmt: skip
    except BaseException:
        if writer is not None:
            writer.abort()  # no half-written recording is left behind
        if log is not None:
            log.abort()
        raise
    finally:
        bar.close()
    if log is not None:
        log.close()
    expert = expert_drive(op.Simulator(family, None, duration=duration, route_shape=shape), seed)
    result.metrics = drive_metrics(result, expert.metrics["progress"])
    if picture is not None:
        top_view(picture, result.scene, result.states, result.tracks, None)
    return result
