"""Metrics and sanity baselines against hand-computed cases and properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from octopath.evaluate.baselines import constant_motion, follow_route
from octopath.evaluate.metrics import trajectory_metrics


def test_hand_computed_case():
    truth = np.zeros((2, 2, 2))
    pred = np.array([[[3.0, 4.0], [0.0, 0.0]], [[0.0, -1.0], [1.0, 0.0]]])
    m = trajectory_metrics(pred, truth)
    assert m["mean_abs_ex"] == pytest.approx((3 + 0 + 0 + 1) / 4)
    assert m["max_abs_ex"] == 3 and m["max_abs_ey"] == 4
    assert m["mean_abs_ey"] == pytest.approx((4 + 0 + 1 + 0) / 4)
    assert m["rmse"] == pytest.approx(math.sqrt((25 + 0 + 1 + 1) / 4))
    assert m["ade"] == pytest.approx((5 + 0 + 1 + 1) / 4)
    assert m["fde"] == pytest.approx((0 + 1) / 2)
    assert m["miss_rate"] == 0.5  # the first sample strays 5 m
    assert m["step_mean"] == pytest.approx([3.0, 0.5])
    hyps = np.stack([pred, truth], axis=1)  # the second hypothesis is exact
    assert trajectory_metrics(pred, truth, hyps)["min_ade"] == 0.0


@settings(max_examples=200, deadline=None)
@given(hnp.arrays(np.float64, st.tuples(st.integers(1, 20), st.integers(1, 10), st.just(2)),
                  elements=st.floats(-50, 50)))  # fmt: skip
def test_rmse_bounds_the_mean_absolute_errors(e):
    m = trajectory_metrics(e, np.zeros_like(e))
    assert m["rmse"] >= math.hypot(m["mean_abs_ex"], m["mean_abs_ey"]) - 1e-9
    assert m["rmse"] >= m["ade"] - 1e-9
    lo, hi = m["ade_ci"]
    assert lo <= m["ade"] + 1e-9 and m["ade"] <= hi + 1e-9


def test_baselines_closed_form():
    # A straight route along x, 1 m/s, 0.5 s steps: the points are 0.5 m apart.
    route = np.column_stack([np.linspace(-2, 10, 25), np.zeros(25)])[None]
    p = follow_route(route, np.array([[1.0, 0.0]]), 4, 0.5)
    np.testing.assert_allclose(p[0], [[0.5, 0], [1.0, 0], [1.5, 0], [2.0, 0]], atol=1e-12)
    # A full circle of radius v/w after 2 pi / w seconds returns to the origin.
    c = constant_motion(np.array([[0.8, 0.4]]), 8, 2 * math.pi / 0.4 / 8)
    np.testing.assert_allclose(c[0, -1], [0, 0], atol=1e-12)
    np.testing.assert_allclose(np.hypot(c[0, :, 0], c[0, :, 1] - 2.0), 2.0, atol=1e-12)
    straight = constant_motion(np.array([[2.0, 0.0]]), 3, 0.5)
    np.testing.assert_allclose(straight[0], [[1, 0], [2, 0], [3, 0]])
    with pytest.raises(ValueError):
        trajectory_metrics(np.zeros((2, 3, 2)), np.zeros((2, 4, 2)))
