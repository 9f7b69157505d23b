"""Issue 15's Python cases, each named after it: bad input gets a clear error naming the field,
file or argument, and changes nothing."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from octopath.data.dataset import DatasetConfig, load_split
from octopath.data.pcd import read_pcd, write_pcd
from octopath.errors import FormatError
from octopath.grid import GridSpec

from . import bags

# -- config dataclasses ------------------------------------------------------------------------


def _configs() -> list[type]:
    from octopath.nn.model import ModelConfig
    from octopath.nn.train import TrainConfig

    return [TrainConfig, ModelConfig, DatasetConfig, GridSpec]


def _bad_values(default: object) -> list[object]:
    """Values of the wrong kind for a field whose default is ``default``."""
    nan, junk = math.nan, ["x", None, [1], {}]
    if isinstance(default, bool):
        return [1, 0, "yes", nan, *junk[1:]]
    if isinstance(default, int):
        return [2.5, 2.0, nan, True, "3", *junk[1:]]
    if isinstance(default, float):
        return [nan, math.inf, -math.inf, True, "0.5", *junk[1:]]
    if isinstance(default, tuple):
        return [(nan,) * len(default), (math.inf,) * len(default), default[:-1], "ab", 3, None]
    return []


def _field_cases() -> list[tuple[type, str, object]]:
    cases = []
    for cls in _configs():
        for f in dataclasses.fields(cls):
            default = f.default if f.default is not dataclasses.MISSING else None
            for bad in _bad_values(default):
                cases.append((cls, f.name, bad))
    return cases


def test_every_config_field_refuses_nan_and_wrong_types():
    """Every number, flag and tuple field of TrainConfig, ModelConfig, DatasetConfig and
    GridSpec refuses NaN, infinities, bools as numbers, floats as whole numbers and junk, with
    a ValueError naming the field; the defaults themselves are accepted."""
    cases = _field_cases()
    assert len(cases) > 150
    for cls, name, bad in cases:
        with pytest.raises(ValueError, match=rf"{cls.__name__}\.{name}") as info:
            cls(**{name: bad})
        assert "\n" not in str(info.value)
    for cls in _configs():
        cls()


def test_train_config_negative_epochs_is_refused():
    from octopath.nn.train import TrainConfig

    for epochs in (-1, 0):
        with pytest.raises(ValueError, match=r"TrainConfig.epochs must be >= 1"):
            TrainConfig(epochs=epochs)
    with pytest.raises(ValueError, match=r"TrainConfig.patience"):
        TrainConfig(patience=0)  # would stop before the first epoch: an untrained model
    with pytest.raises(ValueError, match=r"TrainConfig.model"):
        TrainConfig(model=[("hidden", 3)])
    for threads in (0, 2.5, "2"):
        with pytest.raises(ValueError, match=r"TrainConfig.threads"):
            TrainConfig(threads=threads)
    assert TrainConfig(threads=None).threads is None


def test_dataset_config_nan_split_is_refused():
    with pytest.raises(ValueError, match=r"DatasetConfig.splits\[0\] must be finite"):
        DatasetConfig(splits=(math.nan, 0.5, 0.5))
    with pytest.raises(ValueError, match=r"DatasetConfig.splits must be non-negative"):
        DatasetConfig(splits=(1.2, -0.1, -0.1))
    with pytest.raises(ValueError, match=r"DatasetConfig.grid must be a GridSpec"):
        DatasetConfig(grid={"rows": 3})


def test_grid_spec_fractional_rows_is_refused():
    with pytest.raises(ValueError, match=r"GridSpec.rows must be a whole number, got 2.5"):
        GridSpec(rows=2.5)
    with pytest.raises(ValueError, match=r"GridSpec.cell must be > 0"):
        GridSpec(cell=0.0)


def test_config_numbers_become_plain_python_values():
    """NumPy scalars are accepted and stored as int/float, so metadata stays JSON."""
    g = GridSpec(cell=np.float32(0.5), rows=np.int64(8), cols=np.int32(8))
    assert type(g.rows) is int and type(g.cell) is float
    d = DatasetConfig(grid=g, splits=[0.5, 0.25, 0.25], z_band=np.array([0.1, 1.0]))
    assert d.splits == (0.5, 0.25, 0.25) and d.z_band == (0.1, 1.0)
    assert DatasetConfig.from_dict(json.loads(json.dumps(d.to_dict()))) == d


def test_load_split_unknown_name_is_refused(tmp_path: Path):
    with pytest.raises(ValueError, match=r"split must be one of .*'nope'"):
        load_split(tmp_path, "nope")


# -- ASCII PCD ---------------------------------------------------------------------------------


def _ascii_pcd(path: Path, kind: str, size: int, value: str) -> Path:
    path.write_text(
        f"VERSION 0.7\nFIELDS x v\nSIZE 4 {size}\nTYPE F {kind}\nCOUNT 1 1\nWIDTH 2\nHEIGHT 1\n"
        f"VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n1.5 7\n2.5 {value}\n"
    )
    return path


@pytest.mark.parametrize(
    ("kind", "size", "bad", "edge"),
    [
        ("U", 1, "300", "255"),
        ("U", 1, "-1", "0"),
        ("I", 1, "-129", "-128"),
        ("I", 2, "32768", "32767"),
        ("U", 4, "4294967296", "4294967295"),
        ("I", 8, "9223372036854775808", "-9223372036854775808"),
        ("U", 8, "18446744073709551616", "18446744073709551615"),
        ("U", 2, "1.5", "65535"),
        ("F", 4, "1e39", "3.4e38"),
    ],
)
def test_ascii_pcd_values_are_range_checked(tmp_path: Path, kind, size, bad, edge):
    """300 in a ``U 1`` field is an error naming the file and field, not 44; the extreme
    values of each type read back exactly (64-bit integers keep every digit)."""
    with pytest.raises(FormatError, match=r"bad\.pcd: field 'v'"):
        read_pcd(_ascii_pcd(tmp_path / "bad.pcd", kind, size, bad))
    cloud = read_pcd(_ascii_pcd(tmp_path / "edge.pcd", kind, size, edge))
    v = cloud.fields["v"]
    assert v.dtype == np.dtype(f"<{kind.lower()}{size}")
    if kind == "F":
        assert v[1] == np.float32(float(edge))
    else:
        assert int(v[1]) == int(edge) and int(v[0]) == 7


def test_ascii_pcd_round_trip_of_extreme_integers(tmp_path: Path):
    fields = {"a": np.array([0, 2**64 - 1], np.uint64), "b": np.array([-(2**63), 2**63 - 1]),
              "c": np.array([[255, 0, 7]] * 2, np.uint8)}  # fmt: skip
    write_pcd(tmp_path / "x.pcd", fields, binary=False)
    cloud = read_pcd(tmp_path / "x.pcd")
    for k, a in fields.items():
        np.testing.assert_array_equal(cloud.fields[k], a)
        assert cloud.fields[k].dtype == a.dtype


# -- octopath import ---------------------------------------------------------------------------


def _bag(path: Path, odom_times: list[int], scan_times: list[int], corrupt_at: int = -1) -> Path:
    """A PointCloud2 + odometry bag; the scan at ``corrupt_at`` claims more bytes than it has."""
    from rosbags.rosbag2 import Writer

    from octopath.data import rosbag

    store = rosbag.typestore()
    rng = np.random.default_rng(1)
    with Writer(path, version=9) as w:
        c_pc = w.add_connection("/points", rosbag.POINTCLOUD2, typestore=store)
        c_od = w.add_connection("/odom", rosbag.ODOMETRY, typestore=store)
        for k, t in enumerate(odom_times):
            msg = bags.odometry(t, 0.1 * k, 0.0, 0.0)
            w.write(c_od, t, store.serialize_cdr(msg, rosbag.ODOMETRY))
        for k, t in enumerate(scan_times):
            msg = bags.pointcloud2(t, rng.normal(size=(20, 3)).astype(np.float32),
                                   np.ones(20, np.float32))  # fmt: skip
            if k == corrupt_at:
                msg = dataclasses.replace(msg, row_step=msg.row_step * 4)
            w.write(c_pc, t, store.serialize_cdr(msg, rosbag.POINTCLOUD2))
    return path


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_import_of_bag_whose_odometry_covers_no_scan_fails(tmp_path: Path):
    from octopath.data.importer import import_bag

    s = 10**9
    bag = _bag(
        tmp_path / "bag", [k * s // 10 for k in range(10)], [5 * s + k * s for k in range(3)]
    )
    out = tmp_path / "recs" / "rec"
    with pytest.raises(ValueError, match=r"bag: no scan of '/points' lies in the odometry"):
        import_bag(bag, out, progress=False)
    assert not out.exists() and _leftovers(out.parent) == []


def test_failed_import_leaves_no_unfinished_folder(tmp_path: Path):
    from octopath.data.importer import import_bag

    s = 10**9
    bag = _bag(tmp_path / "bag", [k * s // 10 for k in range(30)],
               [s // 2 + k * s // 2 for k in range(4)], corrupt_at=2)  # fmt: skip
    out = tmp_path / "rec"
    with pytest.raises(FormatError, match="PointCloud2"):
        import_bag(bag, out, progress=False)
    assert not out.exists() and _leftovers(tmp_path) == []
    # an existing folder is refused up front and left as it is
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    with pytest.raises(FileExistsError, match="not an empty folder"):
        import_bag(bag, out, progress=False)
    assert [p.name for p in out.iterdir()] == ["mine.txt"] and _leftovers(tmp_path) == []


# -- octopath simulate resumes -----------------------------------------------------------------


def _calibration() -> Path:
    from octopath.sim import default_calibration

    cal = default_calibration()
    if cal is None:
        pytest.skip("the Pandar40P calibration next to the repository is absent")
    return cal


SIM_ARGS = ("--family", "indoor", "--episodes", "2", "--seed", "3", "--duration", "1",
            "--azimuth-step", "1.0")  # fmt: skip


def _simulate_cli(out: Path, cal: Path) -> list[str]:
    return [sys.executable, "-m", "octopath.cli", "simulate", str(out), *SIM_ARGS,
            "--calibration", str(cal)]  # fmt: skip


def test_simulate_killed_after_first_episode_resumes(tmp_path: Path):
    """Killed (SIGKILL) once the first episode is finished, a rerun skips that episode and
    redoes the interrupted one; the recordings equal those of an uninterrupted run."""
    cal = _calibration()
    out = tmp_path / "killed"
    proc = subprocess.Popen(_simulate_cli(out, cal), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)  # fmt: skip
    first = out / "indoor-3-0.json"
    deadline = time.monotonic() + 120
    while not first.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert first.exists()
    stamp = (out / "indoor-3-0" / "manifest.json").stat().st_mtime_ns
    second = out / "indoor-3-1"
    if (second / "manifest.json").exists() and (out / "indoor-3-1.json").exists():
        (out / "indoor-3-1.json").unlink()  # it finished before the kill: interrupt it here
    second.mkdir(exist_ok=True)
    (second / "scans.bin").write_bytes(b"torn")
    done = subprocess.run(_simulate_cli(out, cal), capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert "wrote 2 recordings" in done.stdout
    assert (out / "indoor-3-0" / "manifest.json").stat().st_mtime_ns == stamp  # skipped
    from octopath.sim import simulate

    fresh = tmp_path / "fresh"
    kw = {"calibration": cal, "duration": 1.0, "azimuth_step": 1.0, "show_progress": False}
    simulate("indoor", 2, 3, fresh, **kw)
    for k in (0, 1):
        for name in ("scans.bin", "manifest.json"):  # the manifest holds every file's SHA-256
            a = (out / f"indoor-3-{k}" / name).read_bytes()
            assert a == (fresh / f"indoor-3-{k}" / name).read_bytes(), (k, name)
    # a finished episode of other settings is refused, not overwritten
    with pytest.raises(FileExistsError, match="indoor-3-0 holds a recording of other settings"):
        simulate("indoor", 2, 3, out, **{**kw, "duration": 1.5})
    assert (out / "indoor-3-0" / "manifest.json").stat().st_mtime_ns == stamp


# -- octopath evaluate: the config is checked first, the folder reused -------------------------


TINY = {
    "seed": 1, "duration": 2.0, "azimuth_step": 1.0,
    "settings": [{"name": "indoor", "family": "indoor", "train": {"circle": 2},
                  "test": {"circle": 1}}],
    "dataset": {"resolution": 0.4, "grid": {"cell": 0.5, "rows": 16, "cols": 16,
                                            "x_min": -2.0, "y_min": -3.0}},
    "octopath": {"epochs": 1, "model": {"hidden": 16}},
    "regression": {"epochs": 1},
    "heatmap": {"epochs": 1, "model": {"width": 4}},
    "ablation": {"epochs": 1, "models": [{}, {"layers": 2}], "resolutions": [0.5]},
    "hybrid_astar": {"time_budget": 0.1},
    "rrt": {"max_iterations": 50, "time_budget": 0.05},
}  # fmt: skip


def _with(path: str, value: object) -> dict:
    """TINY with the value at ``a.b.c`` (or ``a.b[1].c``) replaced."""
    cfg = json.loads(json.dumps(TINY))
    keys = path.replace("[", ".").replace("]", "").split(".")
    node = cfg
    for k in keys[:-1]:
        node = node[int(k)] if isinstance(node, list) else node.setdefault(k, {})
    node[keys[-1]] = value
    return cfg


@pytest.mark.parametrize(
    ("path", "value", "where"),
    [
        ("hybrid_astar.time_budgt", 1.0, "config.hybrid_astar.time_budgt: unknown key"),
        ("hybrid_astar.heading_bins", 0, "config.hybrid_astar"),
        ("rrt.max_iteratons", 10, "config.rrt.max_iteratons: unknown key"),
        ("rrt.seed", 3, "config.rrt.seed"),
        ("dataset.grid.rows", 2.5, "config.dataset.grid.rows must be a whole number"),
        ("dataset.resolutoin", 0.1, "config.dataset.resolutoin: unknown key"),
        ("dataset.splits", [math.nan, 0.5, 0.5], r"config.dataset.splits\[0\] must be finite"),
        ("octopath.epochs", -1, "config.octopath.epochs must be >= 1"),
        ("octopath.model.hiden", 16, "config.octopath.model.hiden: unknown key"),
        ("octopath.model.rows", 16, "config.octopath.model.rows: comes from the dataset"),
        ("octopath.mirror", True, "config.octopath.mirror"),
        ("regression.model.dropout", 1.5, "config.regression.model.dropout must be < 1"),
        ("heatmap.model.depth", 2, "config.heatmap.model.depth: unknown key"),
        ("heatmap.lr", "fast", "config.heatmap.lr must be a number"),
        ("ablation.models[1].cell", "rnn", r"config.ablation.models\[1\].cell must be 'lstm'"),
        ("ablation.resolutions", [0.0], r"config.ablation.resolutions\[0\]"),
        ("ablation.epochs", 0, "config.ablation.epochs"),
        ("settings[0].train.circle", -1, r"config.settings\[0\]"),
        ("beam_width", 0, "config.beam_width"),
        ("duration", math.nan, "config.duration"),
        ("workers", 0, "config.workers"),
        ("seed", -1, "config.seed"),
    ],
)
def test_evaluate_config_checks_every_section_before_any_work(tmp_path: Path, path, value, where):
    """A typo or a bad value anywhere fails with its key path when the config is made, at
    load time or in code, so no work (and no run folder) can start from it."""
    pytest.importorskip("torch")
    from octopath.evaluate.config import ExperimentConfig, config_from_dict, load_config

    assert isinstance(config_from_dict(TINY), ExperimentConfig)
    bad = _with(path, value)
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    with pytest.raises(ValueError, match=where):
        load_config(tmp_path / "bad.json")
    section = path.split(".")[0].split("[")[0]
    if section in ("hybrid_astar", "rrt", "dataset", "octopath", "regression", "heatmap"):
        # a config made in code is checked as it is made, so run() is never reached
        with pytest.raises(ValueError, match=where):
            dataclasses.replace(config_from_dict(TINY), **{section: bad[section]})


def test_builtin_configs_pass_the_checks():
    pytest.importorskip("torch")
    from octopath.evaluate.config import load_config

    for name in ("demo", "full"):
        assert load_config(name).settings


def test_evaluate_rerun_redoes_only_the_stages_whose_inputs_changed():
    from octopath.evaluate.config import stale_stages

    old = json.loads(json.dumps(TINY))
    assert stale_stages(old, old) == []
    assert stale_stages(old, {**old, "workers": 4}) == []
    assert stale_stages(old, _with("hybrid_astar.time_budget", 0.2)) == [
        "evaluate", "closed_loop", "report"]  # fmt: skip
    assert stale_stages(old, _with("closed_loop.episodes", 2)) == ["closed_loop", "report"]
    assert stale_stages(old, {**old, "plot_samples": 5}) == ["report"]
    assert stale_stages(old, {**old, "beam_width": 3}) == [
        "export", "evaluate", "closed_loop", "report"]  # fmt: skip
    assert stale_stages(old, _with("heatmap.epochs", 2)) == [
        "heatmap", "evaluate", "closed_loop", "report"]  # fmt: skip
    assert stale_stages(old, _with("ablation.epochs", 2)) == ["ablation", "report"]
    assert stale_stages(old, _with("octopath.epochs", 2)) == [
        "octopath", "export", "evaluate", "closed_loop", "ablation", "report"]  # fmt: skip
    assert stale_stages(old, _with("dataset.resolution", 0.2)) == [
        "dataset", "octopath", "regression", "heatmap", "export", "evaluate", "closed_loop",
        "ablation", "report"]  # fmt: skip
    for key, value in (("seed", 2), ("duration", 3.0), ("azimuth_step", 0.5),
                       ("perturb", {"perturb_rate": 0.1})):  # fmt: skip
        with pytest.raises(ValueError, match=f"config.{key} differs .* recordings depend"):
            stale_stages(old, {**old, key: value})
    with pytest.raises(ValueError, match=r"config.new_section differs .* no stage"):
        stale_stages(old, {**old, "new_section": {"episodes": 1}})


def test_evaluate_rerun_clears_what_the_stale_stages_kept(tmp_path: Path):
    from octopath.evaluate.config import clear_stages

    layout = ["recordings/a/manifest.json", "dataset/dataset.json", "dataset-0.5/dataset.json",
              "models/octopath/model.pt", "models/octopath/onnx/bundle.json",
              "models/regression/regression.pt", "models/heatmap/heatmap.pt",
              "ablation/v/result.json", "report/report.md"]  # fmt: skip
    for p in layout:
        (tmp_path / p).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / p).write_text("x")
    clear_stages(tmp_path, ["export", "evaluate", "report"])
    assert not (tmp_path / "models/octopath/onnx").exists()
    assert (tmp_path / "models/octopath/model.pt").exists()
    clear_stages(tmp_path, ["dataset", "octopath", "regression", "heatmap", "ablation"])
    left = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if p.is_file())
    assert left == ["recordings/a/manifest.json", "report/report.md"]


def test_load_split_of_a_corrupt_manifest_names_the_file(tmp_path: Path):
    from octopath.data.dataset import FORMAT, VERSION

    cfg = DatasetConfig().to_dict()
    for config, splits in ((cfg, []), ({**cfg, "dt": "fast"}, {}), ({**cfg, "zz": 1}, {})):
        manifest = {"format": FORMAT, "version": VERSION, "config": config, "splits": splits}
        (tmp_path / "dataset.json").write_text(json.dumps(manifest))
        with pytest.raises(FormatError, match=r"dataset\.json: bad config or splits"):
            load_split(tmp_path, "train")
