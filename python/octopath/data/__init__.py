"""Data in and out: file readers and writers, recordings and datasets."""

from __future__ import annotations

from octopath.data.pcd import PcdCloud, read_pcd, write_pcd

__all__ = ["PcdCloud", "read_pcd", "write_pcd"]
