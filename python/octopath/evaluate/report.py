"""The report of an experiment: ``report.md`` with the tables and plots, the PNGs, and
``results.json`` with every figure (the exact configuration sits beside it in
``../config.json``).

Tables follow the paper's Table 1 (mean and max of |e_x| and |e_y|, RMSE) per setting and
method, extended by ADE/FDE, minADE/minFDE over the beams, the miss rate, the collision rate
against the ground-truth scene, the planning time (median and p95) and the failure rate; 95 %
bootstrap intervals are given for RMSE and ADE. Plots: error against horizon step (mean ± std,
the paper's error figure), the learning curves, the ablation and trajectories over the map.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from octopath.atomic import write_atomic
from octopath.evaluate.methods import COLORS, METHODS
from octopath.evaluate.metrics import trajectory_metrics


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path) -> None:
    write_atomic(path, lambda tmp: fig.savefig(tmp, dpi=110, bbox_inches="tight"))
    _plt().close(fig)


def method_metrics(
    ev: dict[str, Any], methods: list[str], lo: int, hi: int, seed: int
) -> dict[str, dict[str, Any]]:
    """Every metric of every method on samples ``lo:hi`` of the evaluation."""
    truth = ev["truth"][lo:hi]
    known = ev["known"][lo:hi]
    out = {}
    for m_i, m in enumerate(methods):
        o = ev["outputs"][m]
        hyp = None if o.hypotheses is None else o.hypotheses[lo:hi]
        r = trajectory_metrics(o.points[lo:hi], truth, hyp, seed)
        ms = 1e3 * o.seconds[lo:hi]
        r["plan_ms_median"] = float(np.median(ms)) if len(ms) else float("nan")
        r["plan_ms_p95"] = float(np.percentile(ms, 95)) if len(ms) else float("nan")
        r["failure_rate"] = float(o.failed[lo:hi].mean()) if hi > lo else float("nan")
        c = ev["collisions"][m_i, lo:hi][known]
        r["collision_points"] = float(c.mean()) if c.size else float("nan")
        r["collision_trajectories"] = float(c.any(axis=1).mean()) if c.size else float("nan")
        out[m] = r
    c = ev["collisions"][-1, lo:hi][known]
    out["_driven"] = {"collision_points": float(c.mean()) if c.size else float("nan")}
    return out


def _pct(x: float) -> str:
    return "n/a" if not np.isfinite(x) else f"{100 * x:.1f} %"


def table(rows: dict[str, dict[str, Any]], methods: list[str]) -> str:
    """The paper's Table 1 for one setting, in Markdown, with the extra columns."""
    head = (
        "| Method | mean abs e_x (m) | max abs e_x | mean abs e_y | max abs e_y | RMSE [95 % CI] | "
        "ADE | FDE | minADE | minFDE | miss | collisions (points / traj.) | "
        "plan ms (median / p95) | no plan |"
    )
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    best = min(rows[m]["rmse"] for m in methods)
    for m in methods:
        r = rows[m]
        rmse = f"{r['rmse']:.2f} [{r['rmse_ci'][0]:.2f}, {r['rmse_ci'][1]:.2f}]"
        if r["rmse"] == best:
            rmse = f"**{rmse}**"
        mins = f"{r['min_ade']:.2f} | {r['min_fde']:.2f}" if "min_ade" in r else "– | –"
        lines.append(
            f"| {m} | {r['mean_abs_ex']:.2f} | {r['max_abs_ex']:.2f} | {r['mean_abs_ey']:.2f} | "
            f"{r['max_abs_ey']:.2f} | {rmse} | {r['ade']:.2f} | {r['fde']:.2f} | {mins} | "
            f"{_pct(r['miss_rate'])} | {_pct(r['collision_points'])} / "
            f"{_pct(r['collision_trajectories'])} | {r['plan_ms_median']:.1f} / "
            f"{r['plan_ms_p95']:.1f} | {_pct(r['failure_rate'])} |"
        )
    return "\n".join(lines)


def verdict(rows: dict[str, dict[str, Any]], methods: list[str]) -> list[str]:
    """Plain sentences, for each OctoPath decoding: is its RMSE below each other method's, and
    its collision rate no higher than hybrid A*'s?"""
    out = []
    for name in [m for m in methods if m.startswith("OctoPath")]:
        o = rows[name]
        worse = [
            m for m in methods if not m.startswith("OctoPath") and o["rmse"] >= rows[m]["rmse"]
        ]
        if worse:
            others = ", ".join(f"{m}'s ({rows[m]['rmse']:.2f} m)" for m in worse)
            out.append(f"{name}'s RMSE ({o['rmse']:.2f} m) is NOT below {others}.")
        else:
            out.append(f"{name}'s RMSE ({o['rmse']:.2f} m) is below every baseline's.")
        a, b = o["collision_points"], rows["Hybrid A*"]["collision_points"]
        if np.isfinite(a) and np.isfinite(b):
            out.append(
                f"{name}'s collision rate ({_pct(a)} of points) is "
                f"{'no higher than' if a <= b else 'HIGHER than'} hybrid A*'s ({_pct(b)})."
            )
    return out


def plot_horizon(per_setting: dict[str, dict[str, Any]], methods: list[str], path: Path) -> None:
    """Point error against horizon step, mean ± standard deviation, one panel per setting."""
    plt = _plt()
    names = list(per_setting)
    fig, axes = plt.subplots(1, len(names), figsize=(5 * len(names), 3.8), squeeze=False)
    for ax, s in zip(axes[0], names):
        for m in methods:
            r = per_setting[s][m]
            mean, std = np.asarray(r["step_mean"]), np.asarray(r["step_std"])
            k = np.arange(1, len(mean) + 1)
            ax.plot(k, mean, label=m, color=COLORS.get(m))
            ax.fill_between(k, mean - std, mean + std, alpha=0.12, color=COLORS.get(m))
        ax.set_title(s)
        ax.set_xlabel("horizon step k")
        ax.set_ylabel("point error (m)")
        ax.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=7)
    _save(fig, path)


def plot_learning(trained: dict[str, Any], path: Path) -> None:
    """OctoPath's training and validation NLL, the regression's validation RMSE and the
    heat-map CNN's losses, per epoch."""
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.6))
    h = trained["octopath"]["history"]
    axes[0].plot([e["epoch"] for e in h], [e["train_nll"] for e in h], label="train NLL")
    axes[0].plot([e["epoch"] for e in h], [e["val_nll"] for e in h], label="validation NLL")
    axes[0].set_title("OctoPath")
    axes[0].set_yscale("log")  # the first epoch's NLL would flatten the rest
    h = trained["regression"]["history"]
    axes[1].plot([e["epoch"] for e in h], [e["val_rmse"] for e in h], label="validation RMSE (m)")
    axes[1].set_title("Regression")
    h = trained["heatmap"]["history"]
    for key in sorted({k for e in h for k in e if k != "epoch" and "loss" in k}):
        axes[2].plot([e["epoch"] for e in h], [e[key] for e in h], label=key)
    axes[2].set_title("Neural RRT* heat map")
    for ax in axes:
        ax.set_xlabel("epoch")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    _save(fig, path)


def plot_ablation(rows: list[dict[str, Any]], path: Path) -> None:
    """Test RMSE and training time per ablation variant."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(max(6, 1.3 * len(rows)), 3.8))
    x = np.arange(len(rows))
    ax.bar(x, [r["test_rmse"] for r in rows], color="tab:red", alpha=0.7)
    ax.set_xticks(x, [r["variant"] for r in rows], rotation=30, ha="right", fontsize=7)
    ax.set_ylabel("test RMSE (m)")
    t = ax.twinx()
    t.plot(x, [r["train_seconds"] for r in rows], "ko-", label="training time")
    t.set_ylabel("training time (s)")
    ax.set_title("Ablation (same epochs for every variant)")
    _save(fig, path)


def plot_trajectories(
    ev: dict[str, Any], methods: list[str], lo: int, hi: int, count: int, title: str, path: Path
) -> None:
    """A few samples: the latest window (occupied dark, free light, unknown grey), the route,
    the driven future and every method's points, in the ego frame."""
    plt = _plt()
    grid = ev["grid"]
    picks = np.unique(np.linspace(lo, hi - 1, count).round().astype(int)) if hi > lo else []
    fig, axes = plt.subplots(
        1, max(len(picks), 1), figsize=(4.2 * max(len(picks), 1), 4.6), squeeze=False
    )
    extent = (
        grid.y_min + grid.cols * grid.cell,
        grid.y_min,
        grid.x_min,
        grid.x_min + grid.rows * grid.cell,
    )
    for ax, j in zip(axes[0], picks):
        w = ev["windows"][j]
        img = np.where(w > 0, 0.1, np.where(w < 0, 0.95, 0.7))
        ax.imshow(img, cmap="gray", vmin=0, vmax=1, extent=extent)
        r = ev["route"][j]
        ax.plot(r[:, 1], r[:, 0], "--", color="tab:cyan", lw=1, label="route")
        t = ev["truth"][j]
        ax.plot(t[:, 1], t[:, 0], "k-o", ms=3, lw=2, label="driven")
        for m in methods:
            p = ev["outputs"][m].points[j]
            ax.plot(p[:, 1], p[:, 0], "-o", ms=2, lw=1, color=COLORS.get(m), label=m)
        ax.plot(0, 0, "k^", ms=8)
        ax.set_xlim(extent[0], extent[1])
        ax.set_ylim(extent[2], extent[3])
        ax.set_xlabel("y (m, left)")
        ax.set_ylabel("x (m, forward)")
        ax.set_title(f"{ev['recording'][j]} t={ev['t'][j]:.1f} s", fontsize=8)
    axes[0][0].legend(fontsize=6, loc="lower left")
    fig.suptitle(title)
    _save(fig, path)


def closed_loop_table(rows: dict[str, dict[str, Any]], methods: list[str]) -> str:
    """The closed-loop table of one setting (markdown)."""
    head = ("| method | drives | success | collisions / km | drives with a collision | "
            "progress (m) | progress (% expert) | route dev. (m) | min clearance (m) | "
            "RMS jerk (m/s³) | plan ms (median / p95) | deadline misses |")  # fmt: skip
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for m in methods:
        if m not in rows:
            continue
        r = rows[m]
        ms = (f"{r['plan_ms_median']:.1f} / {r['plan_ms_p95']:.1f}"
              if np.isfinite(r["plan_ms_median"]) else "–")  # fmt: skip
        misses = f"{r['deadline_misses']} / {r['planning_cycles']}" if r["planning_cycles"] else "–"
        lines.append(
            f"| {m} | {r['drives']} | {_pct(r['success_rate'])} | {r['collisions_per_km']:.1f} | "
            f"{_pct(r['collided_share'])} | {r['progress']:.1f} | {r['progress_pct']:.0f} % | "
            f"{r['mean_route_deviation']:.2f} | {r['min_clearance']:.2f} | {r['rms_jerk']:.2f} | "
            f"{ms} | {misses} |"
        )
    return "\n".join(lines)


def closed_loop_verdict(rows: dict[str, dict[str, Any]]) -> list[str]:
    """Plain sentences: does OctoPath drive at least as well as hybrid A* and the regression
    (the issue's bar: success rate at least theirs, collisions per km at most hybrid A*'s)."""
    out = []
    for m in ("OctoPath", "OctoPath masked"):
        if m not in rows:
            continue
        o = rows[m]
        for b in ("Hybrid A*", "Regression"):
            if b not in rows:
                continue
            ok = o["success_rate"] >= rows[b]["success_rate"]
            out.append(
                f"{m}'s success rate {_pct(o['success_rate'])} is "
                f"{'at least' if ok else 'below'} {b}'s ({_pct(rows[b]['success_rate'])})."
            )
        if "Hybrid A*" in rows:
            h = rows["Hybrid A*"]["collisions_per_km"]
            ok = o["collisions_per_km"] <= h
            out.append(
                f"{m}'s collisions per km ({o['collisions_per_km']:.1f}) are "
                f"{'no higher than' if ok else 'higher than'} hybrid A*'s ({h:.1f})."
            )
    return out


def plot_closed_loop(closed: dict[str, Any], setting: str, path: Path) -> None:
    """Top views of the closed-loop drives of one setting: the scene, the route and every
    method's driven path, one panel per drive."""
    from octopath.sim import draw_scene

    plt = _plt()
    names = list(dict.fromkeys(r["drive"] for r in closed["drives"] if r["setting"] == setting))
    if not names:
        return
    fig, axes = plt.subplots(1, len(names), figsize=(7 * len(names), 6), dpi=100, squeeze=False)
    for ax, name in zip(axes[0], names):
        scene = closed["scenes"][name]
        draw_scene(ax, scene)
        route = scene["route"]
        ax.plot(route[:, 0], route[:, 1], "--", color="tab:blue", lw=0.8, label="route")
        for m in closed["methods"]:
            xy = closed["paths"].get((m, name))
            if xy is None:
                continue
            ax.plot(xy[:, 0], xy[:, 1], color=COLORS.get(m, "k"), lw=1.8 if m == "Expert" else 1.2,
                    label=m, alpha=0.9)  # fmt: skip
        ax.set_title(name, fontsize=9)
        ax.legend(fontsize=7, loc="upper right")
    _save(fig, path)


def write(
    folder: Path,
    cfg: Any,
    drives: list[Any],
    manifest: dict[str, Any],
    sim: dict[str, Any],
    trained: dict[str, Any],
    ev: dict[str, Any],
    ablation: list[dict[str, Any]],
    stages: dict[str, float],
    closed: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Writes the report into ``folder``; returns everything in ``results.json``. ``closed``
    is the closed-loop stage's output (:func:`octopath.evaluate.closed_loop.run`)."""
    from octopath.evaluate.closed_loop import summarise

    folder.mkdir(parents=True, exist_ok=True)
    methods = list(METHODS)
    groups = ev["groups"]
    settings: dict[str, tuple[int, int]] = {}
    for key, (lo, hi) in groups.items():
        s = key.split("/")[0]
        a, b = settings.get(s, (lo, hi))
        settings[s] = (min(a, lo), max(b, hi))  # groups of a setting are contiguous
    per_setting = {
        s: method_metrics(ev, methods, lo, hi, cfg.seed) for s, (lo, hi) in settings.items()
    }
    per_group = {g: method_metrics(ev, methods, lo, hi, cfg.seed) for g, (lo, hi) in groups.items()}
    plot_horizon(per_setting, methods, folder / "error_vs_horizon.png")
    plot_learning(trained, folder / "learning_curves.png")
    if ablation:
        plot_ablation(ablation, folder / "ablation.png")
    for s, (lo, hi) in settings.items():
        plot_trajectories(
            ev,
            methods,
            lo,
            hi,
            cfg.plot_samples,
            s,
            folder / f"trajectories_{s.replace('/', '_')}.png",
        )
    lines = ["# OctoPath evaluation", ""]
    lines += [
        f"{len(drives)} simulated drives of {cfg.duration:g} s "
        f"({sum(d.group == 'train' for d in drives)} for training and validation, the rest "
        f"held out); dataset samples {manifest['samples']}; the expert's own contacts "
        f"while recording: {sim.get('expert_collisions', 'n/a')} (in the episodes "
        f"recorded by this run). Configuration: `../config.json`; every figure: "
        f"`results.json`.",
        "",
    ]
    lines += [
        "Errors are in the ego frame at the sample time over τo points (e_x forward, e_y "
        "lateral; `octopath.evaluate.metrics`). Collisions: share of trajectory points "
        "(and of trajectories with any point) whose footprint overlaps the ground-truth "
        "scene at that point's time. 'No plan': the planner found none and the robot "
        "stays (its points are the origin).",
        "",
    ]
    closed_summary: dict[str, Any] = {}
    if closed is not None:
        closed_summary = summarise(closed["drives"], closed["methods"])
        lines += [
            "# Closed loop: every method drives",
            "",
            "Held-out episodes driven again in the simulator's drive mode with the same seed "
            "(scene, moving actors, noisy odometry and EKF), each method in an "
            "`octopath.LocalPlanner` with the same `TrackingController`; the expert's own "
            "drive is the reference row. Success: no collision and no stall (progress at "
            "least half the expert's). Planning latency is one cycle: scan insert, window "
            "and inference; a deadline miss is a cycle longer than the 100 ms LiDAR period. "
            "(`octopath.closed_loop`.)",
            "",
        ]
        for s, rows in closed_summary.items():
            lines += [f"## {s}: closed loop", "", closed_loop_table(rows, closed["methods"]), ""]
            lines += [f"- {v}" for v in closed_loop_verdict(rows)] + [""]
            plot_closed_loop(closed, s, folder / f"closed_loop_{s}.png")
            lines += [f"![closed-loop drives](closed_loop_{s}.png)", ""]
        lines += ["# Open loop: predictions against the driven trajectory (Table 1)", ""]
    summary_rows = []
    for s, rows in per_setting.items():
        lo, hi = settings[s]
        lines += [f"## {s} ({hi - lo} test samples)", "", table(rows, methods), ""]
        drv = rows["_driven"]["collision_points"]
        lines += [
            f"The driven (expert) trajectory itself: {_pct(drv)} of points in collision "
            "by the same check.",
            "",
        ]
        lines += [f"- {v}" for v in verdict(rows, methods)] + [""]
        for g, grows in per_group.items():
            if g.split("/")[0] == s and len(per_group) > len(per_setting):
                a, b = groups[g]
                lines += [
                    f"RMSE on {g} ({b - a} samples): "
                    + ", ".join(f"{m} {grows[m]['rmse']:.2f}" for m in methods),
                    "",
                ]
        summary_rows.append((s, rows))
        lines += [f"![trajectories](trajectories_{s.replace('/', '_')}.png)", ""]
    lines += ["## Error against horizon", "", "![error vs horizon](error_vs_horizon.png)", ""]
    lines += ["## Learning curves", "", "![learning curves](learning_curves.png)", ""]
    for name in ("octopath", "regression", "heatmap"):
        t = trained[name]
        lines.append(f"- {name}: {len(t['history'])} epochs in {t['seconds']:.0f} s")
    lines.append("")
    if ablation:
        lines += [
            "## Ablation (§5.4)",
            "",
            "| variant | resolution (m) | layers | units | cell | epochs | parameters | "
            "test RMSE (m) | test NLL | training time (s) |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in ablation:
            lines.append(
                f"| {r['variant']} | {r['resolution']:g} | {r.get('layers', 1)} | "
                f"{r.get('hidden', 256)} | {r.get('cell', 'lstm')} | {r['epochs']} | "
                f"{r['parameters']:,} | {r['test_rmse']:.3f} | {r['test_nll']:.3f} | "
                f"{r['train_seconds']:.0f} |"
            )
        lines += ["", "![ablation](ablation.png)", ""]
    lines += ["## Wall time per stage", "", "| stage | seconds |", "|---|---|"]
    lines += [f"| {k} | {v:.0f} |" for k, v in stages.items()] + [""]
    write_atomic(folder / "report.md", "\n".join(lines) + "\n")
    results = {
        "per_setting": per_setting,
        "per_group": per_group,
        "ablation": ablation,
        "training": {k: {kk: vv for kk, vv in v.items()} for k, v in trained.items()},
        "stages_seconds": stages,
        "simulation": sim,
        "dataset": manifest,
        "samples": {g: b - a for g, (a, b) in groups.items()},
        "closed_loop": closed_summary,
        "closed_loop_drives": [] if closed is None else closed["drives"],
    }
    write_atomic(folder / "results.json", json.dumps(results, indent=2, default=float) + "\n")
    return results


def summary_table(results: dict[str, Any]) -> str:
    """The short table the demo prints: RMSE, ADE and collisions per setting and method."""

    lines = [
        f"{'setting':<10} {'method':<16} {'RMSE':>6} {'ADE':>6} {'FDE':>6} {'coll.':>7} {'ms':>7}"
    ]
    for s, rows in results["per_setting"].items():
        for m in METHODS:
            r = rows[m]
            c = r["collision_points"]
            cs = "n/a" if not np.isfinite(c) else f"{100 * c:.1f}%"
            lines.append(
                f"{s:<10} {m:<16} {r['rmse']:>6.2f} {r['ade']:>6.2f} {r['fde']:>6.2f} "
                f"{cs:>7} {r['plan_ms_median']:>7.1f}"
            )
    return "\n".join(lines)
