"""Hybrid A* against ``pathplanning`` 0.2.0 (native hybrid A*) and OMPL 2.0.1 (RRTConnect over
the Reeds-Shepp space) in one run, on the same maps, with the same car.

Car: 4.3 x 2 m, footprint centred on the pose (``pathplanning``'s convention), no margin,
minimum turning radius 4.39 m (``pathplanning``: wheelbase 2.7 m, steering atan(2.7 / 4.39)).
Maps (100 x 100 m at 0.5 m): car-sized random boxes at 10 / 15 / 20 % (``random_boxes``,
seeds 0-9), the S-shaped wall, a 4 m corridor, the closed box (no path). Local: the crate's
16 x 16 m window at 0.25 m (25 boxes, seeds 0-19), for the Scout 2.0 (skid-steer, turns on
the spot) and for a 1.2 x 0.8 m car with a 2 m radius, which ``pathplanning`` plans too.

Every query has a time budget (5 s; 60 s for ``pathplanning`` on the S-wall, which needs
20-40 s and 2.5 M expansions there). Times are wall-clock per call and include all per-grid
work: ours builds the distance transform and, with the cache cleared, the Dijkstra heuristic
every query (the process-wide Reeds-Shepp tables and footprint tables are built before
timing). A success is a path that reaches the goal **and** passes our shared checker at 5 cm;
lengths are those polylines'. Both hybrid A*s use 72 heading bins; ours (and OMPL) must reach
the goal within 0.1 m / 5 deg, ``pathplanning`` within its default 0.5 m / 0.35 rad (as
REFERENCES measured it). Ours runs at its default heuristic weight 1.5 (and at 1.0 for
comparison), ``pathplanning`` at its 1.0.
OMPL's validity checker is our checker called from Python (per state), so its times carry
Python call overhead; its path is simplified (time not included, reported below).
Targets: 100 % success; median <= 1/6 of ``pathplanning``'s on the 20 % maps; < 50 ms on the
S-wall; the local window in < 2 ms; >= 500 expansions per ms of search (reported for ours).
Also: Nav2's planner-benchmark maps (see ``nav2_maps``) beside Smac's published figures, and
the one-off set-up cost (a new map, a replan on it, the budget on a 6000 x 6000 grid).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou
from pathplanning.core.contracts import ContinuousProblem, GoalState
from pathplanning.core.params import HybridAStarParams
from pathplanning.planners.kinodynamic.hybrid_astar import plan_hybrid_astar
from pathplanning.spaces.ackermann_grid import AckermannGridSpace

import octopath as op
from octopath.testing.planner_maps import (
    BenchMap,
    dead_end_box,
    local_window,
    narrow_corridor,
    random_boxes,
    s_wall,
)

CAR = {"length": 4.3, "width": 2.0, "radius": 4.39, "wheelbase": 2.7}
SMALL = {"length": 1.2, "width": 0.8, "radius": 2.0, "wheelbase": 1.0}
BUDGET = 5.0
GOAL_XY, GOAL_YAW = 0.1, math.radians(5.0)
# Subsets while iterating (the full run takes about 10 minutes on 2 loaded cores):
# OCTOPATH_BENCH_SUITES=nav2,setup (any of boxes, swall, corridor, closed, local, nav2, setup)
# and OCTOPATH_BENCH_SEEDS=3 (box maps per density; also the Nav2 pairs per density / 10 x 10).
SUITES = set(filter(None, os.environ.get("OCTOPATH_BENCH_SUITES", "").split(","))) or {
    "boxes", "swall", "corridor", "closed", "local", "nav2", "setup"}  # fmt: skip
SEEDS = range(int(os.environ.get("OCTOPATH_BENCH_SEEDS", "10")))
# OCTOPATH_BENCH_BEFORE=/work/main/.venv/bin/python: first runs the same suites with that
# interpreter's octopath build (before a change) and puts its tables beside this build's
BEFORE = os.environ.get("OCTOPATH_BENCH_BEFORE", "")


def length_of(path: np.ndarray) -> float:
    return float(np.hypot(*np.diff(path[:, :2], axis=0).T).sum())


class Ours:
    def __init__(self, car: dict | None, weight: float = 1.5, label: str | None = None):
        if car is None:  # the Scout 2.0, skid-steer
            self.planner = op.HybridAStar(op.SkidSteer.scout2(), time_budget=BUDGET,
                                          heuristic_weight=weight)  # fmt: skip
        else:
            self.planner = op.HybridAStar(
                car_min_turning_radius=car["radius"], footprint=(car["length"], car["width"]),
                safety_margin=0.0, time_budget=BUDGET, heuristic_weight=weight,
                goal_tolerance_xy=GOAL_XY, goal_tolerance_theta=GOAL_YAW,
            )  # fmt: skip
        self.name = label or f"octopath (w={weight:g})"

    def warm(self, m: BenchMap) -> None:
        self.planner.plan(*m.args())

    def plan(self, m: BenchMap, budget: float) -> np.ndarray | None:
        self.planner.clear_cache()
        self.last = self.planner.plan(*m.args())
        return self.last.poses


class PathPlanning:
    name = "pathplanning"
    # its own goal tolerance (the defaults REFERENCES measured with): looser than ours
    goal_xy = 0.5
    goal_yaw = 0.35

    def __init__(self, car: dict):
        self.car = car

    def warm(self, m: BenchMap) -> None:
        self.plan(m, 1.0)

    def plan(self, m: BenchMap, budget: float) -> np.ndarray | None:
        c = self.car
        space = AckermannGridSpace(
            m.grid.astype(bool), resolution=m.resolution, origin=m.origin,
            wheelbase=c["wheelbase"], max_steering_angle=math.atan(c["wheelbase"] / c["radius"]),
            footprint_length=c["length"], footprint_width=c["width"],
        )  # fmt: skip
        problem = ContinuousProblem(space=space, start=np.array(m.start),
                                    goal=GoalState(np.array(m.goal)))  # fmt: skip
        params = HybridAStarParams(time_budget_s=budget, max_expansions=5_000_000,
                                   heading_bins=72)  # fmt: skip
        r = plan_hybrid_astar(problem, params=params)
        return np.asarray(r.path, float) if r.success and r.path is not None else None


class Ompl:
    name = "OMPL RRTConnect"

    def __init__(self, car: dict):
        self.car = car
        self.simplify_s: list[float] = []

    def warm(self, m: BenchMap) -> None:
        pass

    def plan(self, m: BenchMap, budget: float) -> np.ndarray | None:
        c = self.car
        ch = op.CollisionChecker(m.grid, m.origin, m.resolution, (c["length"], c["width"]),
                                 safety_margin=0.0)  # fmt: skip
        space = ob.ReedsSheppStateSpace(c["radius"])
        bounds = ob.RealVectorBounds(2)
        rows, cols = m.grid.shape
        bounds.setLow(0, m.origin[0])
        bounds.setHigh(0, m.origin[0] + cols * m.resolution)
        bounds.setLow(1, m.origin[1])
        bounds.setHigh(1, m.origin[1] + rows * m.resolution)
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)
        check = ch.check
        ss.setStateValidityChecker(lambda s: bool(check((s.getX(), s.getY(), s.getYaw()))))
        si = ss.getSpaceInformation()
        si.setStateValidityCheckingResolution(0.25 * m.resolution / space.getMaximumExtent())
        start, goal = space.allocState(), space.allocState()
        for state, (x, y, th) in ((start, m.start), (goal, m.goal)):
            state.setX(x)
            state.setY(y)
            state.setYaw(th)
            space.enforceBounds(state)
        ss.setStartAndGoalStates(start, goal, GOAL_XY)
        ss.setPlanner(og.RRTConnect(si))
        ss.solve(budget)
        if not ss.haveExactSolutionPath():
            return None
        t = time.perf_counter()
        ss.simplifySolution(1.0)
        self.simplify_s.append(time.perf_counter() - t)
        path = ss.getSolutionPath()
        path.interpolate(max(2, int(path.length() / 0.1)))
        return np.array([[s.getX(), s.getY(), s.getYaw()] for s in path.getStates()])


def run(contender, maps: list[BenchMap], repeats: int, budget: float, expect_path: bool = True):
    times, lengths, ok, n, failures, found, whys, cpu = [], [], 0, 0, {}, [], [], []
    expansions, search_s = [], []
    tol = getattr(contender, "goal_xy", GOAL_XY)
    for m in maps:
        fp = contender.footprint
        checker = op.CollisionChecker(m.grid, m.origin, m.resolution, fp, safety_margin=0.0)
        for _ in range(repeats):
            t, tc = time.perf_counter(), time.process_time()
            path = contender.plan(m, budget)
            times.append(time.perf_counter() - t)
            cpu.append(time.process_time() - tc)
            n += 1
            if isinstance(contender, Ours):
                lr = contender.last
                expansions.append(lr.expansions)
                search_s.append(lr.elapsed - lr.setup)
            found.append(False)
            if not expect_path:
                ok += path is None
                continue
            if path is None:
                why = "no path"
                if isinstance(contender, Ours):
                    why = contender.last.reason
            elif math.hypot(path[-1, 0] - m.goal[0], path[-1, 1] - m.goal[1]) > tol + 1e-6:
                why = "misses the goal"
            elif not checker.check_path(path, step=0.05):
                why = "collides (our checker)"
            else:
                ok += 1
                found[-1] = True
                lengths.append(length_of(path))
                continue
            failures[why] = failures.get(why, 0) + 1
            whys.append((len(found) - 1, why))
    return {"n": n, "ok": ok, "times": np.array(times), "cpu": np.array(cpu),
            "lengths": np.array(lengths),
            "failures": failures, "expansions": np.array(expansions),
            "search_s": np.array(search_s), "found": found,
            "why": dict(whys)}  # fmt: skip


def expansion_cells(r: dict) -> str:
    """`median expansions | expansions per ms of search | per CPU-ms of the whole call` for
    ours, dashes for the peers."""
    if not len(r["expansions"]):
        return "— | — | —"
    rate = r["expansions"].sum() / max(r["search_s"].sum() * 1e3, 1e-9)
    cpu_rate = r["expansions"].sum() / max(r["cpu"].sum() * 1e3, 1e-9)
    return f"{np.median(r['expansions']):.0f} | {rate:.0f} | {cpu_rate:.0f}"


# Nav2's tools/planner_benchmarking: 100 x 100 maps at 0.05 m with 10 / 15 / 20 % random
# obstacles and random start / goal pairs from a fixed seed. Here: 100 x 100 cells (5 x 5 m)
# with random 2 x 2-cell obstacles, a 0.1 x 0.1 m robot (a cell-scale footprint, so that 20 %
# clutter leaves room) with a 0.2 m turning radius and a 1 s budget for everyone (ours with its
# analytic-shot distance scaled to the 20x smaller map: 0.5 m instead of 5 m); 100 pairs
# drawn per density, of which the first NAV2_QUERIES are run (to keep the benchmark short on
# 2 cores).
NAV2_TINY = {"length": 0.1, "width": 0.1, "radius": 0.2, "wheelbase": 0.1}
NAV2_QUERIES = len(SEEDS)
# OMPL's budget for deciding whether a pair has a path at all (run where ours found none)
NAV2_LONG = 10.0


def nav2_maps(frac: float, seed: int = 0) -> list[BenchMap]:
    rng = np.random.default_rng(seed)
    grid = np.zeros((100, 100), np.uint8)
    while grid.mean() < frac:  # 2 x 2-cell (0.1 m) obstacles until `frac` of the cells
        r, c = rng.integers(0, 99, size=2)
        grid[r : r + 2, c : c + 2] = 1
    ch = op.CollisionChecker(grid, (0.0, 0.0), 0.05, (NAV2_TINY["length"], NAV2_TINY["width"]),
                             safety_margin=0.0)  # fmt: skip
    pairs: list[BenchMap] = []
    while len(pairs) < 100:
        q = rng.uniform([0.2, 0.2, -math.pi], [4.8, 4.8, math.pi], size=(2, 3))
        if ch.is_free(q).all() and math.hypot(*(q[1, :2] - q[0, :2])) > 2.0:
            pairs.append(BenchMap(f"nav2_{frac:.0%}", grid, (0.0, 0.0), 0.05, tuple(q[0]),
                                  tuple(q[1])))  # fmt: skip
    return pairs[:NAV2_QUERIES]


def nav2_planner(weight: float = 1.5, budget: float = 1.0, goal_xy: float = GOAL_XY,
                 goal_yaw: float = GOAL_YAW) -> op.HybridAStar:  # fmt: skip
    """Ours for the Nav2 maps' tiny car."""
    return op.HybridAStar(
        car_min_turning_radius=NAV2_TINY["radius"], footprint=(0.1, 0.1), safety_margin=0.0,
        time_budget=budget, analytic_scale=0.5, heuristic_weight=weight, goal_tolerance_xy=goal_xy,
        goal_tolerance_theta=goal_yaw,
    )  # fmt: skip


def ours_again(m: BenchMap, planner: op.HybridAStar) -> str:
    """Ours on one pair with other settings: CPU time if found, else the reason."""
    t = time.process_time()
    r = planner.plan(*m.args())
    cpu = time.process_time() - t
    return (f"found in {cpu * 1e3:.0f} CPU-ms ({r.expansions} expansions)"
            if r.poses is not None else f"{r.reason} after {cpu:.1f} CPU-s")  # fmt: skip


def nav2_suite() -> list[str]:
    tiny_fp = (NAV2_TINY["length"], NAV2_TINY["width"])
    contenders = [Ours(NAV2_TINY), Ours(NAV2_TINY, weight=1.0), PathPlanning(NAV2_TINY),
                  Ompl(NAV2_TINY)]  # fmt: skip
    for c, weight in zip(contenders[:2], (1.5, 1.0)):
        c.planner = nav2_planner(weight)
    lines = [
        "| map | planner | success | median ms | p95 ms | median length m | "
        "median CPU ms | median expansions | expansions/ms | expansions/CPU-ms |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in contenders:
        c.footprint = tiny_fp
    unsolved = []
    for frac in (0.10, 0.15, 0.20):
        maps = nav2_maps(frac)
        results = []
        for c in contenders:
            c.warm(maps[0])
            r = run(c, maps, 1, 1.0, True)
            results.append(r)
            med = float(np.median(r["times"])) * 1e3
            p95 = float(np.percentile(r["times"], 95)) * 1e3
            ln = float(np.median(r["lengths"])) if len(r["lengths"]) else math.nan
            fails = ", ".join(f"{k}: {v}" for k, v in r["failures"].items())
            lines.append(f"| {frac:.0%} random cells, 100 x 100 @ 0.05 m | {c.name} | "
                         f"{r['ok']}/{r['n']}{' (' + fails + ')' if fails else ''} | {med:.1f} | "
                         f"{p95:.1f} | {ln:.2f} | {np.median(r['cpu']) * 1e3:.1f} | "
                         f"{expansion_cells(r)} |")  # fmt: skip
        # pairs ours (default weight) missed: does a long-budget OMPL find a path?
        long = Ompl(NAV2_TINY)
        long.footprint = tiny_fp
        for i, m in enumerate(maps):
            if results[0]["found"][i]:
                continue
            r = run(long, [m], 1, NAV2_LONG, True)
            took = r["times"][0]
            verdict = (f"OMPL finds a path in {took:.1f} s: **ours misses it**" if r["ok"]
                       else f"OMPL finds none in {NAV2_LONG:g} s")  # fmt: skip
            if results[2]["found"][i]:
                # is it the loose goal, or the budget? ours at pathplanning's tolerance (1 s),
                # and at ours with the long budget
                loose = nav2_planner(goal_xy=PathPlanning.goal_xy, goal_yaw=PathPlanning.goal_yaw)
                verdict += (f"; `pathplanning` found one in 1 s, to within its "
                            f"{PathPlanning.goal_xy} m / {PathPlanning.goal_yaw} rad goal "
                            f"tolerance; ours at that tolerance (1 s): {ours_again(m, loose)}; "
                            f"ours at {GOAL_XY} m / 5 deg with {NAV2_LONG:g} s: "
                            f"{ours_again(m, nav2_planner(budget=NAV2_LONG))}")  # fmt: skip
            unsolved.append(f"- {frac:.0%} pair {i} (start {np.round(m.start, 2).tolist()}, goal "
                            f"{np.round(m.goal, 2).tolist()}): ours (w=1.5) "
                            f"{results[0]['why'].get(i)}; {verdict}")  # fmt: skip
    lines += ["", "Pairs without a path from ours at the default weight, each checked with OMPL "
              f"RRTConnect at {NAV2_LONG:g} s (and against `pathplanning`'s 1 s result; where that "
              "found one, ours is run again at its goal tolerance and with the long budget):",
              "",
              *(unsolved or ["- none"])]  # fmt: skip
    lines += ["", "Published by Nav2 for Smac Hybrid-A* (not measured here; their hardware "
              "and maps): 2-20 ms per plan on 147k-cell maps with 72 headings; a 75 m path in "
              "144 ms; about 222 expansions per ms with full-footprint checks; about 40x faster "
              "replanning from its cached obstacle heuristic."]  # fmt: skip
    return lines


def setup_rows() -> list[str]:
    """The one-off work: a new map, a replan on it, and the budget on a 6000 x 6000 grid."""
    from octopath.testing.planner_maps import CAR as BAY_CAR
    from octopath.testing.planner_maps import parking_lot

    m = parking_lot(0.5)
    m.goal = (80.0, 40.5, 0.0)
    rows = ["| case | ms | set-up ms | reason |", "|---|---|---|---|"]
    p = op.HybridAStar(**BAY_CAR, time_budget=BUDGET)
    for label in ("parking lot, new planner, first plan", "same map, replan (cached)"):
        t = time.perf_counter()
        r = p.plan(*m.args())
        ms = (time.perf_counter() - t) * 1e3
        rows.append(f"| {label} | {ms:.1f} | {r.setup * 1e3:.1f} | {r.reason or 'found'} |")
    grid = np.zeros((6000, 6000), np.uint8)
    for budget in (0.0, 0.1):
        q = op.HybridAStar(car_min_turning_radius=CAR["radius"], footprint=(CAR["length"],
                           CAR["width"]), safety_margin=0.0, time_budget=budget)  # fmt: skip
        t = time.perf_counter()
        r = q.plan(grid, (0.0, 0.0), 0.05, (10.0, 10.0, 0.0), (290.0, 290.0, 0.0))
        ms = (time.perf_counter() - t) * 1e3
        rows.append(f"| 6000 x 6000 grid, time_budget={budget:g} s | {ms:.1f} | "
                    f"{r.setup * 1e3:.1f} | {r.reason or 'found'} |")  # fmt: skip
    return rows


def before_tables() -> str:
    """The same suites, run first in a subprocess with the ``BEFORE`` interpreter's build."""
    here = str(Path(__file__).parent)
    code = (f"import sys; sys.path.insert(0, {here!r}); import bench_planner as b; "
            "print(b.main())")  # fmt: skip
    env = {k: v for k, v in os.environ.items() if k != "OCTOPATH_BENCH_BEFORE"}
    out = subprocess.run([BEFORE, "-c", code], env=env, capture_output=True, text=True, check=True)
    return (f"## Before: the same suites with `{BEFORE}`'s build, run first in this run\n\n"
            f"{out.stdout.strip()}\n\n## After: this build ({sys.executable})\n\n")  # fmt: skip


def main() -> str:
    before = before_tables() if BEFORE else ""
    ou.setLogLevel(ou.LogLevel.LOG_ERROR)
    ou.RNG.setSeed(1)  # once, before OMPL draws anything
    t_all = time.perf_counter()
    load0 = os.getloadavg()[0]
    warm_map = random_boxes(0.05, 99)
    small_warm = local_window(10, 99)
    car_fp = (CAR["length"], CAR["width"])
    ours = Ours(CAR)
    ours_w1 = Ours(CAR, weight=1.0)
    pp = PathPlanning(CAR)
    ompl = Ompl(CAR)
    for c in (ours, ours_w1, pp, ompl):
        c.footprint = car_fp
        c.warm(warm_map)
    suites = []
    for frac in (0.10, 0.15, 0.20) if "boxes" in SUITES else ():
        maps = [random_boxes(frac, s) for s in SEEDS]
        suites.append((f"boxes {frac:.0%} ({len(maps)} maps)", maps,
                       [(ours, 1), (ours_w1, 1), (pp, 1), (ompl, 1)], BUDGET, True))  # fmt: skip
    suites.append(("S-wall", [s_wall()], [(ours, 5), (ours_w1, 5), (pp, 1), (ompl, 3)],
                   BUDGET, True))  # fmt: skip
    suites.append(("corridor 4 m", [narrow_corridor(4.0)], [(ours, 5), (ours_w1, 5), (pp, 1),
                                                           (ompl, 3)], BUDGET, True))  # fmt: skip
    suites.append(("closed box (no path)", [dead_end_box()], [(ours, 5), (pp, 1), (ompl, 1)],
                   2.0, False))  # fmt: skip
    keep = {"S-wall": "swall", "corridor 4 m": "corridor", "closed box (no path)": "closed"}
    suites = [s for s in suites if keep.get(s[0], "boxes") in SUITES]
    scout = Ours(None, label="octopath Scout 2.0 skid-steer")
    scout.footprint = (0.93, 0.699)
    small = Ours(SMALL, label="octopath 1.2 x 0.8 m car")
    small.footprint = (SMALL["length"], SMALL["width"])
    pp_small = PathPlanning(SMALL)
    pp_small.footprint = small.footprint
    for c in (scout, small, pp_small):
        c.warm(small_warm)
    local = [local_window(25, s) for s in range(20)]
    if "local" in SUITES:
        suites.append(("local 16 x 16 m @ 0.25 m (20 windows)", local,
                       [(scout, 5), (small, 5), (pp_small, 1)], 0.5, True))  # fmt: skip

    lines = [
        "| map | planner | success | median ms | p95 ms | median length m | "
        "median CPU ms | CPU time vs pathplanning | length vs pathplanning | median expansions | "
        "expansions/ms | expansions/CPU-ms |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    if not suites:
        lines = []
    notes = []
    for title, maps, contenders, budget, expect in suites:
        results = []
        for c, reps in contenders:
            b = 60.0 if (c is pp and title == "S-wall") else budget
            results.append((c, run(c, maps, reps, b, expect)))
        base = next((r for c, r in results if isinstance(c, PathPlanning)), None)
        for c, r in results:
            med = float(np.median(r["times"])) * 1e3
            p95 = float(np.percentile(r["times"], 95)) * 1e3
            ln = float(np.median(r["lengths"])) if len(r["lengths"]) else math.nan
            cmed = float(np.median(r["cpu"])) * 1e3
            if base is not None and base["ok"] and r["ok"]:
                pmed = float(np.median(base["cpu"])) * 1e3
                t_ratio = (f"{pmed / cmed:.1f}x faster" if cmed < pmed
                           else f"{cmed / pmed:.1f}x slower")  # fmt: skip
            else:
                t_ratio = "—"
            if base is not None and len(base["lengths"]) and len(r["lengths"]):
                l_ratio = f"{ln / float(np.median(base['lengths'])):.3f}"
            else:
                l_ratio = "—"
            what = "no path reported" if not expect else "paths"
            if r["failures"]:
                what += " (" + ", ".join(f"{k}: {v}" for k, v in r["failures"].items()) + ")"
            lines.append(f"| {title} | {c.name} | {r['ok']}/{r['n']} {what} | {med:.1f} | "
                         f"{p95:.1f} | {ln:.1f} | {cmed:.1f} | {t_ratio} | {l_ratio} | "
                         f"{expansion_cells(r)} |")  # fmt: skip
    if "nav2" in SUITES:
        lines += ["", "### Nav2 planner-benchmark maps", "", *nav2_suite()]
    if "setup" in SUITES:
        lines += ["", "### Set-up and budget", "", *setup_rows()]
    if ompl.simplify_s:
        notes.append(f"OMPL simplifySolution (not in its times): median "
                     f"{np.median(ompl.simplify_s) * 1e3:.0f} ms per solved query")  # fmt: skip
    notes.append(f"whole benchmark: {time.perf_counter() - t_all:.0f} s; load average (1 min) "
                 f"{load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end, on "
                 f"{os.cpu_count()} logical CPUs; suites: {', '.join(sorted(SUITES))}, "
                 f"{len(SEEDS)} seeds")  # fmt: skip
    return before + "\n".join(lines) + "\n\n" + "\n".join(f"- {n}" for n in notes)


if __name__ == "__main__":
    print(main())
