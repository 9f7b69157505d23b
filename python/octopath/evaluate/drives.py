"""The drives of an experiment: every episode its config asks for, named, with its split and
its simulator seed."""

from __future__ import annotations

import zlib
from dataclasses import dataclass

from octopath.evaluate.config import ExperimentConfig


@dataclass(frozen=True)
class Drive:
    """One planned episode of the experiment."""

    name: str
    setting: str
    family: str
    group: str
    shape: str
    split: str
    """``train``, ``val`` or ``test`` in the dataset."""

    @property
    def seed(self) -> int:
        """A number stable across runs, from the name; :func:`episode_seed` combines it with
        the experiment's seed into the simulator seed."""
        return int(zlib.crc32(self.name.encode()))


def plan_drives(cfg: ExperimentConfig) -> list[Drive]:
    """Every episode of the config; the last training episode of each shape that has two or
    more validates (training needs at least one such shape)."""
    drives = []
    for s in cfg.settings:
        for group in ("train", "test", "heldout"):
            for shape, n in getattr(s, group).items():
                for k in range(n):
                    split = (
                        "test" if group != "train" else "val" if k == n - 1 and n > 1 else "train"
                    )
                    name = f"{s.name}-{group}-{shape}-{k}"
                    drives.append(Drive(name, s.name, s.family, group, shape, split))
    return drives


def episode_seed(cfg: ExperimentConfig, drive: Drive) -> int:
    """The simulator seed of a drive."""
    from octopath.sim import episode_seed as derive

    return derive(cfg.seed, drive.seed)
