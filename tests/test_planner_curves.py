"""Reeds-Shepp and Dubins lengths against OMPL's state spaces, and sampled paths against their
own closed-form ends.

OMPL (``ompl`` wheel) is the independent truth for the lengths: ``ReedsSheppStateSpace(r)`` and
``DubinsStateSpace(r)`` compute the shortest-path distance between SE(2) states. States come
from ``space.allocState()`` and are never freed (``freeState`` crashes the wheel).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from ompl import base as ob

import octopath as op

PAIRS = 3000


def random_pairs(seed: int, n: int = PAIRS, spread: float = 12.0):
    rng = np.random.default_rng(seed)
    q0 = np.column_stack([rng.uniform(-spread, spread, (n, 2)), rng.uniform(-math.pi, math.pi, n)])
    q1 = np.column_stack([rng.uniform(-spread, spread, (n, 2)), rng.uniform(-math.pi, math.pi, n)])
    # a share of near-degenerate queries: tiny offsets, pure rotations, straight lines
    k = n // 10
    q1[:k] = q0[:k] + rng.normal(0.0, 0.05, (k, 3))
    q1[k : 2 * k, :2] = q0[k : 2 * k, :2]
    q1[2 * k : 3 * k, 2] = q0[2 * k : 3 * k, 2]
    return q0, q1


def ompl_lengths(space, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    a, b = space.allocState(), space.allocState()
    out = np.empty(len(q0))
    for i, (p, q) in enumerate(zip(q0, q1)):
        a.setX(p[0])
        a.setY(p[1])
        a.setYaw(p[2])
        b.setX(q[0])
        b.setY(q[1])
        b.setYaw(q[2])
        out[i] = space.distance(a, b)
    return out


@pytest.mark.parametrize("radius", [0.5, 1.0, 4.39])
@pytest.mark.parametrize(
    ("ours", "theirs"),
    [(op.ReedsShepp, "ReedsSheppStateSpace"), (op.Dubins, "DubinsStateSpace")],
    ids=["reeds_shepp", "dubins"],
)
def test_lengths_equal_ompl(ours, theirs, radius):
    q0, q1 = random_pairs(int(radius * 100) + len(theirs))
    curve = ours(radius)
    got = curve.distances(q0, q1)
    want = ompl_lengths(getattr(ob, theirs)(radius), q0, q1)
    scale = np.maximum(want, 1e-9)
    rel = np.abs(got - want) / scale
    worst = int(np.argmax(rel))
    assert rel.max() <= 1e-6, (
        f"max relative error {rel.max():.3e} at {q0[worst]} -> {q1[worst]}: "
        f"ours {got[worst]}, OMPL {want[worst]}"
    )
    # the scalar call is the same function
    for i in range(0, PAIRS, 500):
        assert curve.distance(q0[i], q1[i]) == got[i]


@pytest.mark.parametrize("curve", [op.ReedsShepp(2.0), op.Dubins(2.0)], ids=["rs", "dubins"])
def test_sampled_paths_end_at_the_goal_and_have_the_length(curve):
    q0, q1 = random_pairs(7, n=300)
    for p, q in zip(q0, q1):
        s = curve.sample(p, q, 0.05)
        assert s.shape[1] == 3 and s.shape[0] >= 2
        np.testing.assert_allclose(s[0], p, atol=1e-12)
        np.testing.assert_allclose(s[-1, :2], q[:2], atol=1e-9)
        dth = (s[-1, 2] - q[2] + math.pi) % (2 * math.pi) - math.pi
        assert abs(dth) < 1e-9
        steps = np.hypot(*np.diff(s[:, :2], axis=0).T)
        assert steps.max() <= 0.05 + 1e-9
        d = curve.distance(p, q)
        # the polyline through the samples is a little shorter than the arcs it follows
        assert d * (1 - 1e-3) - 1e-9 <= steps.sum() <= d + 1e-9
        word, lengths = curve.path(p, q)
        assert len(word) == 2 * len(lengths)
        assert abs(np.abs(lengths).sum() - d) <= 1e-9 * max(d, 1.0)
        for letter, sign, length in zip(word[0::2], word[1::2], lengths):
            assert letter in "LSR" and (sign == "+") == (length > 0)


def test_dubins_drives_forward_and_reeds_shepp_is_never_longer():
    q0, q1 = random_pairs(11, n=500)
    rs, du = op.ReedsShepp(1.5), op.Dubins(1.5)
    assert np.all(rs.distances(q0, q1) <= du.distances(q0, q1) + 1e-9)
    for p, q in zip(q0[:50], q1[:50]):
        _, lengths = du.path(p, q)
        assert np.all(lengths > 0)
    # a pure reverse move is a straight Reeds-Shepp segment backwards
    word, lengths = rs.path((0, 0, 0), (-3.0, 0, 0))
    assert word == "S-" and lengths == pytest.approx([-3.0])


def test_batched_distances_broadcast_one_pose():
    q1 = random_pairs(3, n=50)[1]
    rs = op.ReedsShepp(1.0)
    got = rs.distances((0.0, 0.0, 0.0), q1)
    assert got.shape == (50,)
    assert got[7] == rs.distance((0, 0, 0), q1[7])


@pytest.mark.parametrize("cls", [op.ReedsShepp, op.Dubins])
def test_bad_curve_inputs(cls):
    for radius in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="radius"):
            cls(radius)
    c = cls(1.0)
    with pytest.raises(ValueError, match="q0"):
        c.distance((0.0, math.nan, 0.0), (1.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="q1"):
        c.distance((0.0, 0.0, 0.0), (1.0, 0.0))
    with pytest.raises(ValueError, match="step"):
        c.sample((0, 0, 0), (1, 1, 0), 0.0)
    with pytest.raises(ValueError, match="broadcast"):
        c.distances(np.zeros((3, 3)), np.zeros((4, 3)))
