"""Pandar40P decoding of the real capture against the independent decoder's ground truth."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import octopath as op
from octopath.data import pcap, read_pcd, rosbag
from octopath.data.pandar import bag_revolutions, pcap_revolutions


def nearest(a: np.ndarray, b: np.ndarray, cell: float = 0.05) -> np.ndarray:
    """Distance from each point of ``a`` to its nearest point of ``b`` (exact within ``cell``,
    else inf), by hashing ``b`` into a grid and searching the 27 neighbouring cells."""
    cells: dict[tuple[int, ...], list[int]] = {}
    for i, k in enumerate(map(tuple, np.floor(b / cell).astype(np.int64))):
        cells.setdefault(k, []).append(i)
    offsets = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)])
    out = np.full(len(a), np.inf)
    for n, (p, k) in enumerate(zip(a, np.floor(a / cell).astype(np.int64))):
        near = [i for o in offsets for i in cells.get(tuple(k + o), ())]
        if near:
            out[n] = np.min(np.linalg.norm(b[near] - p, axis=1))
    return out


@pytest.fixture(scope="module")
def decoded(pandar_dir: Path) -> dict:
    """The revolution completed while the bag's 4th message was read (what the ground-truth
    decoder published for it), decoded by the same reader users use."""
    messages = list(rosbag.iter_messages(pandar_dir / "bag"))
    fourth = rosbag.stamp_ns(messages[3][2].header)
    revs = list(bag_revolutions(pandar_dir / "bag", pandar_dir / "Pandar40P.csv"))
    (rev,) = [r for t, r in revs if t == fourth]
    assert rev["complete"]
    return rev


def test_matches_the_ground_truth_pcd(decoded: dict, pandar_pcd: Path):
    truth = read_pcd(pandar_pcd).xyz()
    ours = decoded["xyz"]
    assert abs(len(ours) - len(truth)) <= 0.01 * len(truth)
    d = nearest(truth, ours)
    assert d.max() <= 0.02
    assert np.mean(d <= 0.001) >= 0.99
    assert decoded["ring"].max() <= 39 and decoded["intensity"].dtype == np.uint8


def test_octree_from_decoded_equals_octree_from_ground_truth(decoded: dict, pandar_pcd: Path):
    a, b = op.Octree(0.1), op.Octree(0.1)
    a.insert_point_cloud(decoded["xyz"], (0.0, 0.0, 0.0))
    b.insert_point_cloud(read_pcd(pandar_pcd).xyz(), (0.0, 0.0, 0.0))
    assert a.num_nodes() == b.num_nodes() and a.num_leaves() == b.num_leaves()
    probe = np.random.default_rng(0).uniform(-20, 20, (300_000, 3)).astype(np.float32)
    np.testing.assert_array_equal(a.classify(probe), b.classify(probe))
    centres, _, _ = b.leaves_in_bbox((-200,) * 3, (200,) * 3)
    np.testing.assert_array_equal(a.classify(centres), b.classify(centres))


def test_pcap_of_the_bag_packets_decodes_to_the_same_points(tmp_path: Path, pandar_dir: Path):
    payloads = []
    for _, _, msg in rosbag.iter_messages(pandar_dir / "bag"):
        stamp = rosbag.stamp_ns(msg.header) * 1e-9
        payloads += [(stamp, p) for p in rosbag.pandar_packets(msg)]
    pcap.write_pcap(tmp_path / "drive.pcap", payloads)
    from_pcap = [
        r for _, r in pcap_revolutions(tmp_path / "drive.pcap", pandar_dir / "Pandar40P.csv")
    ]
    from_bag = [r for _, r in bag_revolutions(pandar_dir / "bag", pandar_dir / "Pandar40P.csv")]
    assert len(from_pcap) == len(from_bag) == 2
    for a, b in zip(from_pcap, from_bag):
        for key in ("xyz", "intensity", "time", "ring"):
            np.testing.assert_array_equal(a[key], b[key])


def test_bad_packets_are_counted_not_raised(pandar_dir: Path):
    dec = op.PandarDecoder(pandar_dir / "Pandar40P.csv")
    (_, _, msg), *_ = rosbag.iter_messages(pandar_dir / "bag")
    good = rosbag.pandar_packets(msg)
    bad = [b"", b"\x00" * 1262, good[0][:700], good[1] + b"\x00" * 10, b"\xff" * 5000]
    dec.push(bad + good[:5])
    stats = dec.stats
    assert stats["packets_rejected"] == len(bad) and stats["packets_accepted"] == 5
    assert stats["rejected"]["length"] >= 3 and stats["rejected"]["block_marker"] >= 1
    with pytest.raises(ValueError, match=r"length|bytes"):
        dec.decode_packet(good[0][:100])
    points = dec.decode_packet(good[0])
    assert points["xyz"].shape[1] == 3 and points["xyz"].dtype == np.float32


def test_bad_calibration(tmp_path: Path):
    (tmp_path / "cal.csv").write_text("Laser id,Elevation,Azimuth\n1,2,3\n")
    with pytest.raises(ValueError, match=r"cal\.csv"):
        op.PandarDecoder(tmp_path / "cal.csv")
    with pytest.raises(OSError):
        op.PandarDecoder(tmp_path / "missing.csv")
