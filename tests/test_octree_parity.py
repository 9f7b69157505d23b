"""The octree against OctoMap 1.10 itself (``octomap-python``): same scans, same tree.

Equal node and leaf counts, the same class (occupied / free / unknown) for every OctoMap leaf
and for a large random sample of points, and ``.bt`` / ``.ot`` files read both ways.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import octopath as op
from octopath.data import read_pcd
from octopath.scans import street_scan

from .scans import random_scan, sphere_scan

octomap = pytest.importorskip("octomap")


def build(scans, resolution, max_range=-1.0, discretize=False, threads=1):
    ours = op.Octree(resolution, threads=threads)
    theirs = octomap.OcTree(resolution)
    for points, origin in scans:
        ours.insert_point_cloud(points, origin, max_range=max_range, discretize=discretize)
        theirs.insertPointCloud(points.astype(np.float64), np.asarray(origin, np.float64),
                                maxrange=max_range, discretize=discretize)  # fmt: skip
    return ours, theirs


def assert_same_tree(ours, theirs, sample_extent: float, seed: int = 0):
    assert ours.num_nodes() == theirs.size()
    assert ours.num_leaves() == theirs.getNumLeafNodes()
    occupied, free = theirs.extractPointCloud()
    assert np.all(ours.classify(occupied.astype(np.float32)) == 1)
    assert np.all(ours.classify(free.astype(np.float32)) == 0)
    rng = np.random.default_rng(seed)
    sample = rng.uniform(-sample_extent, sample_extent, (200_000, 3)).astype(np.float32)
    np.testing.assert_array_equal(
        ours.classify(sample), theirs.getLabels(sample.astype(np.float64))
    )


def street(seed: int, azimuths: int):
    return lambda: [(street_scan(seed, azimuths), (0.0, 0.0, 1.8))]


CASES = {
    "street 0.2 m": (street(0, 900), 0.2, -1.0, False),
    "street 0.1 m, max_range 20": (street(1, 900), 0.1, 20.0, False),
    "street 0.1 m, discretize": (street(2, 600), 0.1, -1.0, True),
    "random ranges 0.2 m": (lambda: [(random_scan(3, 8000), (0.0, 0.0, 0.0))], 0.2, -1.0, False),
    "random ranges, max_range 15, discretize": (
        lambda: [(random_scan(4, 10_000), (0.0, 0.0, 0.0))], 0.2, 15.0, True),
    "sphere 0.05 m": (lambda: [(sphere_scan(5, 10_000, 2.0), (0.3, -0.2, 0.1))], 0.05, -1.0, False),
    "moving sequence 0.2 m": (lambda: [(street_scan(6 + k, 600, (2.0 * k, 0.3 * k, 1.8)),
                                        (2.0 * k, 0.3 * k, 1.8)) for k in range(4)],
                              0.2, -1.0, False),
}  # fmt: skip


@pytest.mark.parametrize("name", list(CASES))
def test_same_tree_as_octomap(name):
    make, res, max_range, discretize = CASES[name]
    ours, theirs = build(make(), res, max_range, discretize)
    assert_same_tree(ours, theirs, 30.0)


def same_ot_bytes(ours, theirs, tmp_path: Path) -> bool:
    """Every node's log-odds to the float and the tree's shape, via OctoMap's ``.ot`` format."""
    ours.write_ot(tmp_path / "ours.ot")
    theirs.write(str(tmp_path / "theirs.ot").encode())
    return (tmp_path / "ours.ot").read_bytes() == (tmp_path / "theirs.ot").read_bytes()


def test_thread_counts_and_saturated_cells_match_octomap(tmp_path: Path):
    # The same scan again and again: free cells reach the lower clamp after 5 misses and hits
    # the upper one after 5 hits, so later inserts run the skip-if-clamped path (OctoMap's
    # early abort), inside pruned leaves too; a last, shifted scan partly un-saturates them.
    scans = [(street_scan(7, 300), (0.0, 0.0, 1.8))] * 7
    scans.append((street_scan(8, 300) + 0.3, (0.3, 0.3, 2.1)))
    ours = {threads: op.Octree(0.2, threads=threads) for threads in (1, 2, 4)}
    theirs = octomap.OcTree(0.2)
    for k, (points, origin) in enumerate(scans):
        for tree in ours.values():
            tree.insert_point_cloud(points, origin, max_range=15.0)
        theirs.insertPointCloud(points.astype(np.float64), np.asarray(origin, np.float64),
                                maxrange=15.0)  # fmt: skip
        if k in (6, 7):
            for tree in ours.values():
                assert tree.num_nodes() == theirs.size()
                assert same_ot_bytes(tree, theirs, tmp_path)


def test_real_pandar_revolution_at_10cm(pandar_pcd: Path):
    points = read_pcd(pandar_pcd).xyz()
    ours, theirs = build([(points, (0.0, 0.0, 0.0))], 0.1)
    assert_same_tree(ours, theirs, 20.0)


def test_files_are_read_both_ways_and_bt_bytes_match(tmp_path: Path, pandar_pcd: Path):
    points = read_pcd(pandar_pcd).xyz()
    ours, theirs = build([(points, (0.0, 0.0, 0.0))], 0.1)
    probe = np.random.default_rng(1).uniform(-20, 20, (100_000, 3)).astype(np.float32)

    # .ot: full log-odds; written here, read by OctoMap, and the other way.
    ours.write_ot(tmp_path / "ours.ot")
    theirs.write(str(tmp_path / "theirs.ot").encode())
    assert (tmp_path / "ours.ot").read_bytes() == (tmp_path / "theirs.ot").read_bytes()
    from_ours = octomap.OcTree.read(str(tmp_path / "ours.ot").encode())
    assert from_ours.size() == ours.num_nodes()
    np.testing.assert_array_equal(
        from_ours.getLabels(probe.astype(np.float64)), ours.classify(probe)
    )
    from_theirs = op.Octree.read_ot(tmp_path / "theirs.ot")
    np.testing.assert_array_equal(from_theirs.log_odds(probe), ours.log_odds(probe))

    # .bt: max-likelihood and pruned. Ours does not change our tree; OctoMap's does.
    before = ours.num_nodes()
    ours.write_bt(tmp_path / "ours.bt")
    assert ours.num_nodes() == before
    theirs.writeBinary(str(tmp_path / "theirs.bt").encode())
    assert (tmp_path / "ours.bt").read_bytes() == (tmp_path / "theirs.bt").read_bytes()
    ml = octomap.OcTree(0.1)
    assert ml.readBinary(str(tmp_path / "ours.bt").encode())
    back = op.Octree.read_bt(tmp_path / "theirs.bt")
    assert back.num_nodes() == ml.size()
    np.testing.assert_array_equal(back.classify(probe), ml.getLabels(probe.astype(np.float64)))


def octomap_clear_outside(tree, lo_key, hi_key) -> int:
    """Truth for ``clear_outside``: OctoMap's ``deleteNode`` on every leaf cube outside the key
    box (a cube crossing it is split into octants first), then ``updateInnerOccupancy``."""
    res = tree.getResolution()
    lo, hi = [int(v) for v in lo_key], [int(v) for v in hi_key]
    out = []

    def split(corner, span, depth):
        if any(corner[a] > hi[a] or corner[a] + span - 1 < lo[a] for a in range(3)):
            out.append((np.array([(c - 32768 + span / 2) * res for c in corner]), depth))
        elif not all(corner[a] >= lo[a] and corner[a] + span - 1 <= hi[a] for a in range(3)):
            h = span // 2
            for i in range(8):
                split([corner[a] + h * ((i >> a) & 1) for a in range(3)], h, depth + 1)

    for leaf in tree.begin_leafs():
        depth, key = leaf.getDepth(), leaf.getKey()
        span = 1 << (16 - depth)
        split([key[a] // span * span for a in range(3)], span, depth)
    for centre, depth in out:
        tree.deleteNode(centre, depth)
    tree.updateInnerOccupancy()
    return len(out)


def test_clear_outside_equals_octomap_delete_node(tmp_path: Path):
    scans = [(street_scan(20 + k, 150, (0.5 * k, 0.0, 1.8)), (0.5 * k, 0.0, 1.8)) for k in range(3)]
    ours, theirs = build(scans, 0.2, max_range=10.0)
    bbx_min = np.array([-7.3, -4.1, 0.3], np.float32).astype(np.float64)  # what Rust sees
    bbx_max = np.array([9.7, 6.25, 2.9], np.float32).astype(np.float64)
    factor = 1.0 / 0.2
    lo = np.floor(bbx_min * factor).astype(np.int64) + 32768
    hi = np.floor(bbx_max * factor).astype(np.int64) + 32768
    before = ours.memory_bytes()
    removed = ours.clear_outside(bbx_min, bbx_max)
    assert removed == octomap_clear_outside(theirs, lo, hi) > 1000
    assert ours.memory_bytes() < before
    assert_same_tree(ours, theirs, 15.0)
    ours.write_ot(tmp_path / "ours.ot")
    theirs.write(str(tmp_path / "theirs.ot").encode())
    assert (tmp_path / "ours.ot").read_bytes() == (tmp_path / "theirs.ot").read_bytes()
