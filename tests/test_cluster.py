"""The executors (:mod:`octopath.executor`): a local pool and a Ray cluster give the same runs.

The Ray tests start a local cluster of 2 CPUs on loopback (module fixture) and skip when Ray
(the ``cluster`` extra) is not installed.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from octopath.executor import Executor, LocalExecutor, make_executor
from octopath.sim import default_calibration, record_job

CAL = default_calibration()
needs_cal = pytest.mark.skipif(CAL is None, reason="the Pandar40P calibration is absent")


def _square(x: int) -> int:
    return x * x


def _fail(x: int) -> int:
    raise ValueError(f"bad job {x}")


def _same_tree(a: Path, b: Path) -> None:
    """Every file of a recording under ``a`` and ``b`` is byte-identical, and they hold the
    same ones (the episode summaries beside them hold wall times)."""

    def files(root: Path) -> list[Path]:
        return sorted(p.relative_to(root) for p in root.rglob("*")
                      if p.is_file() and p.parent != root)  # fmt: skip

    files_a, files_b = files(a), files(b)
    assert files_a == files_b and files_a
    for f in files_a:
        assert (a / f).read_bytes() == (b / f).read_bytes(), f


def _wait_forever(folder: str) -> None:
    """A task that says which process runs it, then never ends."""
    Path(folder, f"{os.getpid()}.pid").touch()
    time.sleep(600)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie nobody has reaped yet does not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    stat = Path(f"/proc/{pid}/stat")
    try:
        return stat.read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return not stat.parent.parent.is_dir()  # no /proc: signal 0 is all there is


def _job(out: Path, seed: int) -> dict:
    return {"family": "indoor", "calibration": str(CAL), "seed": seed, "out": str(out),
            "params": {"duration": 1.0, "azimuth_step": 1.0}}  # fmt: skip


@pytest.mark.parametrize("ex", [Executor(), LocalExecutor(2)], ids=["serial", "pool"])
def test_results_come_back_in_job_order_and_errors_as_themselves(ex):
    seen = []
    assert ex.map(_square, list(range(7)), lambda i, r: seen.append((i, r))) == [
        i * i for i in range(7)
    ]
    assert sorted(seen) == [(i, i * i) for i in range(7)]
    with pytest.raises(ValueError, match="bad job"):
        ex.map(_fail, [1, 2])


def test_pool_workers_end_when_the_run_is_killed(tmp_path):
    """A run killed with SIGKILL (no clean-up runs) leaves no pool worker behind: an orphan
    would go on writing into the folder a rerun resumes from."""
    code = ("import sys; from octopath.executor import LocalExecutor; "
            "from tests.test_cluster import _wait_forever; "
            "LocalExecutor(2).map(_wait_forever, [sys.argv[1]] * 2)")  # fmt: skip
    root = Path(__file__).resolve().parents[1]
    proc = subprocess.Popen([sys.executable, "-c", code, str(tmp_path)], cwd=root)
    deadline = time.monotonic() + 120
    while len(list(tmp_path.glob("*.pid"))) < 2 and time.monotonic() < deadline:
        assert proc.poll() is None, "the run ended before its workers started"
        time.sleep(0.05)
    workers = [int(p.stem) for p in tmp_path.glob("*.pid")]
    assert len(workers) == 2 and all(_alive(w) for w in workers)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 30
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    left = [w for w in workers if _alive(w)]
    for w in left:  # do not leave them to the rest of the suite
        os.kill(w, signal.SIGKILL)
    assert not left, f"workers {left} outlived the killed run"


def test_bad_executor_arguments_are_refused():
    with pytest.raises(ValueError, match="executor must be one of"):
        make_executor("slurm")
    with pytest.raises(ValueError, match="workers"):
        make_executor("local", workers=0)
    with pytest.raises(ValueError, match="address"):
        make_executor("local", address="10.0.0.1:6379")


def test_without_ray_the_executor_says_how_to_install_it(monkeypatch, tmp_path, capsys):
    from octopath.cli import main

    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    with pytest.raises(ImportError, match=r"pip install 'octopath\[cluster\]'"):
        make_executor("ray")
    assert main(["simulate", str(tmp_path / "sim"), "--executor", "ray"]) == 2
    err = capsys.readouterr().err
    assert "octopath[cluster]" in err and "Traceback" not in err
    assert not (tmp_path / "sim").exists()


@needs_cal
def test_local_pool_records_the_same_bytes_as_one_process(tmp_path):
    jobs = [_job(tmp_path / "pool" / f"ep{k}", 10 + k) for k in range(3)]
    LocalExecutor(2).map(record_job, jobs)
    for k in range(3):
        record_job(_job(tmp_path / "one" / f"ep{k}", 10 + k))
    _same_tree(tmp_path / "pool", tmp_path / "one")


@pytest.fixture(scope="module")
def ray_cluster():
    ray = pytest.importorskip("ray")
    from octopath.executor import RayExecutor

    ex = RayExecutor(num_cpus=2)
    yield ex
    ray.shutdown()


TINY = {
    "seed": 2,
    "duration": 6.0,
    "azimuth_step": 1.0,
    "settings": [
        {"name": "indoor", "family": "indoor", "train": {"s-curve": 2}, "test": {"s-curve": 1}},
    ],
    "dataset": {"resolution": 0.4, "max_range": 15.0, "tau_in": 2, "tau_out": 4,
                "grid": {"cell": 0.5, "rows": 24, "cols": 24, "x_min": -3.0, "y_min": -6.0}},
    "octopath": {"epochs": 1, "batch_size": 16, "model": {"hidden": 16, "window_embed": 8}},
    "regression": {"epochs": 1, "model": {"hidden": 16, "window_embed": 8}},
    "heatmap": {"epochs": 1},
    "ablation": {"epochs": 1, "models": [{}], "resolutions": [0.5]},
    "beam_width": 2,
    "rrt": {"max_iterations": 30, "time_budget": 0.05},
    "hybrid_astar": {"time_budget": 0.1},
    "max_test_samples": 6,
    "plot_samples": 1,
    "closed_loop": {"episodes": 0},
}  # fmt: skip

DETERMINISTIC = (
    "OctoPath",
    "OctoPath greedy",
    "Regression",
    "Follow route",
    "Constant motion",
    "DWA",
    "MPPI",
)
"""The methods whose results do not depend on time (the planners run under time budgets)."""


@needs_cal
def test_ray_runs_the_tiny_experiment_as_the_local_pool(ray_cluster, tmp_path):
    pytest.importorskip("torch")
    pytest.importorskip("onnxruntime")
    import polars as pl

    from octopath.evaluate.config import config_from_dict
    from octopath.evaluate.experiment import run

    cfg = config_from_dict(TINY)
    runs = {"local": LocalExecutor(2), "ray": ray_cluster}
    results = {k: run(cfg, tmp_path / k, show=False, executor=ex) for k, ex in runs.items()}
    _same_tree(tmp_path / "local" / "recordings", tmp_path / "ray" / "recordings")
    for folder in ("dataset", "dataset-0.5"):
        shards = sorted((tmp_path / "local" / folder).glob("*.parquet"))
        assert shards
        for shard in shards:
            other = tmp_path / "ray" / folder / shard.name
            assert pl.read_parquet(shard).equals(pl.read_parquet(other)), shard.name
        same = [json.loads((tmp_path / k / folder / "dataset.json").read_text()) for k in runs]
        assert same[0] == same[1]
    a, b = results["local"], results["ray"]
    assert a["samples"] == b["samples"] and a["simulation"] == b["simulation"]
    for setting, rows in a["per_setting"].items():
        for m in DETERMINISTIC:
            for key, value in rows[m].items():
                if isinstance(value, float) and "ms" not in key and "seconds" not in key:
                    other = b["per_setting"][setting][m][key]
                    np.testing.assert_allclose(value, other, rtol=1e-6, err_msg=f"{m} {key}")


@needs_cal
def test_a_worker_killed_mid_task_is_retried_with_the_same_result(ray_cluster, tmp_path):
    marker = tmp_path / "killed-once"

    def dies_once_mid_recording(job: dict) -> dict:
        import os
        import signal
        import threading
        from pathlib import Path

        from octopath.sim import record_job

        if job["seed"] == 21 and not Path(job["marker"]).exists():
            Path(job["marker"]).touch()
            # ends its own process while the recording is half written
            threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGKILL)).start()
        return record_job(job)

    jobs = [{**_job(tmp_path / "ray" / f"ep{k}", 20 + k), "marker": str(marker)}
            for k in range(3)]  # fmt: skip
    for job in jobs:
        job["params"] = {**job["params"], "duration": 4.0}
    summaries = ray_cluster.map(dies_once_mid_recording, jobs)
    assert marker.exists()  # the kill happened
    for k in range(3):
        record_job({**jobs[k], "out": str(tmp_path / "one" / f"ep{k}")})
    _same_tree(tmp_path / "ray", tmp_path / "one")
    assert [s["frames"] for s in summaries] == [40, 40, 40]


def test_ray_task_errors_are_raised_as_themselves(ray_cluster):
    with pytest.raises(ValueError, match="bad job 3"):
        ray_cluster.map(_fail, [3])
    assert ray_cluster.map(_square, [2, 3]) == [4, 9]


def test_cli_runs_simulate_on_ray(ray_cluster, tmp_path):
    if CAL is None:
        pytest.skip("the Pandar40P calibration is absent")
    args = ["--family", "indoor", "--episodes", "2", "--seed", "4", "--duration", "1",
            "--azimuth-step", "1.0"]  # fmt: skip
    import ray

    address = ray.get_runtime_context().gcs_address  # the test's cluster, not a new one
    for kind, extra in (("local", ["--workers", "2"]), ("ray", ["--address", address])):
        out = subprocess.run(
            [sys.executable, "-m", "octopath.cli", "simulate", str(tmp_path / kind), *args,
             "--executor", kind, *extra],
            capture_output=True, text=True, timeout=300,
        )  # fmt: skip
        assert out.returncode == 0, out.stderr
    _same_tree(tmp_path / "local", tmp_path / "ray")
