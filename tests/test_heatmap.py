"""Neural RRT*: the cell A* behind its labels, the heat-map network and the biased RRT*."""

from __future__ import annotations

import math
from collections import deque
from pathlib import Path

import numpy as np
import pytest

import octopath

torch = pytest.importorskip("torch")

from octopath.data.dataset import DatasetConfig, build_dataset, load_split  # noqa: E402
from octopath.grid import GridSpec  # noqa: E402
from octopath.nn.heatmap import (  # noqa: E402
    NeuralRRTStar,
    heatmap_labels,
    load_heatmap,
    predict_heatmap,
    train_heatmap,
)
from octopath.nn.train import TrainConfig  # noqa: E402
from octopath.testing.drives import write_drive  # noqa: E402

GRID = GridSpec(cell=0.5, rows=32, cols=32, x_min=-4.0, y_min=-8.0)
CFG = DatasetConfig(grid=GRID, resolution=0.2)


def octile(a: tuple[int, int], b: tuple[int, int]) -> float:
    dr, dc = abs(a[0] - b[0]), abs(a[1] - b[1])
    return max(dr, dc) - min(dr, dc) + math.sqrt(2) * min(dr, dc)


def steps_length(cells: np.ndarray) -> float:
    d = np.abs(np.diff(cells, axis=0))
    assert (d.max(axis=1) == 1).all(), "consecutive cells must be 8-neighbours"
    return float(np.where(d.sum(axis=1) == 2, math.sqrt(2), 1.0).sum())


def min_obstacle_distance(cells: np.ndarray, occupied: np.ndarray) -> float:
    obs = np.argwhere(occupied)
    d = np.hypot(cells[:, None, 0] - obs[None, :, 0], cells[:, None, 1] - obs[None, :, 1])
    return float(d.min())


# ---- grid_astar --------------------------------------------------------------------------------


def test_grid_astar_on_an_empty_grid_is_the_octile_distance():
    g = np.zeros((30, 40), np.int8)
    for s, t in [((0, 0), (29, 39)), ((12, 35), (3, 2)), ((5, 5), (5, 5))]:
        found = octopath.grid_astar(g, s, t, clearance=0)
        assert found is not None
        cells, used = found
        assert cells.dtype == np.int64 and cells.shape[1] == 2 and used == 0
        assert tuple(cells[0]) == s and tuple(cells[-1]) == t
        if len(cells) > 1:
            assert steps_length(cells) == pytest.approx(octile(s, t))
        assert len(cells) == max(abs(s[0] - t[0]), abs(s[1] - t[1])) + 1


def test_grid_astar_keeps_the_clearance():
    occ = np.zeros((40, 40), bool)
    occ[10:30, 18:22] = True  # a block between start and goal
    cells, used = octopath.grid_astar(occ, (20, 2), (20, 37), clearance=4)
    assert used == 4
    assert min_obstacle_distance(cells, occ) >= 4.0
    # Without clearance the path hugs the block's corner: shorter, closer.
    near, used0 = octopath.grid_astar(occ, (20, 2), (20, 37), clearance=0)
    assert used0 == 0 and steps_length(near) < steps_length(cells)
    assert min_obstacle_distance(near, occ) < 4.0


def test_grid_astar_falls_back_to_a_smaller_clearance_in_a_narrow_gap():
    occ = np.zeros((30, 31), bool)
    occ[:, 15] = True
    occ[14:17, 15] = False  # a 3-cell gap: its middle cell is 2 cells from the wall
    cells, used = octopath.grid_astar(occ.astype(np.float32), (15, 0), (15, 30), clearance=4)
    assert used == 2
    assert [15, 15] in cells.tolist()
    assert min_obstacle_distance(cells, occ) >= 2.0
    occ[14:17, 15] = True  # closed: no path at any clearance
    assert octopath.grid_astar(occ, (15, 0), (15, 30), clearance=4) is None


def test_grid_astar_unknown_cells_and_bad_input():
    g = np.zeros((10, 10), np.int8)
    g[:, 5] = -1  # an unknown column: free by default, blocking when asked
    assert octopath.grid_astar(g, (0, 0), (0, 9), clearance=0) is not None
    assert octopath.grid_astar(g, (0, 0), (0, 9), clearance=0, unknown_is_occupied=True) is None
    g[3, 3] = 1
    bad = [
        dict(grid=g, start_cell=(-1, 0), goal_cell=(0, 9)),
        dict(grid=g, start_cell=(0, 0), goal_cell=(10, 0)),
        dict(grid=g, start_cell=(3, 3), goal_cell=(0, 9)),  # start occupied
        dict(grid=np.zeros((2, 3, 4), np.int8), start_cell=(0, 0), goal_cell=(1, 1)),
        dict(grid=np.zeros((4, 4), np.int32), start_cell=(0, 0), goal_cell=(1, 1)),
        dict(grid=np.full((4, 4), np.nan), start_cell=(0, 0), goal_cell=(1, 1)),
        dict(grid=[[0, 0], [0, 0]], start_cell=(0, 0), goal_cell=(1, 1)),
        dict(grid=g, start_cell=(0, 0), goal_cell=(1, 1), occupied_threshold=-1.0),
    ]
    for kwargs in bad:
        with pytest.raises(ValueError):
            octopath.grid_astar(**kwargs)  # type: ignore[arg-type]


# ---- labels, network and training --------------------------------------------------------------


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("heat")
    for i in range(8):
        write_drive(root / f"drive{i:02d}", 100 + i, duration=16.0)
    build_dataset(sorted(root.glob("drive*")), root / "ds", CFG, workers=1, progress=False)
    return root / "ds"


@pytest.fixture(scope="module")
def trained(dataset: Path, tmp_path_factory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("heat_run")
    cfg = TrainConfig(epochs=8, batch_size=16, lr=3e-3, patience=3, seed=0, threads=2)
    return out, train_heatmap(dataset, out, cfg, progress=False)


def components(mask: np.ndarray) -> int:
    seen = np.zeros_like(mask, bool)
    n = 0
    for start in map(tuple, np.argwhere(mask)):
        if seen[start]:
            continue
        n += 1
        queue = deque([start])
        seen[start] = True
        while queue:
            r, c = queue.popleft()
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    q = (r + dr, c + dc)
                    if (
                        0 <= q[0] < mask.shape[0]
                        and 0 <= q[1] < mask.shape[1]
                        and mask[q]
                        and not seen[q]
                    ):
                        seen[q] = True
                        queue.append(q)
    return n


def test_labels_are_connected_paths_from_the_robot_cell(dataset: Path):
    s = load_split(dataset, "train")
    labels = heatmap_labels(s.windows, s.route, GRID)
    assert labels.shape == (len(s), GRID.rows, GRID.cols) and labels.dtype == np.float32
    robot = divmod(GRID.origin_class(), GRID.cols)
    nonempty = labels.reshape(len(s), -1).any(axis=1)
    assert nonempty.mean() > 0.9
    for i in np.flatnonzero(nonempty):
        lab = labels[i] > 0
        assert lab[robot], "the path starts in the robot's cell"
        assert components(lab) == 1, "the path is one 8-connected line"
        assert not (s.windows[i, -1][lab] > 0).any(), "the path crosses no occupied cell"
    # The path reaches the route's end (inside the grid) up to the goal's move to free space.
    end = GRID.classes(s.route[:, -1])
    for i in np.flatnonzero(nonempty & ~end[1]):
        gr, gc = divmod(int(end[0][i]), GRID.cols)
        cells = np.argwhere(labels[i] > 0)
        assert np.hypot(cells[:, 0] - gr, cells[:, 1] - gc).min() <= 6.0 + 1e-9


def test_training_lowers_the_loss_and_concentrates_the_heatmap(dataset: Path, trained):
    out, summary = trained
    assert summary["best_val_loss"] < summary["untrained_val_loss"]
    assert (out / "heatmap.pt").exists()
    model = load_heatmap(out / "heatmap.pt")
    assert sum(p.numel() * 4 for p in model.parameters()) < 1_000_000
    assert model.meta["grid"] == GRID.to_dict()
    v = load_split(dataset, "val")
    probs = predict_heatmap(model, v.windows, v.route, GRID)
    labels = heatmap_labels(v.windows, v.route, GRID)
    assert probs.shape == labels.shape and (probs >= 0).all() and (probs <= 1).all()
    keep = labels.reshape(len(v), -1).any(axis=1)
    on_path = (probs * labels).sum(axis=(1, 2))[keep] / probs.sum(axis=(1, 2))[keep]
    uniform = labels.sum(axis=(1, 2))[keep] / labels[0].size
    assert on_path.mean() > 2.0 * uniform.mean()


# ---- the planner -------------------------------------------------------------------------------


def corridor_window(grid: GridSpec) -> np.ndarray:
    """A window (row 0 front, column 0 left) of a corridor with walls at y = ±4 m and a box at
    x ∈ [3, 4], y ∈ [-0.5, 1]; everything else free."""
    centres = grid.centres(np.arange(grid.num_classes)).reshape(grid.rows, grid.cols, 2)
    x, y = centres[..., 0], centres[..., 1]
    occupied = (np.abs(y) >= 4.0) | ((x >= 3) & (x <= 4) & (y >= -0.5) & (y <= 1.0))
    return np.where(occupied, 1.0, -1.0).astype(np.float32)


@pytest.mark.parametrize("learned", [False, True])
def test_neural_rrt_star_returns_a_collision_free_path(trained, learned: bool):
    out, _ = trained
    model = load_heatmap(out / "heatmap.pt") if learned else None
    planner = NeuralRRTStar(GRID, model, max_iterations=1500, time_budget=2.0, seed=3)
    window = corridor_window(GRID)
    route = np.column_stack([np.arange(-2.0, 10.0, 0.5), np.zeros(24)])
    goal = np.array([8.0, 0.0, 0.0])
    path = planner.plan(window, route, goal)
    assert path is not None, planner.last_result
    assert np.allclose(path[0], 0.0, atol=1e-6)
    assert np.allclose(path[-1][:2], goal[:2], atol=0.05)
    grid_i8, origin = GRID.planner_grid(window)
    checker = octopath.CollisionChecker(grid_i8, origin, GRID.cell, unknown_is_occupied=False)
    assert checker.check_path(path)
    # The box sits on the straight line: the path must go around it.
    assert np.abs(path[(path[:, 0] > 2.5) & (path[:, 0] < 4.5), 1]).min() > 0.5
    paths, times = planner.plan_batch(
        window[None].repeat(2, 0), route[None].repeat(2, 0), goal[None].repeat(2, 0)
    )
    assert len(paths) == 2 and times.shape == (2,) and (times > 0).all()
    assert all(p is None or checker.check_path(p) for p in paths)
    # A goal inside the wall is a failed plan, not an exception.
    assert planner.plan(window, route, np.array([8.0, 4.5, 0.0])) is None
