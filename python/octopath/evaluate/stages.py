"""Reusing a run folder: what each stage of :func:`octopath.evaluate.experiment.run` reads and
keeps (:data:`STAGES`), which stages a changed config makes stale (:func:`stale_stages`), and
clearing what they kept (:func:`clear_stages`). Configs are compared in their plain form
(:meth:`~octopath.evaluate.config.ExperimentConfig.to_dict`)."""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class Stage:
    """What one stage of :func:`octopath.evaluate.experiment.run` reads and writes, for
    reusing a run folder (:func:`stale_stages`)."""

    keys: tuple[str, ...]
    """Top-level config keys it reads."""
    needs: tuple[str, ...] = ()
    """Stages whose outputs it reads."""
    outputs: tuple[str, ...] = ()
    """Glob patterns, under the run folder, of what it keeps between runs."""


STAGES: dict[str, Stage] = {
    "simulate": Stage(
        ("settings", "seed", "duration", "azimuth_step", "perturb"), (), ("recordings",)
    ),
    "dataset": Stage(("dataset", "recordings"), ("simulate",), ("dataset", "dataset-*")),
    "octopath": Stage(("octopath",), ("dataset",), ("models/octopath",)),
    "regression": Stage(("regression",), ("dataset",), ("models/regression",)),
    "heatmap": Stage(("heatmap",), ("dataset",), ("models/heatmap",)),
    "export": Stage(("beam_width",), ("octopath",), ("models/octopath/onnx",)),
    "evaluate": Stage(
        ("hybrid_astar", "rrt", "max_test_samples", "beam_width"),
        ("export", "regression", "heatmap"),
    ),
    "closed_loop": Stage(
        ("closed_loop", "beam_width", "hybrid_astar", "rrt"),
        ("export", "regression", "heatmap"),
        ("closed_loop",),
    ),
    "ablation": Stage(("ablation", "octopath"), ("dataset",), ("ablation",)),
    "report": Stage(("plot_samples",), ("evaluate", "closed_loop", "ablation")),
}
"""Every stage in run order (a stage's ``needs`` come before it). Stages without outputs are
redone on every run. A key that no stage lists cannot change in a reused folder."""

IGNORED_KEYS = ("workers",)
"""Keys that change how a run works, not what it computes."""


def stale_stages(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    """The stages to redo when a run folder made with config ``old`` is run with ``new``
    (plain dicts, as in ``config.json``): those reading a changed key and those that need a
    stale stage. Raises ``ValueError`` when the recordings would change (the folder cannot be
    reused) or when a key no stage lists changed."""
    changed = {k for k in set(old) | set(new) if old.get(k) != new.get(k)} - set(IGNORED_KEYS)
    unlisted = sorted(changed - {k for s in STAGES.values() for k in s.keys})
    if unlisted:
        raise ValueError(f"config.{unlisted[0]} differs from the run in this folder and "
                         "no stage can redo it; use a new folder")  # fmt: skip
    stale: list[str] = []
    for name, stage in STAGES.items():
        if changed & set(stage.keys) or set(stage.needs) & set(stale):
            stale.append(name)
    if "simulate" in stale:
        key = sorted(changed & set(STAGES["simulate"].keys))[0]
        raise ValueError(f"config.{key} differs from the run in this folder, and the "
                         "recordings depend on it; use a new folder")  # fmt: skip
    return stale


def clear_stages(root: str | os.PathLike[str], stages: list[str]) -> None:
    """Removes what ``stages`` keep in the run folder ``root``, so the run redoes them."""
    root = Path(root)
    for name in stages:
        for pattern in STAGES[name].outputs:
            for path in sorted(root.glob(pattern)):
                if path.is_dir():
                    shutil.rmtree(path)
                else:
                    path.unlink()
