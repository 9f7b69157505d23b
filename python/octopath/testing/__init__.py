"""Synthetic inputs that the tests and the benchmarks share, written independently of the code
they exercise: :mod:`~octopath.testing.drives` (seeded corridor drives as recordings) and
:mod:`~octopath.testing.recordings_v1` (recordings in the old version-1 layout). The synthetic
street scan is :mod:`octopath.scans`, which the library itself uses too."""
