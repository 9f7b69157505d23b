"""Recorded simulator drives: the expert drives an :class:`octopath.Simulator` episode and
everything is written as an :mod:`octopath.data.recording` (record mode, as GridSim's).

Each recording's ``pose`` columns are the odometry EKF's estimate, ``gt_*`` the simulator's
ground truth; scan points are in the LiDAR's REP-103 sensor frame and ``sensor_mount`` is the
simulator's mount, so :func:`octopath.data.dataset.sensor_to_world` places them in the world.
The manifest holds the episode seed and every simulator parameter; scans are stored as
lossless range images of the simulator's grid (its ranges come in the Pandar40P's 4 mm unit).

Episode ``k`` of a run with seed ``S`` uses the seed ``numpy.random.SeedSequence([S, k])``
draws (:func:`episode_seed`) and is written to ``OUT/<family>-<S>-<k>``.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from octopath._core import Simulator
from octopath.atomic import write_atomic
from octopath.executor import Executor

RATE_HZ = 10.0


def default_calibration() -> Path | None:
    """The Pandar40P calibration next to the repository (``../shared/data/lidar/pandar40p/
    Pandar40P.csv``, relative to the repository root), or None where it does not exist. The
    vendor file is not shipped in the package."""
    root = Path(__file__).resolve().parents[2]
    path = (root / ".." / "shared" / "data" / "lidar" / "pandar40p" / "Pandar40P.csv").resolve()
    return path if path.is_file() else None


def episode_seed(seed: int, k: int) -> int:
    """The seed of episode ``k`` of a run seeded with ``seed`` (both ``>= 0``)."""
    return int(np.random.SeedSequence([seed, k]).generate_state(1, np.uint64)[0])


def _world_points(frame: dict[str, Any], mount: tuple[float, ...]) -> np.ndarray:
    """A frame's points in the world frame (from its true pose)."""
    from octopath.data.dataset import sensor_to_world

    return sensor_to_world(frame["points"], frame["pose_true"], np.asarray(mount))[0]


def record_episode(
    sim: Simulator,
    seed: int,
    out_dir: str | os.PathLike[str],
    *,
    picture: str | os.PathLike[str] | None = None,
    route_id: str | None = None,
    on_frame: Any = None,
) -> dict[str, Any]:
    """Runs episode ``seed`` with the expert driving and writes it to ``out_dir`` (which must
    not hold a recording). With ``picture`` a top view is written there too. ``on_frame()`` is
    called after every frame (progress bars). Returns a summary: ``path``, ``seed``,
    ``frames``, ``points``, ``sim_seconds``, ``wall_seconds``, and the episode's stats."""
    from octopath.data.recording import LidarModel, RecordingWriter, Scan

    if not sim.has_lidar:
        raise ValueError("recording needs a simulator with a LiDAR (give a calibration)")
    mount = sim.mount
    assert mount is not None
    t0 = time.perf_counter()
    ep = sim.episode(seed)
    scene = ep.scene()
    family = sim.family
    params = sim.params
    lidar = LidarModel.from_calibration(params["calibration"], params["azimuth_step"])
    writer = RecordingWriter(
        out_dir, source="octopath-sim", sensor_mount=mount, seed=int(seed), scenario=family,
        route_id=route_id or f"{family}/{scene['route_shape']}/{seed}", params=params,
        lidar=lidar,
    )  # fmt: skip
    show_at = round(sim.duration * RATE_HZ) // 2
    shown: dict[str, Any] | None = None
    frames = points = 0
    try:
        while (f := ep.next_frame()) is not None:
            est = f["estimate"]
            writer.add_scan(Scan(
                t=f["t"], pose=est[:3], points=f["points"], ring=f["ring"].astype(np.uint16),
                true_pose=f["pose_true"], wheel_speeds=(float(f["wheels"][0]),
                                                        float(f["wheels"][1])),
                gyro=f["gyro"], column=f["column"], units=f["units"],
            ))  # fmt: skip
            frames += 1
            points += len(f["points"])
            if picture is not None and (shown is None or f["index"] <= show_at):
                shown = f
            if on_frame is not None:
                on_frame()
        states = ep.log()
        writer.finish(states, scene["route"])
    except BaseException:
        writer.abort()  # nothing is left behind
        raise
    stats = ep.stats()
    if picture is not None:
        top_view(picture, scene, states, ep.actor_tracks(states["t"][::10].tolist()),
                 None if shown is None else _world_points(shown, mount))  # fmt: skip
    return {
        "path": str(out_dir), "seed": int(seed), "frames": frames, "points": points,
        "sim_seconds": float(ep.time), "wall_seconds": time.perf_counter() - t0, **stats,
    }  # fmt: skip


def top_view(
    path: str | os.PathLike[str],
    scene: dict[str, Any],
    states: dict[str, np.ndarray],
    tracks: np.ndarray,
    scan_world: np.ndarray | None,
) -> None:
    """A top-view PNG (route, obstacles, actors' tracks, driven path, one scan), written
    atomically (a temporary file renamed into place)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x0, y0, x1, y1 = scene["bounds"]
    aspect = (y1 - y0) / max(x1 - x0, 1e-9)
    fig, ax = plt.subplots(figsize=(10, float(np.clip(10 * aspect, 3, 10)) + 1), dpi=100)
    draw_scene(ax, scene)
    for track in tracks:
        ax.plot(track[:, 0], track[:, 1], color="tab:orange", lw=0.8, alpha=0.8)
    if scan_world is not None and len(scan_world):
        top = 2.5 if scene["ceiling"] is None else min(2.5, scene["ceiling"] - 0.1)
        keep = (scan_world[:, 2] > 0.1) & (scan_world[:, 2] < top)
        ax.scatter(scan_world[keep, 0], scan_world[keep, 1], s=0.2, color="tab:cyan",
                   label=f"one scan (0.1 to {top:.1f} m high)")  # fmt: skip
    route = scene["route"]
    ax.plot(route[:, 0], route[:, 1], "--", color="tab:blue", lw=1, label="route")
    ax.plot(states["gt_x"], states["gt_y"], color="tab:green", lw=1.5, label="driven (true)")
    ax.plot(states["x"], states["y"], color="tab:purple", lw=0.8, alpha=0.7, label="EKF")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{scene['family']} / {scene['route_shape']}, seed {scene['seed']}")
    ax.legend(loc="upper right", fontsize=7)
    write_atomic(path, lambda tmp: fig.savefig(tmp, format="png"))
    plt.close(fig)


def draw_scene(ax: Any, scene: dict[str, Any]) -> None:
    """The static scene on matplotlib axes: walls, boxes and cylinders (red where they stand
    on the route), to the scene's bounds, equal aspect."""
    from matplotlib.patches import Circle, Polygon

    obs = scene["obstacles"]
    for a, b in zip(obs["walls"]["a"], obs["walls"]["b"]):
        ax.plot([a[0], b[0]], [a[1], b[1]], color="0.3", lw=1.5)
    bx = obs["boxes"]
    for c, h, yaw, on in zip(bx["center"], bx["half_extents"], bx["yaw"], bx["on_route"]):
        r = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
        corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * h @ r.T + c
        ax.add_patch(Polygon(corners, closed=True, color="tab:red" if on else "0.5", alpha=0.7))
    cy = obs["cylinders"]
    for c, rad, on in zip(cy["center"], cy["radius"], cy["on_route"]):
        ax.add_patch(Circle(tuple(c), rad, color="tab:red" if on else "0.5", alpha=0.7))
    x0, y0, x1, y1 = scene["bounds"]
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")


def simulate(
    family: str,
    episodes: int,
    seed: int,
    out: str | os.PathLike[str],
    *,
    calibration: str | os.PathLike[str] | None = None,
    duration: float = 30.0,
    azimuth_step: float = 0.2,
    pictures: bool = False,
    show_progress: bool = True,
    executor: Executor | None = None,
    **params: Any,
) -> list[dict[str, Any]]:
    """Records ``episodes`` expert drives of ``family`` into ``OUT/<family>-<seed>-<k>`` (and
    ``.png`` top views with ``pictures``). ``params`` are further :class:`Simulator` keywords.
    Everything is validated before anything is written; ``calibration`` defaults to
    :func:`default_calibration`. Returns one summary per episode (also written as
    ``OUT/<family>-<seed>-<k>.json``).

    A run that was stopped resumes: episodes an earlier run of the same settings finished are
    skipped, an interrupted one is recorded again from its start. With an ``executor``
    (:mod:`octopath.executor`) each episode is a task; by default they run here in turn."""
    from octopath.progress import progress

    if not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"`episodes` must be a whole number >= 1, got {episodes!r}")
    if not isinstance(seed, int) or seed < 0:
        raise ValueError(f"`seed` must be a whole number >= 0, got {seed!r}")
    if calibration is None:
        calibration = default_calibration()
        if calibration is None:
            raise ValueError(
                "no Pandar40P calibration: pass calibration= (--calibration CSV); the default "
                "../shared/data/lidar/pandar40p/Pandar40P.csv next to the repository is absent"
            )
    sim = Simulator(family, calibration, duration=duration, azimuth_step=azimuth_step, **params)
    out = Path(out)
    dirs = [out / f"{sim.family}-{seed}-{k}" for k in range(episodes)]
    done = {k: _finished(d, sim, episode_seed(seed, k)) for k, d in enumerate(dirs)}
    out.mkdir(parents=True, exist_ok=True)
    frames = round(duration * RATE_HZ)
    bar = progress(episodes * frames, f"simulate {sim.family}", enabled=show_progress,
                   unit="frame")  # fmt: skip
    sim_params = {"duration": duration, "azimuth_step": azimuth_step, **params}
    jobs = {}
    for k, d in enumerate(dirs):
        pic = out / f"{d.name}.png" if pictures else None
        if done[k] is not None:  # finished by an earlier run of the same settings
            bar.update(frames)
            if pic is not None and not pic.is_file():
                replay_top_view(d, pic, calibration)
        else:
            jobs[k] = {"family": sim.family, "calibration": str(calibration), "params": sim_params,
                       "seed": episode_seed(seed, k), "out": str(d),
                       "picture": None if pic is None else str(pic),
                       "summary": str(out / f"{d.name}.json")}  # fmt: skip
    try:
        if executor is None:  # in this process, with a bar that moves every frame
            new = [record_job(job, on_frame=bar.update) for job in jobs.values()]
        else:
            new = executor.map(record_job, list(jobs.values()), lambda _i, _s: bar.update(frames))
    finally:
        bar.close()
    done.update(zip(jobs, new))
    return [done[k] for k in range(episodes)]


_SIMULATORS: dict[str, Simulator] = {}
"""This process's simulators by their settings (a worker records many episodes)."""


def record_job(job: dict[str, Any], on_frame: Any = None) -> dict[str, Any]:
    """Records one episode, as a task of :mod:`octopath.executor`. ``job`` holds ``family``,
    ``calibration``, ``params`` (:class:`Simulator` keywords), ``seed`` and ``out``, and
    optionally ``picture`` (a top-view PNG) and ``summary`` (a JSON file the summary is written
    to). An interrupted earlier try (its folder, or the unfinished one a killed process left) is
    removed and recorded again from its start. Returns the summary, as a resumed run reads it
    back."""
    key = json.dumps([job["family"], str(job["calibration"]), job["params"]], sort_keys=True)
    if key not in _SIMULATORS:
        if len(_SIMULATORS) >= 16:
            _SIMULATORS.clear()
        _SIMULATORS[key] = Simulator(job["family"], job["calibration"], **job["params"])
    out = Path(job["out"])
    if out.exists():
        shutil.rmtree(out)
    for stale in out.parent.glob(f".{out.name}.*.partial"):  # a killed try's unfinished writes
        shutil.rmtree(stale, ignore_errors=True)
    summary = record_episode(_SIMULATORS[key], job["seed"], out, picture=job.get("picture"),
                             route_id=out.name, on_frame=on_frame)  # fmt: skip
    summary = json.loads(json.dumps(summary))
    if job.get("summary"):
        _write_json(Path(job["summary"]), summary)
    return summary


def _finished(folder: Path, sim: Simulator, seed: int) -> dict[str, Any] | None:
    """The summary of an episode an earlier run finished in ``folder`` (its recording and
    ``<folder>.json`` both written), or None. A finished episode of other settings is refused."""
    summary = folder.with_name(f"{folder.name}.json")
    manifest = folder / "manifest.json"
    if not (manifest.is_file() and summary.is_file()):
        return None
    try:
        meta = json.loads(manifest.read_text())
        result = json.loads(summary.read_text())
    except ValueError:
        return None  # torn files of an interrupted run: record it again
    same = meta.get("seed") == seed and meta.get("params") == json.loads(json.dumps(sim.params))
    if not same:
        raise FileExistsError(f"{folder} holds a recording of other settings; use another folder")
    return result


def _write_json(path: Path, value: Any) -> None:
    """Writes JSON atomically (a temporary file renamed into place)."""
    write_atomic(path, json.dumps(value, indent=2) + "\n")


_REBUILD = ("route_shape", "duration", "obstacle_density", "on_route_fraction", "actor_count",
            "actor_speed_scale", "size", "azimuth_step", "range_noise", "dropout", "min_range",
            "max_range", "mount_height", "perturb_rate", "perturb_duration",
            "perturb_yaw_rate")  # fmt: skip


def simulator_of(recording: Any, calibration: str | os.PathLike[str] | None = None) -> Simulator:
    """The simulator that wrote a recording, rebuilt from its manifest (every parameter is
    there); ``calibration`` overrides the recorded calibration path."""
    from octopath.errors import FormatError

    meta = recording.meta
    if meta.get("source") != "octopath-sim":
        raise FormatError(
            f"{recording.path}: not a simulated recording (source {meta.get('source')})"
        )
    params = meta["params"]
    cal = calibration or params.get("calibration")
    kw = {k: params[k] for k in _REBUILD if k in params}
    if "perturb_duration" in kw:  # JSON keeps the pair as a list
        kw["perturb_duration"] = tuple(kw["perturb_duration"])
    return Simulator(params["family"], cal, **kw)


def replay(
    path: str | os.PathLike[str], calibration: str | os.PathLike[str] | None = None
) -> Iterator[tuple[Any, dict[str, Any]]]:
    """Replay mode: re-derives every scan of a simulated recording from the scene (rebuilt
    from the manifest's seed and parameters) at the recorded true pose and time. Yields
    ``(recorded scan, re-derived scan)``; with the same build both are bit-identical."""
    from octopath.data.recording import Recording

    rec = Recording(path)
    ep = simulator_of(rec, calibration).episode(int(rec.meta["seed"]))
    for i, scan in enumerate(rec.scans()):
        yield scan, ep.scan_at(scan.true_pose, scan.t, i)


def replay_top_view(path: str | os.PathLike[str], picture: str | os.PathLike[str],
                    calibration: str | os.PathLike[str] | None = None) -> None:  # fmt: skip
    """Redraws a simulated recording's top view (route, obstacles, actors' tracks, driven path
    and the middle scan) from the recording alone."""
    from octopath.data.dataset import sensor_to_world
    from octopath.data.recording import Recording

    rec = Recording(path)
    sim = simulator_of(rec, calibration)
    seed = int(rec.meta["seed"])
    ep = sim.episode(seed)
    states = rec.states()
    middle = rec.scan(rec.num_scans // 2) if rec.num_scans else None
    scan = None
    if middle is not None:
        scan = sensor_to_world(middle.points, middle.true_pose, rec.sensor_mount)[0]
    top_view(picture, sim.scene(seed), states, ep.actor_tracks(states["t"][::10].tolist()), scan)
