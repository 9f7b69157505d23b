"""``octopath demo``: the paper's workflow (§5.1) at a small scale on the built-in simulator.

It runs the experiment of ``octopath/configs/demo.json`` (:mod:`octopath.evaluate.experiment`):
simulate drives in the three settings, build the dataset, train OctoPath, the regression and
the Neural RRT* heat map, export OctoPath to ONNX, evaluate every method on held-out scenarios,
run a short ablation, write the report — then print the summary table and where the report is.
Copy the config and scale it up for a full-size run (``octopath evaluate my.json runs/full``).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any


def run(out_dir: Path, config: str = "demo") -> dict[str, Any]:
    """Runs the demo experiment into ``out_dir`` and prints its summary; returns the results."""
    from octopath.evaluate.config import load_config
    from octopath.evaluate.experiment import run as run_experiment
    from octopath.evaluate.report import summary_table

    cfg = load_config(config)
    t0 = time.perf_counter()
    results = run_experiment(cfg, out_dir)
    print()
    print(summary_table(results))
    print(f"\nreport: {Path(out_dir) / 'report' / 'report.md'} "
          f"({time.perf_counter() - t0:.0f} s)")  # fmt: skip
    return results
