"""The unrolled beam graph's ranking (two-stage top-k over each beam's log-softmax) against the
host's beam search, which ranks every (beam, class) of a step with a stable sort."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("onnxruntime")

from octopath.data.dataset import DatasetConfig  # noqa: E402
from octopath.grid import GridSpec  # noqa: E402
from octopath.nn.export import export  # noqa: E402
from octopath.nn.model import ModelConfig, OctoPathNet  # noqa: E402
from octopath.serve import Predictor  # noqa: E402


def _tied_model(tmp_path: Path) -> Path:
    """A model whose logits are the output bias alone, three distinct values over 256 classes:
    every step's ranking is mostly ties."""
    torch.manual_seed(0)
    cfg = DatasetConfig(grid=GridSpec(cell=0.5, rows=16, cols=16, x_min=-2.0, y_min=-4.0),
                        tau_in=2, tau_out=6)  # fmt: skip
    mcfg = ModelConfig(rows=16, cols=16, tau_in=2, tau_out=6, hidden=32, position_head=False)
    model = OctoPathNet(mcfg, cfg.grid.origin_class())
    with torch.no_grad():
        model.out.weight.zero_()
        model.out.bias.copy_(torch.randint(0, 3, (mcfg.num_classes,)).float())
    meta = {"model": mcfg.to_dict(), "train": {}, "dataset": json.loads(json.dumps(cfg.to_dict())),
            "start_class": cfg.grid.origin_class()}  # fmt: skip
    torch.save({"meta": meta, "model": model.state_dict()}, tmp_path / "model.pt")
    return tmp_path / "model.pt"


@pytest.mark.parametrize("width", [1, 5])
def test_ties_break_to_the_lower_beam_then_class_as_a_stable_sort(tmp_path: Path, width: int):
    export(_tied_model(tmp_path), tmp_path / "onnx", beam_width=width, int8=False)
    pred = Predictor(tmp_path / "onnx", threads=1)
    rng = np.random.default_rng(0)
    w = rng.uniform(-1, 1, (3, 2, 16, 16)).astype(np.float32)
    r = rng.normal(0, 3, (3, 8, 2)).astype(np.float32)
    if width == 1:  # greedy's ArgMax: the lowest class of the largest bias
        classes, _ = pred.decode(w, r, 1)
        bias = torch.load(tmp_path / "model.pt")["model"]["out.bias"].numpy()
        np.testing.assert_array_equal(classes, np.argmax(bias))
        return
    unrolled, scores = pred.decode(w, r, width)
    host, host_scores = pred._host_beam(w, r, width, None)
    np.testing.assert_array_equal(unrolled, host)
    np.testing.assert_allclose(scores, host_scores, atol=1e-5)
    assert len(np.unique(unrolled[0], axis=0)) == width  # distinct hypotheses despite the ties


def _model(tmp_path: Path, layers: int) -> tuple[Path, OctoPathNet]:
    torch.manual_seed(layers)
    cfg = DatasetConfig(grid=GridSpec(cell=0.5, rows=16, cols=16, x_min=-2.0, y_min=-4.0),
                        tau_in=2, tau_out=6)  # fmt: skip
    mcfg = ModelConfig(rows=16, cols=16, tau_in=2, tau_out=6, hidden=32, layers=layers)
    model = OctoPathNet(mcfg, cfg.grid.origin_class()).eval()
    meta = {"model": mcfg.to_dict(), "train": {}, "dataset": json.loads(json.dumps(cfg.to_dict())),
            "start_class": cfg.grid.origin_class()}  # fmt: skip
    torch.save({"meta": meta, "model": model.state_dict()}, tmp_path / "model.pt")
    return tmp_path / "model.pt", model


def test_greedy_graph_decodes_as_torch_with_several_layers(tmp_path: Path):
    """greedy.onnx (its steps' classes gathered by one Concat) decodes eager torch's classes
    with a two-layer decoder too."""
    path, model = _model(tmp_path, 2)
    export(path, tmp_path / "onnx", int8=False)
    pred = Predictor(tmp_path / "onnx", threads=1)
    rng = np.random.default_rng(2)
    w = rng.uniform(-1, 1, (16, 2, 16, 16)).astype(np.float32)
    r = rng.normal(0, 3, (16, 8, 2)).astype(np.float32)
    with torch.no_grad():
        truth = model.greedy(torch.from_numpy(w), torch.from_numpy(r)).numpy()
    np.testing.assert_array_equal(pred.decode(w, r, 1)[0][:, 0], truth)


def test_int8_graphs_keep_the_float_products_whole(tmp_path: Path):
    """The quantiser splits every Gemm into MatMul + Add; the float32 ones are rejoined, so
    each step's gate product stays one operator, and the graph still decodes as before."""
    import onnx

    from octopath.nn.export import _rejoin_gemms

    path, _ = _model(tmp_path, 1)
    export(path, tmp_path / "onnx")
    model = onnx.load(str(tmp_path / "onnx" / "greedy_int8.onnx"))
    ops = [n.op_type for n in model.graph.node]
    assert "MatMul" not in ops or not any(n.name.endswith("_MatMul") for n in model.graph.node)
    assert ops.count("Gemm") >= 6  # at least the gate product of each of the 6 steps
    assert _rejoin_gemms(model) == 0  # nothing left to rejoin
