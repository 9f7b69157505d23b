"""The one synthetic street scan (:mod:`octopath.scans`): every beam ends on a surface of the
street it describes, and the old name still gives it."""

from __future__ import annotations

import numpy as np
import pytest

from octopath.scans import ELEVATIONS, street_scan, write_scan


def test_every_beam_ends_on_the_street():
    origin = np.array([1.0, -0.5, 1.8])
    pts = street_scan(seed=4, azimuths=720, origin=tuple(origin), noise=0.0).astype(np.float64)
    assert len(pts) == len(ELEVATIONS) * 720  # the ring wall catches what nothing else does
    rel = pts - origin
    tol = 2e-3 * np.linalg.norm(rel, axis=1)  # float32 end points
    ground = np.abs(pts[:, 2]) < tol
    fronts = (np.abs(np.abs(pts[:, 1]) - 12.0) < tol) & (pts[:, 2] < 15.0)
    ring = np.abs(np.hypot(rel[:, 0], rel[:, 1]) - 40.0) < tol
    kerb = (np.abs(pts[:, 1]) > 4.0 - 0.9 - tol) & (np.abs(pts[:, 1]) < 5.5 + 0.9 + tol)
    cars = kerb & (pts[:, 2] <= 1.5 + tol) & (np.abs(pts[:, 0]) <= 42.2 + tol)
    assert np.all(ground | fronts | ring | cars)
    assert ground.any() and fronts.any() and ring.any() and (cars & ~ground).any()
    # nothing ends beyond the first surface along its beam: no point behind a front
    assert np.all(np.abs(pts[:, 1]) <= 12.0 + tol)


def test_seeded_and_written_as_raw_triples(tmp_path):
    a, b = street_scan(seed=1, azimuths=300), street_scan(seed=1, azimuths=300)
    assert a.dtype == np.float32 and np.array_equal(a, b)
    assert not np.array_equal(a, street_scan(seed=2, azimuths=300))
    write_scan(tmp_path / "scan.bin", a)
    back = np.fromfile(tmp_path / "scan.bin", dtype="<f4").reshape(-1, 3)
    assert np.array_equal(back, a)


def test_the_old_name_still_gives_the_scan():
    from octopath.latency import synthetic_scan

    with pytest.warns(DeprecationWarning, match="octopath.scans.street_scan"):
        old = synthetic_scan(azimuths=200, height=2.0)
    assert np.array_equal(old, street_scan(azimuths=200, origin=(0.0, 0.0, 2.0)))
