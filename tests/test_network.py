"""The OctoPath network end to end: labels, training, resume, ONNX export and serving."""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("onnxruntime")

from octopath.data.dataset import DatasetConfig, build_dataset, load_split  # noqa: E402
from octopath.errors import FormatError  # noqa: E402
from octopath.grid import GridSpec  # noqa: E402
from octopath.nn.export import check_graph, export  # noqa: E402
from octopath.nn.model import ModelConfig, OctoPathNet, beam_search  # noqa: E402
from octopath.nn.train import TrainConfig, load_model, train  # noqa: E402
from octopath.serve import Predictor  # noqa: E402
from octopath.testing.drives import write_drive  # noqa: E402

GRID = GridSpec(cell=0.5, rows=32, cols=32, x_min=-4.0, y_min=-8.0)
CFG = DatasetConfig(grid=GRID, resolution=0.2)
SMALL = {"hidden": 64, "window_embed": 32}


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("net")
    for i in range(12):
        write_drive(root / f"drive{i:02d}", i)
    build_dataset(sorted(root.glob("drive*")), root / "ds", CFG, workers=1, progress=False)
    return root / "ds"


def test_straight_drive_gives_the_expected_classes(tmp_path: Path):
    write_drive(tmp_path / "straight", 0, speed=1.0, duration=12.0, obstacles=False)
    only_train = DatasetConfig(grid=GRID, splits=(1, 0, 0))
    build_dataset([tmp_path / "straight"], tmp_path / "ds", only_train, progress=False)
    s = load_split(tmp_path / "ds", "train")
    assert len(s) > 5
    # Straight ahead at 1 m/s, 0.5 s apart: x = 0.5 k m, y = 0 -> row floor(16 - (x - 4) / 0.5),
    # column floor(16 - 0 / 0.5) = 16.
    x = 0.5 * np.arange(1, 11)
    rows = np.floor(16 - (x - 4.0) / 0.5).astype(int)
    expected = rows * 32 + 16
    for labels in s.labels:
        np.testing.assert_array_equal(labels, expected)
    # The windows see the corridor's walls (occupied) and the free floor between.
    assert (s.windows > 0).any() and (s.windows < 0).any()


def test_points_outside_the_grid_are_clamped_and_counted(tmp_path: Path):
    tiny = GridSpec(cell=0.25, rows=8, cols=8, x_min=-1.0, y_min=-1.0)  # 1 m ahead at most
    classes, clamped = tiny.classes(np.array([[0.5, 0.0], [3.0, 0.0], [0.0, -5.0]]))
    assert list(clamped) == [False, True, True]
    assert classes[1] == 0 * 8 + 4 and classes[2] == 4 * 8 + 7
    write_drive(tmp_path / "fast", 1, speed=2.0, duration=8.0, obstacles=False)
    m = build_dataset([tmp_path / "fast"], tmp_path / "ds",
                      DatasetConfig(grid=tiny, splits=(1, 0, 0)), progress=False)  # fmt: skip
    assert m["clamped_labels"] > 0
    assert load_split(tmp_path / "ds", "train").labels.max() < 64


def test_split_is_by_recording(dataset: Path):
    splits = {name: load_split(dataset, name) for name in ("train", "val", "test")}
    recs = [set(s.recording) for s in splits.values()]
    assert all(recs) and not (recs[0] & recs[1]) and not (recs[0] & recs[2])


def test_training_lowers_nll_and_beats_following_the_route(dataset: Path, tmp_path: Path):
    summary = train(dataset, tmp_path / "run", TrainConfig(epochs=60, batch_size=32, patience=10,
                                                          model=SMALL), progress=False)  # fmt: skip
    hist = summary["history"]
    assert hist[-1]["val_nll"] < hist[0]["val_nll"] - 2.0
    assert (tmp_path / "run" / "learning_curve.png").read_bytes()[:4] == b"\x89PNG"
    model, _ = load_model(tmp_path / "run" / "model.pt")
    test = load_split(dataset, "test")
    with torch.no_grad():
        pred = GRID.centres(model.greedy(torch.from_numpy(test.windows),
                                         torch.from_numpy(test.route)).numpy())  # fmt: skip
    rmse = math.sqrt(((pred - test.future) ** 2).sum(-1).mean())
    follow = test.route[:, CFG.tau_in :]
    rmse_follow = math.sqrt(((follow - test.future) ** 2).sum(-1).mean())
    assert rmse < rmse_follow, (rmse, rmse_follow)


def test_resume_after_a_kill_continues_from_the_checkpoint(dataset: Path, tmp_path: Path):
    run = tmp_path / "run"
    code = (f"from octopath.nn.train import TrainConfig, train\n"
            f"train({str(dataset)!r}, {str(run)!r}, TrainConfig(epochs=400, batch_size=8, "
            f"model={SMALL!r}, patience=1000), progress=False)\n")  # fmt: skip
    proc = subprocess.Popen([sys.executable, "-c", code])
    deadline = time.time() + 120
    while not (run / "checkpoint.pt").exists() and time.time() < deadline:
        time.sleep(0.2)
    time.sleep(0.5)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    saved = torch.load(run / "checkpoint.pt", weights_only=False)["epoch"]
    assert saved >= 1
    summary = train(dataset, run, TrainConfig(epochs=saved + 2, batch_size=8, model=SMALL,
                                              patience=1000), progress=False)  # fmt: skip
    epochs = [h["epoch"] for h in summary["history"]]
    assert epochs == list(range(1, saved + 3))


def _random_model(tmp_path: Path, tau_in: int, cell: str = "lstm") -> Path:
    """A randomly initialised model saved as ``octopath train`` would save it."""
    torch.manual_seed(tau_in)
    cfg = DatasetConfig(grid=GridSpec(cell=0.5, rows=16, cols=16, x_min=-2.0, y_min=-4.0),
                        tau_in=tau_in, tau_out=6)  # fmt: skip
    mcfg = ModelConfig(rows=16, cols=16, tau_in=tau_in, tau_out=6, hidden=32, cell=cell)
    model = OctoPathNet(mcfg, cfg.grid.origin_class())
    meta = {"model": mcfg.to_dict(), "train": {}, "dataset": json.loads(json.dumps(cfg.to_dict())),
            "start_class": cfg.grid.origin_class()}  # fmt: skip
    path = tmp_path / f"model-{tau_in}-{cell}.pt"
    torch.save({"meta": meta, "model": model.state_dict()}, path)
    return path


@pytest.mark.parametrize(("tau_in", "cell"), [(1, "lstm"), (3, "gru"), (5, "lstm")])
def test_onnx_matches_torch_for_every_form_and_batch(tmp_path: Path, tau_in: int, cell: str):
    model_path = _random_model(tmp_path, tau_in, cell)
    report = export(model_path, tmp_path / "onnx", int8=False)
    for r in report.values():
        assert r["opset"] <= 17 and r["ir_version"] <= 8
    model, _ = load_model(model_path)
    reference = _reference_graph(model, tmp_path / "reference.onnx", tau_in)
    pred = Predictor(tmp_path / "onnx", threads=1)
    assert pred.forms == ["beam5", "encoder", "greedy", "step"]
    rng = np.random.default_rng(0)
    for b in (1, 3, 16):
        w = rng.uniform(-1, 1, (b, tau_in, 16, 16)).astype(np.float32)
        r = rng.normal(0, 3, (b, tau_in + 6, 2)).astype(np.float32)
        with torch.no_grad():
            c_t, s_t = model.beam(torch.from_numpy(w), torch.from_numpy(r), 5)
            logp = model(torch.from_numpy(w), torch.from_numpy(r), c_t[:, 0])
            g_t = model.greedy(torch.from_numpy(w), torch.from_numpy(r))
        c_g, s_g = pred.decode(w, r, 5)  # the unrolled beam graph
        c_h, s_h = pred._host_beam(w, r, 5, None)  # encoder + step graphs, host beam
        np.testing.assert_array_equal(c_g, c_t.numpy())
        np.testing.assert_array_equal(c_h, c_t.numpy())
        np.testing.assert_allclose(s_g, s_t.numpy(), atol=1e-4)
        np.testing.assert_allclose(s_h, s_t.numpy(), atol=1e-4)
        teacher = logp.gather(2, c_t[:, 0, :, None]).sum((1, 2))
        np.testing.assert_allclose(s_t.numpy()[:, 0], teacher, atol=1e-4)
        g_o, _ = pred.decode(w, r, 1)
        np.testing.assert_array_equal(g_o[:, 0], g_t.numpy())
        if b == 3:  # the graphs before fusion and two-stage top-k decode the same classes
            c_r, s_r = reference.run(None, {"windows": w, "route": r})
            np.testing.assert_array_equal(c_g, c_r)
            np.testing.assert_allclose(s_g, s_r, atol=1e-4)


class _ReferenceBeam(torch.nn.Module):
    """The unrolled beam graph as it was first exported: the model's own beam search."""

    def __init__(self, m: OctoPathNet) -> None:
        super().__init__()
        self.m = m

    def forward(self, windows, route):
        return beam_search(self.m, windows, route, 5)


def _reference_graph(model: OctoPathNet, path: Path, tau_in: int):
    import onnxruntime as ort

    w, r = torch.zeros(1, tau_in, 16, 16), torch.zeros(1, tau_in + 6, 2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(_ReferenceBeam(model).eval(), (w, r), str(path), dynamo=False,
                          input_names=["windows", "route"], output_names=["classes", "scores"],
                          dynamic_axes={"windows": {0: "b"}, "route": {0: "b"}},
                          opset_version=17)  # fmt: skip
    return ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])


def test_predictor_checks_inputs_and_metadata(tmp_path: Path):
    export(_random_model(tmp_path, 2), tmp_path / "a", int8=False)
    export(_random_model(tmp_path, 3), tmp_path / "b", int8=False)
    pred = Predictor(tmp_path / "a" / "greedy.onnx")
    w = np.zeros((2, 16, 16), np.float32)
    r = np.zeros((8, 2), np.float32)
    out = pred.predict_full(w, r, beam_width=1, pose=(1.0, 2.0, 0.5))
    np.testing.assert_array_equal(pred.predict(w, r, beam_width=1), out.trajectory)
    assert out.trajectory.shape == (6, 2) and out.world.shape == (6, 2)
    with pytest.raises(ValueError, match="windows must have shape"):
        pred.predict(np.zeros((3, 16, 16), np.float32), r)
    with pytest.raises(ValueError, match="route"):
        pred.predict(w, np.zeros((5, 2), np.float32))
    with pytest.raises(ValueError, match=r"\[-1, 1\]"):
        pred.predict(w + 3, r)
    with pytest.raises(ValueError, match="encoder and step"):
        pred.predict(w, r, beam_width=3)
    full = Predictor(tmp_path / "a" / "encoder.onnx")
    blocked = np.zeros((16, 16), bool)
    free = full.predict_full(w, r, beam_width=3)
    blocked.flat[free.classes[0]] = True
    masked = full.predict_full(w, r, beam_width=3, blocked=blocked)
    assert masked.classes[0] != free.classes[0]
    (tmp_path / "a" / "greedy.onnx").write_bytes((tmp_path / "b" / "greedy.onnx").read_bytes())
    with pytest.raises(FormatError, match="differs"):
        Predictor(tmp_path / "a")
    (tmp_path / "junk.onnx").write_bytes(b"not onnx")
    with pytest.raises(Exception):  # noqa: B017 - onnxruntime's own error type
        Predictor(tmp_path / "junk.onnx")
    assert check_graph(tmp_path / "b" / "beam5.onnx")["metadata"]["beam_width"] == "5"


def test_ddp_training_with_two_processes(dataset: Path, tmp_path: Path):
    code = ("import sys\nfrom octopath.nn.train import TrainConfig, train\n"
            f"train({str(dataset)!r}, {str(tmp_path / 'ddp')!r}, TrainConfig(epochs=2, "
            f"batch_size=16, model={SMALL!r}), progress=False)\n")  # fmt: skip
    script = tmp_path / "ddp.py"
    script.write_text(code)
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, "-m", "torch.distributed.run", "--nproc_per_node", "2",
                          "--master_port", "29533", str(script)], capture_output=True, text=True,
                         env=env, timeout=300, check=False)  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    hist = json.loads((tmp_path / "ddp" / "history.json").read_text())["history"]
    assert [h["epoch"] for h in hist] == [1, 2]


def test_bench_latency_command(tmp_path: Path):
    export(_random_model(tmp_path, 5), tmp_path / "onnx", int8=False)
    out = subprocess.run([sys.executable, "-m", "octopath.cli", "bench-latency",
                          str(tmp_path / "onnx"), "--iterations", "2", "--resolution", "0.2"],
                         capture_output=True, text=True, check=False, timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "CPUExecutionProvider" in out.stdout and "cycle" in out.stdout


def test_cli_dataset_train_export(tmp_path: Path):
    for i in range(3):
        write_drive(tmp_path / f"d{i}", i, duration=8.0)
    run = [sys.executable, "-m", "octopath.cli"]
    ds = subprocess.run([*run, "dataset", *(str(tmp_path / f"d{i}") for i in range(3)),
                         str(tmp_path / "ds"), "--cell", "0.5", "--rows", "32", "--cols", "32",
                         "--resolution", "0.2", "--workers", "1"],
                        capture_output=True, text=True, check=False)  # fmt: skip
    assert ds.returncode == 0, ds.stderr
    tr = subprocess.run([*run, "train", str(tmp_path / "ds"), str(tmp_path / "run"), "--epochs",
                         "2", "--hidden", "32"],
                        capture_output=True, text=True, check=False)  # fmt: skip
    assert tr.returncode == 0, tr.stderr
    model = str(tmp_path / "run" / "model.pt")
    ex = subprocess.run([*run, "export", model, str(tmp_path / "onnx")],
                        capture_output=True, text=True, check=False)  # fmt: skip
    assert ex.returncode == 0, ex.stderr
    assert "beam5.onnx: opset 17, IR 8" in ex.stdout


def test_regression_baseline_learns(dataset: Path, tmp_path: Path):
    from octopath.nn.regression import load_regression, rmse, train_regression
    from octopath.nn.train import tensors

    out = train_regression(dataset, tmp_path / "reg", TrainConfig(epochs=40, batch_size=32,
                                                                 patience=10, model=SMALL),
                           progress=False)  # fmt: skip
    hist = out["history"]
    assert hist[-1]["val_rmse"] < hist[0]["val_rmse"]
    model = load_regression(tmp_path / "reg" / "regression.pt")
    assert rmse(model, tensors(load_split(dataset, "val"))) == pytest.approx(out["best_val_rmse"])


def test_mirror_is_the_left_right_reflection_of_a_sample(dataset: Path):
    from octopath.nn.train import can_mirror, mirror_some, tensors

    s = load_split(dataset, "train")
    batch = tensors(s)
    which = np.arange(len(s)) % 2 == 0
    w, r, y, f = mirror_some(batch, which, GRID.cols)
    assert can_mirror(GRID) and not can_mirror(GridSpec(y_min=-6.0))
    flip = np.array([1.0, -1.0])
    np.testing.assert_array_equal(w[which].numpy(), s.windows[which][..., ::-1])
    np.testing.assert_array_equal(w[~which].numpy(), s.windows[~which])
    np.testing.assert_allclose(r[which].numpy(), s.route[which] * flip)
    np.testing.assert_allclose(f[which].numpy(), s.future[which] * flip)
    # each mirrored label is the cell of the mirrored point (points on a cell edge aside)
    np.testing.assert_allclose(GRID.centres(y[which].numpy()),
                               GRID.centres(s.labels[which]) * flip)  # fmt: skip
    twice = mirror_some((w, r, y, f), which, GRID.cols)
    for a, b in zip(twice, batch):
        np.testing.assert_array_equal(a.numpy(), b.numpy())


def test_int8_graphs_score_their_beams_as_the_float_model_does(tmp_path: Path):
    import onnx

    model_path = _random_model(tmp_path, 3)
    report = export(model_path, tmp_path / "onnx")
    for form in ("greedy_int8", "beam5_int8"):
        assert report[form]["metadata"]["precision"] == "int8"
        assert "MatMulInteger" in report[form]["ops"]  # the output layer
        assert report[form]["metadata"]["quantised"] == "head"
        assert report[form]["opset"] <= 17 and report[form]["ir_version"] <= 8
        graph = onnx.load(str(tmp_path / "onnx" / f"{form}.onnx")).graph
        products = [n for n in graph.node if n.op_type == "MatMulInteger"]
        assert len(products) == 6  # one per step: the free logits; the located term is float32
    int8 = Predictor(tmp_path / "onnx", precision="int8")
    assert {"greedy_int8", "beam5_int8"} <= set(int8.forms)
    assert Predictor(tmp_path / "onnx" / "beam5_int8.onnx").precision == "int8"
    model, _ = load_model(model_path)
    rng = np.random.default_rng(1)
    w = rng.uniform(-1, 1, (8, 3, 16, 16)).astype(np.float32)
    r = rng.normal(0, 3, (8, 9, 2)).astype(np.float32)
    classes, scores = int8.decode(w, r, 5)
    assert np.all(np.diff(scores, axis=1) <= 0)  # best first
    with torch.no_grad():  # the float model's log-probability of each int8 beam
        logp = model(torch.from_numpy(np.repeat(w, 5, 0)), torch.from_numpy(np.repeat(r, 5, 0)),
                     torch.from_numpy(classes.reshape(40, 6)))  # fmt: skip
        truth = logp.gather(2, torch.from_numpy(classes.reshape(40, 6, 1))).sum((1, 2))
    np.testing.assert_allclose(scores.reshape(-1), truth.numpy(), rtol=0.01)
    # a float32 predictor leaves the int8 files alone; int8 without them is an error
    assert Predictor(tmp_path / "onnx").forms == ["beam5", "encoder", "greedy", "step"]
    shutil.copytree(tmp_path / "onnx", tmp_path / "float", ignore=shutil.ignore_patterns("*_int8*"))
    with pytest.raises(FileNotFoundError, match="int8"):
        Predictor(tmp_path / "float", precision="int8")
    with pytest.raises(ValueError, match="precision"):
        Predictor(tmp_path / "onnx", precision="fp16")


def test_host_beam_ranking_is_a_stable_sort():
    from octopath.serve import _top

    rng = np.random.default_rng(0)
    for k in (1, 3, 5, 40):
        total = rng.integers(0, 6, (4, 40)).astype(np.float32)  # many ties
        np.testing.assert_array_equal(_top(total, k),
                                      np.argsort(-total, axis=1, kind="stable")[:, :k])  # fmt: skip
