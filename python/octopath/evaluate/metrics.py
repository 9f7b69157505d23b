"""Trajectory errors against the driven trajectory, in the ego frame at the sample time.

For a prediction ``p`` and the driven future ``y`` (both ``(τo, 2)``, metres, ego frame at t:
x forward, y left), the error of point k is ``e_k = p_k − y_k``; ``e_x`` is its forward
component and ``e_y`` its lateral one. Over a set of samples:

* ``mean_abs_ex``, ``max_abs_ex``, ``mean_abs_ey``, ``max_abs_ey`` — the paper's Table 1 columns
  (mean and max of ``|e_x|`` and ``|e_y|`` over every point of every sample);
* ``rmse = sqrt(mean(e_x² + e_y²))`` over every point. Since ``mean(e²) ≥ mean(|e|)²``,
  ``rmse ≥ sqrt(mean_abs_ex² + mean_abs_ey²)`` always;
* ``ade`` (mean point distance), ``fde`` (mean distance of the last point);
* ``min_ade``, ``min_fde`` over the hypotheses of a beam (nuScenes' minADE_k / minFDE_k);
* ``miss_rate``: share of samples whose largest point distance is ≥ 2 m (Argoverse);
* per horizon step: mean and standard deviation of the point distance (the paper's error
  figure).
Every mean comes with a bootstrap 95 % confidence interval over samples (seeded).
"""

from __future__ import annotations

import numpy as np


def errors(pred: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """``pred − truth`` for ``(N, τo, 2)`` arrays, checked."""
    pred, truth = np.asarray(pred, np.float64), np.asarray(truth, np.float64)
    if pred.shape != truth.shape or pred.ndim != 3 or pred.shape[-1] != 2:
        raise ValueError(
            f"predictions {pred.shape} and truth {truth.shape} must both be (N, τo, 2)"
        )
    return pred - truth


def bootstrap_ci(per_sample: np.ndarray, seed: int = 0, rounds: int = 1000) -> tuple[float, float]:
    """95 % bootstrap interval of the mean of ``per_sample``."""
    x = np.asarray(per_sample, np.float64)
    if len(x) == 0:
        return (float("nan"), float("nan"))
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, len(x), (rounds, len(x)))].mean(axis=1)
    return float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))


def trajectory_metrics(pred: np.ndarray, truth: np.ndarray, hypotheses: np.ndarray | None = None,
                       seed: int = 0) -> dict[str, float | list[float]]:  # fmt: skip
    """Every metric of the module docs; ``hypotheses`` ``(N, K, τo, 2)`` adds min-over-K ones."""
    e = errors(pred, truth)
    dist = np.hypot(e[..., 0], e[..., 1])  # (N, τo)
    out: dict[str, float | list[float]] = {
        "samples": float(len(e)),
        "mean_abs_ex": float(np.abs(e[..., 0]).mean()),
        "max_abs_ex": float(np.abs(e[..., 0]).max(initial=0.0)),
        "mean_abs_ey": float(np.abs(e[..., 1]).mean()),
        "max_abs_ey": float(np.abs(e[..., 1]).max(initial=0.0)),
        "rmse": float(np.sqrt((e**2).sum(-1).mean())),
        "ade": float(dist.mean()),
        "fde": float(dist[:, -1].mean()),
        "miss_rate": float((dist.max(axis=1) >= 2.0).mean()),
        "step_mean": dist.mean(axis=0).tolist(),
        "step_std": dist.std(axis=0).tolist(),
    }
    out["ade_ci"] = list(bootstrap_ci(dist.mean(axis=1), seed))
    out["fde_ci"] = list(bootstrap_ci(dist[:, -1], seed))
    out["rmse_ci"] = [float(np.sqrt(v)) for v in bootstrap_ci((e**2).sum(-1).mean(axis=1), seed)]
    if hypotheses is not None:
        h = np.asarray(hypotheses, np.float64)
        if h.ndim != 4 or h.shape[0] != e.shape[0] or h.shape[2:] != e.shape[1:]:
            raise ValueError(f"hypotheses must be (N, K, τo, 2), got {h.shape}")
        hd = np.linalg.norm(h - np.asarray(truth, np.float64)[:, None], axis=-1)  # (N, K, τo)
        out["min_ade"] = float(hd.mean(axis=2).min(axis=1).mean())
        out["min_fde"] = float(hd[:, :, -1].min(axis=1).mean())
    return out
