"""The Neural RRT* baseline (after Wang et al., 2020): a learned sampling heat map for RRT*.

Wang et al. train a CNN on A* paths (map in, optimal path as ground truth) and use its per-cell
probability of lying on the optimal path to bias RRT*'s sampling. Here, over OctoPath's local
grid (:class:`~octopath.grid.GridSpec`, window layout: row 0 front, column 0 left):

* **Labels** (:func:`heatmap_labels`): an 8-connected A* path
  (:func:`octopath.grid_astar`) over the latest window from the robot's cell to the goal cell,
  keeping the paper's clearance of 4 cells (falling back to less where a gap is narrower),
  rasterised as 1 on the path's cells and 0 elsewhere. Unknown cells count as free.
* **Network** (:class:`HeatmapNet`): a small fully-convolutional encoder-decoder with skip
  connections (about 57 k parameters) over five channels — the latest window, its occupied
  and free masks, the reference route drawn into the grid and the robot's cell — giving one
  logit per cell. Trained with BCE on the logits (``pos_weight`` for the rare path cells), Adam
  3e-4 and early stopping on validation loss (:func:`train_heatmap`).
* **Planner** (:class:`NeuralRRTStar`): the planning core's RRT* (:class:`octopath.RRTStar`)
  drawing half of its samples from the predicted heat map and half uniformly, step size 2
  cells, with the robot's real footprint; ``model=None`` gives plain RRT* (uniform sampling)
  for comparison.

**The paper's clearance of 4.** Wang et al. plan for a point robot, so their clearance is the
robot's size. Here it is the *label* clearance: the A* paths keep 4 cells (1 m at 0.25 m cells,
a little more than the Scout 2.0's circumscribed radius of 0.58 m) from obstacles. The RRT*
itself checks the Scout 2.0's footprint (0.93 × 0.70 m) with the project's 0.05 m safety margin
and, by default, no extra clearance (``clearance=0.0`` m), i.e. the same collision standard as
the hybrid A* baseline, so the comparison is about sampling, not about safety margins.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

import octopath
from octopath.errors import GoalOccupied, GoalOutsideMap, StartOccupied, StartOutsideMap
from octopath.grid import GridSpec
from octopath.nn.train import BestWeights, TrainConfig, _save_atomic, prepare
from octopath.progress import progress as progress_bar

FORMAT = "octopath-heatmap"
VERSION = 1
LABEL_CLEARANCE = 4
"""The paper's robot clearance (cells) kept by the A* label paths."""
IN_CHANNELS = 5

# ------------------------------------------------------------------------------------------------
# Rasterising and labels
# ------------------------------------------------------------------------------------------------


def _cell(grid: GridSpec, xy: np.ndarray) -> tuple[int, int, bool]:
    """Window ``(row, col)`` of an ego point and whether it lies inside the grid."""
    cls, clamped = grid.classes(np.asarray(xy, dtype=np.float64))
    r, c = divmod(int(cls), grid.cols)
    return r, c, not bool(clamped)


def _densify(route: np.ndarray, step: float) -> np.ndarray:
    """The polyline ``(K, 2)`` sampled every ``step`` metres (its vertices kept)."""
    route = np.asarray(route, dtype=np.float64)
    if len(route) < 2:
        return route.reshape(-1, 2)
    out = [route[:1]]
    for a, b in zip(route[:-1], route[1:]):
        n = max(1, math.ceil(float(np.hypot(*(b - a))) / step))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.concatenate(out)


def rasterise_route(route: np.ndarray, grid: GridSpec) -> np.ndarray:
    """The reference route ``(K, 2)`` (ego frame) drawn into a ``(rows, cols)`` float32 window:
    1 on every cell the polyline passes through (sampled every half cell), 0 elsewhere."""
    out = np.zeros((grid.rows, grid.cols), np.float32)
    pts = _densify(route, 0.5 * grid.cell)
    if len(pts) == 0:
        return out
    cls, clamped = grid.classes(pts)
    cls = cls[~clamped]
    out.reshape(-1)[cls] = 1.0
    return out


def _goal_point(route: np.ndarray, grid: GridSpec) -> np.ndarray | None:
    """The route's last point pulled back along the route until it lies inside the grid."""
    pts = _densify(route, 0.5 * grid.cell)
    _, clamped = grid.classes(pts)
    inside = np.flatnonzero(~clamped)
    return pts[inside[-1]] if len(inside) else None


def _nearest(mask: np.ndarray, rc: tuple[int, int], radius: float) -> tuple[int, int] | None:
    """The cell of ``mask`` nearest to ``rc`` within ``radius`` cells (None if there is none)."""
    rows, cols = np.nonzero(mask)
    if len(rows) == 0:
        return None
    d2 = (rows - rc[0]) ** 2 + (cols - rc[1]) ** 2
    k = int(np.argmin(d2))
    return (int(rows[k]), int(cols[k])) if d2[k] <= radius * radius else None


def _clearance_field(occupied: np.ndarray) -> np.ndarray:
    """Distance (cells) from each cell centre to the nearest occupied cell centre (the
    planning core's exact distance transform, via a unit-cell :class:`CollisionChecker`)."""
    checker = octopath.CollisionChecker(
        occupied,
        (0.0, 0.0),
        1.0,
        (0.5, 0.5),
        safety_margin=0.0,
        unknown_is_occupied=False,
        outside_is_occupied=False,
    )
    return np.asarray(checker.distance_field, np.float64).reshape(occupied.shape)


def label_path(
    window: np.ndarray, goal_xy: np.ndarray | None, grid: GridSpec, clearance: int = LABEL_CLEARANCE
) -> tuple[np.ndarray, int] | None:
    """The A* label path of one window: ``((M, 2) window cells (row, col), clearance used)``
    from the robot's cell to the goal cell, or None when there is no path.

    ``goal_xy`` (ego, inside the grid) is moved to the nearest cell that keeps the clearance
    (within ``clearance + 2`` cells; failing that, with a smaller clearance, down to any free
    cell), so that an unlucky goal beside a wall does not cost the whole path its clearance.
    The robot's cell, if occupied (map noise), is moved to the nearest free cell. Unknown
    cells count as free."""
    occupied = np.asarray(window) > 0
    if goal_xy is None or occupied.all():
        return None
    dist = _clearance_field(occupied)
    r0, c0, _ = _cell(grid, np.zeros(2))
    start = (r0, c0) if not occupied[r0, c0] else _nearest(~occupied, (r0, c0), math.inf)
    gr, gc, _ = _cell(grid, goal_xy)
    goal = None
    for c in range(clearance, -1, -1):
        radius = clearance + 2 if c > 0 else math.inf
        goal = _nearest(dist >= max(c, 0.5), (gr, gc), radius)
        if goal is not None:
            break
    if start is None or goal is None:
        return None
    return octopath.grid_astar(occupied, start, goal, clearance=clearance)


def heatmap_labels(
    samples_windows: np.ndarray,
    routes: np.ndarray,
    grid: GridSpec,
    goals: np.ndarray | None = None,
    clearance: int = LABEL_CLEARANCE,
) -> np.ndarray:
    """Neural RRT*'s ground truth: ``(N, rows, cols)`` float32, 1 on the cells of the A* path
    over the latest window from the robot's cell to the goal, 0 elsewhere (window layout).

    ``samples_windows`` is ``(N, τi, rows, cols)`` (the latest, ``[:, -1]``, is used) or
    ``(N, rows, cols)``; ``routes`` ``(N, K, 2)`` ego reference routes. The goal is
    ``goals[i]`` (ego ``(x, y)``) when given; otherwise the route's last point (``route[:, -1]``,
    τo points ahead), pulled back along the route into the grid. The evaluation's planners aim
    at the point ``‖v‖·τo·dt`` ahead instead; the labels use the route's end so that they need no
    speed. The goal is then moved to the nearest traversable cell (see :func:`label_path`).
    The path keeps ``clearance`` cells from occupied cells where it can (fewer through narrower
    gaps); unknown cells count as free. A sample without any path gets an all-zero label."""
    w = np.asarray(samples_windows)
    if w.ndim == 4:
        w = w[:, -1]
    if w.ndim != 3 or w.shape[1:] != (grid.rows, grid.cols):
        raise ValueError(
            f"windows must be (N, [τi,] {grid.rows}, {grid.cols}), got {np.shape(samples_windows)}"
        )
    routes = np.asarray(routes, dtype=np.float64)
    if routes.ndim != 3 or routes.shape[0] != len(w) or routes.shape[2] != 2:
        raise ValueError(f"routes must be (N, K, 2) with N = {len(w)}, got {routes.shape}")
    if goals is not None:
        goals = np.asarray(goals, dtype=np.float64)
        if goals.shape[:1] != (len(w),) or goals.shape[-1] < 2:
            raise ValueError(f"goals must be (N, 2) or (N, 3) with N = {len(w)}, got {goals.shape}")
    out = np.zeros(w.shape, np.float32)
    for i in range(len(w)):
        if goals is None:
            goal = _goal_point(routes[i], grid)
        else:
            goal = goals[i, :2] if _cell(grid, goals[i, :2])[2] else None
        found = label_path(w[i], goal, grid, clearance)
        if found is not None:
            cells, _ = found
            out[i, cells[:, 0], cells[:, 1]] = 1.0
    return out


def heatmap_inputs(windows: np.ndarray, routes: np.ndarray, grid: GridSpec) -> np.ndarray:
    """The network's ``(N, 5, rows, cols)`` float32 input: latest window, occupied mask, free
    mask, rasterised reference route and the robot's cell (one-hot)."""
    w = np.asarray(windows, np.float32)
    if w.ndim == 4:
        w = w[:, -1]
    if w.ndim != 3 or w.shape[1:] != (grid.rows, grid.cols):
        raise ValueError(
            f"windows must be (N, [τi,] {grid.rows}, {grid.cols}), got {np.shape(windows)}"
        )
    routes = np.asarray(routes, np.float64)
    if routes.ndim != 3 or routes.shape[0] != len(w):
        raise ValueError(f"routes must be (N, K, 2) with N = {len(w)}, got {routes.shape}")
    x = np.zeros((len(w), IN_CHANNELS, grid.rows, grid.cols), np.float32)
    x[:, 0] = np.clip(w, -1.0, 1.0)
    x[:, 1] = w > 0
    x[:, 2] = w < 0
    for i in range(len(w)):
        x[i, 3] = rasterise_route(routes[i], grid)
    r0, c0, _ = _cell(grid, np.zeros(2))
    x[:, 4, r0, c0] = 1.0
    return x


# ------------------------------------------------------------------------------------------------
# Network
# ------------------------------------------------------------------------------------------------


def _block(cin: int, cout: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, padding=1),
        nn.BatchNorm2d(cout),
        nn.ReLU(),
        nn.Conv2d(cout, cout, 3, padding=1),
        nn.BatchNorm2d(cout),
        nn.ReLU(),
    )


class HeatmapNet(nn.Module):
    """Fully-convolutional encoder-decoder (3 down, 3 up, skip connections) giving one logit
    per cell: ``(N, 5, rows, cols)`` inputs (:func:`heatmap_inputs`) to ``(N, rows, cols)``
    logits of lying on the optimal path. ``width`` channels at full resolution, ``2·width``
    below (12 by default: 57 k parameters, 0.23 MB, about 30 s per epoch of 2000 64 × 64
    samples on two CPU cores; 16 doubles the parameters and triples the time). Any grid size
    works."""

    def __init__(self, width: int = 12, in_channels: int = IN_CHANNELS) -> None:
        super().__init__()
        if width < 1 or in_channels < 1:
            raise ValueError(f"width and in_channels must be >= 1, got {width}, {in_channels}")
        self.width, self.in_channels = width, in_channels
        self.meta: dict[str, Any] = {}
        """The checkpoint's metadata after :func:`load_heatmap` (empty otherwise)."""
        w1, w2 = width, 2 * width
        self.enc = nn.ModuleList([_block(in_channels, w1), _block(w1, w2), _block(w2, w2)])
        self.mid = _block(w2, w2)
        self.dec = nn.ModuleList([_block(w2 + w2, w2), _block(w2 + w2, w1), _block(w1 + w1, w1)])
        self.head = nn.Conv2d(w1, 1, 1)

    def config(self) -> dict[str, int]:
        """The constructor's arguments, for checkpoints."""
        return {"width": self.width, "in_channels": self.in_channels}

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Logits ``(N, rows, cols)`` for inputs ``(N, C, rows, cols)``."""
        skips = []
        for enc in self.enc:
            x = enc(x)
            skips.append(x)
            x = nn.functional.max_pool2d(x, 2, ceil_mode=True)
        x = self.mid(x)
        for dec, skip in zip(self.dec, reversed(skips)):
            x = nn.functional.interpolate(x, size=skip.shape[-2:], mode="nearest")
            x = dec(torch.cat([x, skip], dim=1))
        return self.head(x)[:, 0]


# ------------------------------------------------------------------------------------------------
# Training
# ------------------------------------------------------------------------------------------------


def _loss(
    model: HeatmapNet, x: torch.Tensor, y: torch.Tensor, pos_weight: torch.Tensor, batch: int = 256
) -> float:
    """Mean BCE-with-logits over all cells of a split (eval mode, no gradients)."""
    model.eval()
    total = 0.0
    with torch.no_grad():
        for i in range(0, len(x), batch):
            total += float(
                nn.functional.binary_cross_entropy_with_logits(
                    model(x[i : i + batch]),
                    y[i : i + batch],
                    pos_weight=pos_weight,
                    reduction="sum",
                )
            )
    return total / max(y.numel(), 1)


def train_heatmap(
    dataset: str | os.PathLike[str],
    out: str | os.PathLike[str],
    cfg: TrainConfig | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Trains Neural RRT*'s heat-map network on a dataset's A* labels.

    BCE with logits, ``pos_weight`` = negative / positive label cells of the training split
    (at most 100), Adam (``cfg.lr``, 3e-4 by default), early stopping on the validation loss
    (``cfg.patience``). ``cfg.model`` may set ``width`` and ``clearance`` (label clearance,
    cells). Writes ``out/heatmap.pt`` atomically (best weights + metadata) and returns
    ``{"history", "best_val_loss", "untrained_val_loss", "pos_weight", "seconds_per_epoch"}``."""
    cfg = cfg or TrainConfig()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    train_s, val_s, rng = prepare(dataset, cfg)
    overrides = dict(cfg.model)
    clearance = int(overrides.pop("clearance", LABEL_CLEARANCE))
    grid = train_s.config.grid

    def split(s: Any) -> tuple[torch.Tensor, torch.Tensor]:
        x = heatmap_inputs(s.windows, s.route, grid)
        y = heatmap_labels(s.windows, s.route, grid, clearance=clearance)
        return torch.from_numpy(x), torch.from_numpy(y)

    (xt, yt), (xv, yv) = split(train_s), split(val_s)
    pos = float(yt.sum())
    pos_weight = torch.tensor(min(100.0, (yt.numel() - pos) / max(pos, 1.0)))
    model = HeatmapNet(**overrides)
    optim = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    untrained = _loss(model, xv, yv, pos_weight)
    history: list[dict[str, float]] = []
    best = BestWeights(cfg.patience)
    bar = progress_bar(cfg.epochs, "heatmap", progress, "epoch")
    t_train = 0.0
    for epoch in range(1, cfg.epochs + 1):
        t0 = time.perf_counter()
        model.train()
        order = torch.from_numpy(rng.permutation(len(xt)))
        total = 0.0
        for i in range(0, len(order), cfg.batch_size):
            idx = order[i : i + cfg.batch_size]
            loss = nn.functional.binary_cross_entropy_with_logits(
                model(xt[idx]), yt[idx], pos_weight=pos_weight
            )
            optim.zero_grad()
            loss.backward()
            optim.step()
            total += float(loss.detach()) * len(idx)
        t_train += time.perf_counter() - t0
        val = _loss(model, xv, yv, pos_weight)
        history.append({"epoch": epoch, "train_loss": total / len(order), "val_loss": val})
        bar.update(1)
        if best.update(val, model):
            break
    bar.close()
    meta = json.loads(
        json.dumps(
            {
                "format": FORMAT,
                "version": VERSION,
                "model": model.config(),
                "grid": grid.to_dict(),
                "label_clearance": clearance,
                "pos_weight": float(pos_weight),
                "train": asdict(cfg),
                "dataset": train_s.config.to_dict(),
            }
        )
    )
    _save_atomic({"meta": meta, "model": best.state or model.state_dict()}, out / "heatmap.pt")
    return {
        "history": history,
        "best_val_loss": best.score,
        "untrained_val_loss": untrained,
        "pos_weight": float(pos_weight),
        "seconds_per_epoch": t_train / max(len(history), 1),
    }


def load_heatmap(path: str | os.PathLike[str]) -> HeatmapNet:
    """The trained heat-map network from ``heatmap.pt``, in eval mode (``.meta`` holds the
    checkpoint's metadata)."""
    from octopath.errors import FormatError

    ckpt = torch.load(path, weights_only=False, map_location="cpu")
    meta = ckpt.get("meta", {}) if isinstance(ckpt, dict) else {}
    if meta.get("format") != FORMAT or meta.get("version") != VERSION:
        raise FormatError(f"{path}: not an {FORMAT} v{VERSION} checkpoint")
    model = HeatmapNet(**meta["model"])
    model.load_state_dict(ckpt["model"])
    model.meta = meta
    return model.eval()


def predict_heatmap(
    model: HeatmapNet, windows: np.ndarray, routes: np.ndarray, grid: GridSpec, batch: int = 256
) -> np.ndarray:
    """Per-cell probabilities ``(N, rows, cols)`` float32 (window layout) of lying on the
    optimal path, for windows ``(N, [τi,] rows, cols)`` and ego routes ``(N, K, 2)``."""
    x = torch.from_numpy(heatmap_inputs(windows, routes, grid))
    model.eval()
    outs = []
    with torch.no_grad():
        for i in range(0, len(x), batch):
            outs.append(torch.sigmoid(model(x[i : i + batch])).numpy())
    if not outs:
        return np.zeros((0, grid.rows, grid.cols), np.float32)
    return np.concatenate(outs).astype(np.float32, copy=False)


# ------------------------------------------------------------------------------------------------
# Planner
# ------------------------------------------------------------------------------------------------


class NeuralRRTStar:
    """Neural RRT* in the ego window: RRT* biased by the learned heat map.

    ``model`` is a :class:`HeatmapNet`, a path to ``heatmap.pt``, or None for plain RRT*
    (uniform sampling). The planner is :class:`octopath.RRTStar` with the paper's settings:
    step size ``step_cells`` = 2 cells (``2 · grid.cell`` m), ``uniform_ratio`` = 0.5 (half of
    the samples from the heat map, half uniform), the robot's footprint (``robot``, the Scout
    2.0 by default) with ``safety_margin`` and ``clearance`` extra metres (0 by default; the
    paper's clearance of 4 cells is the labels', see the module documentation). Unknown cells
    count as free for collision (a local window is mostly unobserved behind obstacles; the
    hybrid A* baseline is given the same view by the evaluation), the outside of the window as
    blocked. ``max_iterations`` and ``time_budget`` (s) bound each plan; the defaults are small
    because the evaluation plans hundreds of samples on a CPU. Other keyword arguments go to
    :class:`octopath.RRTStar` (``star=False`` gives RRT, which stops at the first solution).
    """

    def __init__(
        self,
        grid: GridSpec,
        model: HeatmapNet | str | os.PathLike[str] | None = None,
        *,
        robot: octopath.SkidSteer | None = None,
        step_cells: float = 2.0,
        clearance: float = 0.0,
        safety_margin: float = 0.05,
        uniform_ratio: float = 0.5,
        max_iterations: int = 1500,
        time_budget: float = 0.2,
        seed: int = 0,
        **rrt_kwargs: Any,
    ) -> None:
        if isinstance(model, (str, os.PathLike)):
            model = load_heatmap(model)
        self.grid = grid
        self.model = model
        self.robot = robot or octopath.SkidSteer.scout2()
        self.seed = seed
        self.settings: dict[str, Any] = {
            "step_size": step_cells * grid.cell,
            "clearance": clearance,
            "safety_margin": safety_margin,
            "uniform_ratio": uniform_ratio,
            "max_iterations": max_iterations,
            "time_budget": time_budget,
            "unknown_is_occupied": False,
            **rrt_kwargs,
        }
        self._planners: dict[int, octopath.RRTStar] = {}
        self._planner(seed)  # validate the settings now
        self.last_result: dict[str, Any] | None = None
        self.last_results: list[dict[str, Any] | None] = []

    def _planner(self, seed: int) -> octopath.RRTStar:
        planner = self._planners.get(seed)
        if planner is None:
            if len(self._planners) > 8:
                self._planners.clear()
            planner = octopath.RRTStar(self.robot, seed=seed, **self.settings)
            self._planners[seed] = planner
        return planner

    def heatmaps(self, windows: np.ndarray, routes: np.ndarray) -> np.ndarray | None:
        """The predicted heat maps ``(N, rows, cols)`` (window layout), None without a model."""
        if self.model is None:
            return None
        return predict_heatmap(self.model, windows, routes, self.grid)

    def _plan_one(
        self, window: np.ndarray, heat: np.ndarray | None, goal: np.ndarray, seed: int
    ) -> np.ndarray | None:
        grid_i8, origin = self.grid.planner_grid(window)
        weights = None
        if heat is not None:
            weights = np.ascontiguousarray(self.grid.planner_view(heat)[0], np.float32)
        planner = self._planner(seed)
        goal = np.asarray(goal, dtype=np.float64)
        if goal.shape != (3,):
            raise ValueError(f"goal must be an ego (x, y, yaw), got shape {goal.shape}")
        try:
            result = planner.plan(grid_i8, origin, self.grid.cell, np.zeros(3), goal,
                                  heatmap=weights)  # fmt: skip
        except (StartOccupied, GoalOccupied, StartOutsideMap, GoalOutsideMap) as e:
            # A start or goal in collision or off the window is a failed plan, not a bug.
            msg = str(e)
            self.last_result = {
                "found": False,
                "reason": "invalid_start_or_goal",
                "message": msg,
                "expansions": 0,
                "elapsed": 0.0,
                "length": math.nan,
            }
            return None
        self.last_result = result.to_dict()
        return result.poses

    def plan(
        self, window: np.ndarray, route: np.ndarray, goal: np.ndarray, seed: int | None = None
    ) -> np.ndarray | None:
        """An ``(M, 3)`` ego path from the robot (``(0, 0, 0)``) to ``goal`` (ego
        ``(x, y, yaw)``, e.g. hybrid A*'s route goal so both planners share the destination),
        or None; ``window`` is the latest ``(rows, cols)`` window, ``route`` the ``(K, 2)`` ego
        reference route (a network input). ``last_result`` holds the RRT* summary
        (``expansions`` = iterations, ``elapsed`` s, ``length`` m)."""
        window = np.asarray(window)
        heat = self.heatmaps(window[None], np.asarray(route)[None])
        return self._plan_one(
            window, None if heat is None else heat[0], goal, self.seed if seed is None else seed
        )

    def plan_batch(
        self, windows: np.ndarray, routes: np.ndarray, goals: np.ndarray, seed: int | None = None
    ) -> tuple[list[np.ndarray | None], np.ndarray]:
        """Plans every sample: windows ``(N, [τi,] rows, cols)``, routes ``(N, K, 2)``, goals
        ``(N, 3)``. Heat-map inference runs batched, RRT* per sample (sample ``i`` seeded with
        ``seed + i``). Returns the paths (None where none was found) and the ``(N,)`` planning
        times (s): the sample's RRT* time plus an equal share of the batched inference.
        ``last_results`` holds the per-sample RRT* summaries."""
        w = np.asarray(windows)
        if w.ndim == 4:
            w = w[:, -1]
        goals = np.asarray(goals, dtype=np.float64)
        if goals.shape != (len(w), 3):
            raise ValueError(f"goals must be (N, 3) with N = {len(w)}, got {goals.shape}")
        t0 = time.perf_counter()
        heat = self.heatmaps(w, routes)
        share = (time.perf_counter() - t0) / max(len(w), 1) if heat is not None else 0.0
        base = self.seed if seed is None else seed
        paths: list[np.ndarray | None] = []
        times = np.zeros(len(w))
        self.last_results = []
        for i in range(len(w)):
            t1 = time.perf_counter()
            paths.append(
                self._plan_one(w[i], None if heat is None else heat[i], goals[i], base + i)
            )
            times[i] = time.perf_counter() - t1 + share
            self.last_results.append(self.last_result)
        return paths, times
