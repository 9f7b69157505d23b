"""Predictor's input checks (one pass over the windows finds NaN, inf and values out of
[-1, 1]) and its single check per call: predict gives decode's best hypothesis."""

from __future__ import annotations

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("onnxruntime")

from octopath.data.dataset import DatasetConfig  # noqa: E402
from octopath.grid import GridSpec  # noqa: E402
from octopath.nn.export import export  # noqa: E402
from octopath.nn.model import ModelConfig, OctoPathNet  # noqa: E402
from octopath.serve import Predictor  # noqa: E402


@pytest.fixture(scope="module")
def predictor(tmp_path_factory: pytest.TempPathFactory) -> Predictor:
    root = tmp_path_factory.mktemp("serve")
    torch.manual_seed(0)
    cfg = DatasetConfig(grid=GridSpec(cell=0.5, rows=16, cols=16, x_min=-2.0, y_min=-4.0),
                        tau_in=2, tau_out=6)  # fmt: skip
    mcfg = ModelConfig(rows=16, cols=16, tau_in=2, tau_out=6, hidden=32)
    model = OctoPathNet(mcfg, cfg.grid.origin_class())
    meta = {"model": mcfg.to_dict(), "train": {}, "dataset": json.loads(json.dumps(cfg.to_dict())),
            "start_class": cfg.grid.origin_class()}  # fmt: skip
    torch.save({"meta": meta, "model": model.state_dict()}, root / "model.pt")
    export(root / "model.pt", root / "onnx", int8=False)
    return Predictor(root / "onnx", threads=1)


def _inputs() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(1)
    return (rng.uniform(-1, 1, (2, 16, 16)).astype(np.float32),
            rng.normal(0, 3, (8, 2)).astype(np.float32))  # fmt: skip


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_windows_and_routes_are_refused_by_name(predictor: Predictor, bad: float):
    w, r = _inputs()
    w[1, 3, 4] = bad
    with pytest.raises(ValueError, match="windows has non-finite"):
        predictor.predict(w, r)
    w, r = _inputs()
    r[5, 1] = bad
    with pytest.raises(ValueError, match="route has non-finite"):
        predictor.predict(w, r)


def test_windows_outside_the_unit_range_are_refused(predictor: Predictor):
    w, r = _inputs()
    w[0, 0, 0] = -1.01
    with pytest.raises(ValueError, match=r"\[-1, 1\]"):
        predictor.predict(w, r)
    w[0, 0, 0] = -1.0  # the range's own ends are valid
    predictor.predict(w, r)


@pytest.mark.parametrize("width", [1, 5])
def test_predict_is_the_best_hypothesis_of_decode(predictor: Predictor, width: int):
    w, r = _inputs()
    classes, _ = predictor.decode(w[None], r[None], width)
    np.testing.assert_array_equal(predictor.predict(w, r, beam_width=width),
                                  predictor.grid.centres(classes[0, 0]))  # fmt: skip
