"""The paper's experiment (§5.1) as one resumable run: simulate drives, build the dataset, train
OctoPath and the learned baselines, export OctoPath to ONNX, run every method on the held-out
samples (open loop), drive held-out episodes with every method (closed loop), the ablation,
and write the report (:mod:`octopath.evaluate.report`).

Layout of the output folder::

    OUT/config.json            the exact configuration (and library version) of the run
    OUT/recordings/<name>/     one recording per episode: <setting>-<group>-<shape>-<k>
    OUT/dataset/               the samples of every recording (splits fixed by group)
    OUT/models/octopath/       model.pt, learning curve, onnx/ (every exported form)
    OUT/models/regression/     regression.pt;   OUT/models/heatmap/  heatmap.pt
    OUT/closed_loop/<method>/  one closed-loop drive per held-out episode (metrics and path)
    OUT/ablation/<variant>/    one short training run per ablation variant
    OUT/report/                report.md, *.png, results.json

Each stage skips what is already there (recordings, dataset shards, finished trainings), so a
run that was stopped resumes. Seeds: episode seeds derive from the config's seed and the
recording's name; training seeds are the config's seed.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np

from octopath.atomic import write_atomic
from octopath.evaluate.config import (
    ExperimentConfig,
    check_sections,
    config_from_dict,
    dataset_config,
    perturb_kwargs,
)
from octopath.evaluate.drives import Drive, episode_seed, plan_drives
from octopath.evaluate.methods import METHODS
from octopath.evaluate.stages import clear_stages, stale_stages
from octopath.executor import Executor, LocalExecutor
from octopath.progress import progress as progress_bar


def simulate_drives(
    cfg: ExperimentConfig,
    drives: list[Drive],
    out: Path,
    show: bool,
    calibration: str | os.PathLike[str] | None = None,
    executor: Executor | None = None,
) -> dict[str, Any]:
    """Records every drive not yet recorded into ``out/<name>``, one task per drive on
    ``executor`` (default: a local pool of ``cfg.workers``); returns totals."""
    from octopath.sim import RATE_HZ, default_calibration, record_job

    cal = calibration or default_calibration()
    if cal is None:
        raise ValueError("no Pandar40P calibration CSV (see `octopath simulate --help`)")
    todo = [d for d in drives if not (out / d.name / "manifest.json").exists()]
    frames = round(cfg.duration * RATE_HZ)
    jobs = []
    for d in todo:
        params = {
            "duration": cfg.duration,
            "azimuth_step": cfg.azimuth_step,
            "route_shape": d.shape,
            **(perturb_kwargs(cfg) if d.group == "train" else {}),
        }
        jobs.append({"family": d.family, "calibration": str(cal), "params": params,
                     "seed": episode_seed(cfg, d), "out": str(out / d.name)})  # fmt: skip
    bar = progress_bar(len(todo) * frames, "simulate", show, "frame")
    executor = executor or LocalExecutor(cfg.workers)
    summaries = executor.map(record_job, jobs, lambda _i, _s: bar.update(frames))
    bar.close()
    return {"recorded": len(todo), "expert_collisions": sum(s["collisions"] for s in summaries)}


def build(
    cfg: ExperimentConfig,
    drives: list[Drive],
    recordings: Path,
    out: Path,
    show: bool,
    resolution: float | None = None,
    extra: dict[str, str] | None = None,
    executor: Executor | None = None,
) -> dict[str, Any]:
    """The dataset of every drive (plus ``extra`` recordings, name → folder, all test)."""
    from octopath.data.dataset import build_dataset

    paths = [recordings / d.name for d in drives] + [Path(p) for p in (extra or {}).values()]
    assign = {d.name: d.split for d in drives}
    assign.update({Path(p).name: "test" for p in (extra or {}).values()})
    return build_dataset(
        paths,
        out,
        dataset_config(cfg, resolution),
        workers=cfg.workers,
        progress=show,
        assign=assign,
        executor=executor,
    )


def train_config(section: Any, seed: int, epochs: int | None = None) -> Any:
    """A :class:`~octopath.nn.config.TrainConfig` from a config section (a dict gets the
    experiment's ``seed`` unless it sets one), ``epochs`` overriding."""
    from octopath.nn.config import TrainConfig

    cfg = section if isinstance(section, TrainConfig) else TrainConfig(**{"seed": seed, **section})
    return cfg if epochs is None else replace(cfg, epochs=epochs)


def train_models(cfg: ExperimentConfig, dataset: Path, models: Path, show: bool) -> dict[str, Any]:
    """OctoPath (and its ONNX export), the regression and the heat-map CNN; each skipped when
    its final file exists. Returns training summaries and wall times."""
    import torch

    from octopath.nn.export import export
    from octopath.nn.heatmap import train_heatmap
    from octopath.nn.regression import train_regression
    from octopath.nn.train import train

    out: dict[str, Any] = {}
    runs = (
        (
            "octopath",
            "model.pt",
            lambda d: train(dataset, d, cfg.octopath, progress=show),
        ),
        (
            "regression",
            "regression.pt",
            lambda d: train_regression(dataset, d, cfg.regression, progress=show),
        ),
        (
            "heatmap",
            "heatmap.pt",
            lambda d: train_heatmap(dataset, d, cfg.heatmap, progress=show),
        ),
    )
    for name, final, run in runs:
        folder = models / name
        summary_path = folder / "summary.json"
        if (folder / final).is_file() and summary_path.is_file():
            out[name] = json.loads(summary_path.read_text())
            continue
        if show:
            print(f"training {name} ...", flush=True)
        torch.manual_seed(cfg.seed)
        t0 = time.perf_counter()
        summary = run(folder)
        summary = {
            "history": summary.get("history", []),
            "seconds": time.perf_counter() - t0,
            **{k: v for k, v in summary.items() if k != "history"},
        }
        write_atomic(summary_path, json.dumps(summary, indent=2) + "\n")
        out[name] = summary
    onnx = models / "octopath" / "onnx"
    if not (onnx / "bundle.json").is_file():
        export(models / "octopath" / "model.pt", onnx, beam_width=cfg.beam_width)
    return out


def ablation(
    cfg: ExperimentConfig,
    drives: list[Drive],
    root: Path,
    show: bool,
    executor: Executor | None = None,
) -> list[dict]:
    """Short training runs of each variant; RMSE (greedy) on every test sample and wall time.

    Model variants share the run's dataset; each further resolution rebuilds it from the same
    drives (``OUT/dataset-<res>``) and trains the default model."""
    import torch

    from octopath.data.dataset import load_split
    from octopath.nn.config import ModelConfig
    from octopath.nn.train import evaluate, load_model, tensors, train

    a = cfg.ablation
    base = cfg.octopath.model
    defaults = ModelConfig(rows=base.rows, cols=base.cols, tau_in=base.tau_in,
                           tau_out=base.tau_out)  # fmt: skip
    base_res = dataset_config(cfg).resolution
    variants = [(m, base_res) for m in a.models] + [({}, r) for r in a.resolutions]
    rows = []
    for variant, res in variants:
        model = replace(base, **variant)
        # named by what differs from the default model
        changed = {k: v for k, v in asdict(model).items() if v != getattr(defaults, k)}
        name = f"res{res:g}-" + "-".join(f"{k}{v}" for k, v in sorted(changed.items()))
        dataset = root / "dataset" if res == base_res else root / f"dataset-{res:g}"
        if not (dataset / "dataset.json").is_file():
            build(
                cfg, drives, root / "recordings", dataset, show, resolution=res, executor=executor
            )
        folder = root / "ablation" / name
        result = folder / "result.json"
        if result.is_file():
            rows.append(json.loads(result.read_text()))
            continue
        if show:
            print(f"ablation {name} ...", flush=True)
        t0 = time.perf_counter()
        training = replace(cfg.octopath, model=model, epochs=a.epochs)
        summary = train(dataset, folder, training, show)
        seconds = time.perf_counter() - t0
        net, _ = load_model(folder / "model.pt")
        test = load_split(dataset, "test")
        grid = test.config.grid
        centres = torch.from_numpy(grid.centres(np.arange(grid.num_classes)).astype(np.float32))
        simulated = np.isin(test.recording.astype(str), [d.name for d in drives])
        data = tuple(t[torch.from_numpy(simulated)] for t in tensors(test))
        nll, rmse = evaluate(net, data, centres)  # on the simulated test drives, as every variant
        row = {
            "variant": name,
            "resolution": res,
            **changed,
            "epochs": len(summary["history"]),
            "train_seconds": seconds,
            "test_rmse": rmse,
            "test_nll": nll,
            "parameters": sum(p.numel() for p in net.parameters()),
        }
        write_atomic(result, json.dumps(row, indent=2) + "\n")
        rows.append(row)
    return rows


def _subsample(idx: np.ndarray, cap: int) -> np.ndarray:
    if cap <= 0 or len(idx) <= cap:
        return idx
    return idx[np.round(np.linspace(0, len(idx) - 1, cap)).astype(int)]


OPEN_LOOP_TASKS = (
    ("OctoPath",),
    ("OctoPath greedy",),
    ("Hybrid A*", "Neural RRT*"),  # Neural RRT* plans towards hybrid A*'s goals
    ("Regression",),
    ("Follow route", "Constant motion"),
    ("DWA",),
    ("MPPI",),
)
"""The open-loop methods in the groups that run as one task each (:func:`run_methods`)."""


def run_methods(job: dict[str, Any], progress: Any = None) -> dict[str, Any]:
    """Runs the open-loop methods ``job["methods"]`` (a group of :data:`OPEN_LOOP_TASKS`) on
    the samples of ``job`` (``windows``, ``route``, ``motion``), with the models of run folder
    ``job["root"]``; returns their :class:`~octopath.evaluate.methods.MethodOutput` by name.
    ``progress()`` is called after every plan. The same job gives the same outputs in any
    process (timings aside, and the planners' results where their time budgets bind)."""
    import octopath as op
    from octopath.evaluate import methods
    from octopath.nn.heatmap import load_heatmap
    from octopath.nn.regression import load_regression

    names, models = job["methods"], Path(job["root"]) / "models"
    w, r, mo = job["windows"], job["route"], job["motion"]
    grid, tau, dt, seed = job["grid"], job["tau_out"], job["dt"], job["seed"]
    out: dict[str, Any] = {}
    for name in names:
        if name in ("OctoPath", "OctoPath greedy"):
            predictor = op.Predictor(models / "octopath" / "onnx")
            beam = job["beam_width"] if name == "OctoPath" else 1
            out[name] = methods.octopath_net(predictor, w, r, beam, progress)
        elif name == "Hybrid A*":
            out[name] = methods.hybrid_astar(w, r, mo, grid, tau, dt, progress,
                                             **job["hybrid_astar"])  # fmt: skip
        elif name == "Neural RRT*":
            heatmap = load_heatmap(models / "heatmap" / "heatmap.pt")
            goals = out["Hybrid A*"].extra["goals"]
            out[name] = methods.neural_rrt(w, r, mo, goals, grid, tau, dt, heatmap, progress,
                                           seed=seed, **job["rrt"])  # fmt: skip
        elif name == "Regression":
            regression = load_regression(models / "regression" / "regression.pt")
            out[name] = methods.regression(regression, w, r, progress)
        elif name == "Follow route":
            out[name] = methods.follow_route(r, mo, tau, dt)
        elif name == "Constant motion":
            out[name] = methods.constant_motion(mo, tau, dt)
        elif name in ("DWA", "MPPI"):
            out[name] = methods.controller(name.lower(), w, r, mo, grid, tau, dt, progress,
                                           seed=seed)  # fmt: skip
        else:
            raise ValueError(f"unknown open-loop method {name!r}")
    return out


def evaluate_methods(
    cfg: ExperimentConfig,
    drives: list[Drive],
    root: Path,
    show: bool,
    executor: Executor | None = None,
) -> dict[str, Any]:
    """Runs every method on the held-out samples, grouped by setting and group; returns the
    per-sample arrays the report needs (predictions, truth, times, failures, collisions).

    By default the methods run here, one after the other, so their planning times are not
    shared with other work; with an ``executor`` each group of :data:`OPEN_LOOP_TASKS` is one
    task on it."""
    from octopath.data.dataset import load_split
    from octopath.evaluate.collisions import GroundTruth

    test = load_split(root / "dataset", "test")
    grid, dcfg = test.config.grid, test.config
    by_name = {d.name: d for d in drives}
    groups: dict[str, list[int]] = {}
    for i, rec in enumerate(test.recording):
        d = by_name.get(str(rec))
        key = f"{d.setting}/{d.group}" if d else f"recorded/{rec}"
        groups.setdefault(key, []).append(i)
    for name, paths in cfg.recordings.items():
        for p in paths:
            rec = Path(p).name
            idx = [i for i, r in enumerate(test.recording) if str(r) == rec]
            groups.pop(f"recorded/{rec}", None)
            groups.setdefault(f"{name}/recorded", []).extend(idx)
    order = [s.name for s in cfg.settings] + list(cfg.recordings)
    keys = sorted(
        groups,
        key=lambda k: (order.index(k.split("/")[0]) if k.split("/")[0] in order else len(order), k),
    )
    chosen = {k: _subsample(np.asarray(groups[k]), cfg.max_test_samples) for k in keys}
    idx = np.concatenate(list(chosen.values()))
    w, r, mo = test.windows[idx], test.route[idx].astype(np.float64), test.motion[idx]
    tau, dt = dcfg.tau_out, dcfg.dt
    n = len(idx)
    common = {"root": str(root), "windows": w, "route": r, "motion": mo, "grid": grid,
              "tau_out": tau, "dt": dt, "seed": cfg.seed, "beam_width": cfg.beam_width,
              "hybrid_astar": cfg.hybrid_astar.kwargs(), "rrt": cfg.rrt.kwargs()}  # fmt: skip
    jobs = [{**common, "methods": group} for group in OPEN_LOOP_TASKS]
    plans = sum(len(g) for g in OPEN_LOOP_TASKS if g != ("Follow route", "Constant motion"))
    bar = progress_bar(plans * n, "evaluate", show, "plan")
    if executor is None:
        parts = [run_methods(job, bar.update) for job in jobs]
    else:
        done = [n * sum(m not in ("Follow route", "Constant motion") for m in g)
                for g in OPEN_LOOP_TASKS]  # fmt: skip
        parts = executor.map(run_methods, jobs, lambda i, _out: bar.update(done[i]))
    bar.close()
    out: dict[str, Any] = {name: part[name] for part in parts for name in part}
    missing = set(METHODS) - set(out)
    if missing:
        raise RuntimeError(f"open-loop methods without a task: {sorted(missing)}")
    truth = test.future[idx].astype(np.float64)
    # collisions against the ground-truth scenes (the driven future as a sanity row)
    gt = GroundTruth({d.name: root / "recordings" / d.name for d in drives})
    coll = np.zeros((len(METHODS) + 1, n, tau), bool)
    known = np.zeros(n, bool)
    bar = progress_bar(n, "collisions", show, "sample")
    for j, i in enumerate(idx):
        rec = str(test.recording[i])
        if gt.known(rec):
            known[j] = True
            trajs = np.stack([out[m].points[j] for m in METHODS] + [truth[j]])
            coll[:, j] = gt.collisions(rec, float(test.t[i]), dt, trajs)
        bar.update(1)
    bar.close()
    start = 0
    slices = {}
    for k, v in chosen.items():
        slices[k] = (start, start + len(v))
        start += len(v)
    return {
        "outputs": out,
        "truth": truth,
        "collisions": coll,
        "known": known,
        "groups": slices,
        "windows": w[:, -1],
        "route": r,
        "grid": grid,
        "recording": test.recording[idx],
        "t": test.t[idx],
    }


def run(
    cfg: ExperimentConfig,
    out: str | os.PathLike[str],
    show: bool = True,
    calibration: str | os.PathLike[str] | None = None,
    executor: Executor | None = None,
) -> dict[str, Any]:
    """The whole experiment into ``out``; returns the results (also in the report's JSON).
    Simulation and the dataset builds run on ``executor`` (:mod:`octopath.executor`; default:
    a local pool of ``cfg.workers``)."""
    import octopath
    from octopath.evaluate import closed_loop, report

    check_sections(cfg)  # every section, before any work
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    cfg_json = {"octopath_version": octopath.__version__, "config": cfg.to_dict()}
    cfg_path = root / "config.json"
    if cfg_path.is_file():  # a folder is reused: redo only what the config's changes affect
        try:  # compared in the plain form of this version (a file may hold an older one)
            old = config_from_dict(json.loads(cfg_path.read_text())["config"]).to_dict()
        except (ValueError, KeyError) as e:
            raise ValueError(f"{cfg_path}: its config does not load ({e}); use a new folder"
                             ) from None  # fmt: skip
        try:
            stale = stale_stages(old, cfg_json["config"])
        except ValueError as e:
            raise ValueError(f"{root}: {e}") from None
        clear_stages(root, stale)
    write_atomic(cfg_path, json.dumps(cfg_json, indent=2) + "\n")
    drives = plan_drives(cfg)
    stages: dict[str, float] = {}

    def stage(name: str, fn: Any) -> Any:
        if show:
            print(f"== {name}", flush=True)
        t0 = time.perf_counter()
        value = fn()
        stages[name] = time.perf_counter() - t0
        return value

    sim = stage(
        "simulate",
        lambda: simulate_drives(cfg, drives, root / "recordings", show, calibration, executor),
    )
    extra = {Path(p).name: p for paths in cfg.recordings.values() for p in paths}
    manifest = stage(
        "dataset",
        lambda: build(
            cfg,
            drives,
            root / "recordings",
            root / "dataset",
            show,
            extra=extra,
            executor=executor,
        ),
    )
    trained = stage("train", lambda: train_models(cfg, root / "dataset", root / "models", show))
    # the open-loop methods go to a cluster when one is given; a local pool would share the cores
    # their planning times are measured on
    remote = executor if executor is not None and executor.kind == "ray" else None
    ev = stage("evaluate", lambda: evaluate_methods(cfg, drives, root, show, remote))
    closed = None
    if cfg.closed_loop.episodes:
        closed = stage("closed loop", lambda: closed_loop.run(cfg, drives, root, show, calibration))
    abl = stage("ablation", lambda: ablation(cfg, drives, root, show, executor))
    results = stage(
        "report",
        lambda: report.write(
            root / "report", cfg, drives, manifest, sim, trained, ev, abl, stages, closed
        ),
    )
    return results
