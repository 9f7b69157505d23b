"""Shared fixtures: where the real data of ``../shared/data`` lives."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
PANDAR = REPO.parent / "shared" / "data" / "lidar" / "pandar40p"


@pytest.fixture(scope="session")
def pandar_dir() -> Path:
    """The real Hesai Pandar40P capture (bag, calibration, decoded ground truth)."""
    if not PANDAR.is_dir():
        pytest.fail(f"the real capture is missing: {PANDAR}")
    return PANDAR


@pytest.fixture(scope="session")
def pandar_pcd(pandar_dir: Path) -> Path:
    """The decoded ground-truth revolution (binary PCD, 56,762 points)."""
    return pandar_dir / "1673400149711850138.pcd"
