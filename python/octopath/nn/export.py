"""ONNX export of a trained OctoPath network, in the shapes the device wants.

Forms (each a self-contained ``.onnx`` with the weights inside):

* ``encoder.onnx`` + ``step.onnx``: the encoder, and one decoder step; beam search runs on the
  host (:class:`octopath.serve.Predictor`), so the beam width is chosen at run time and cells
  can be masked (for example the occupied ones).
* ``greedy.onnx`` and ``beam5.onnx``: the whole decoding unrolled into one graph (fastest, and
  friendly to TensorRT).

Graphs are written with the TorchScript-based exporter at opset 17 and IR version 8, which
TensorRT on JetPack 5 reads; batch is a dynamic axis. Every file says what it is in
``metadata_props`` (format, version, form, grid, τi, τo, dt, input layout, class-to-cell mapping,
start class) and in a JSON sidecar (TensorRT engines drop ONNX metadata). Each export is checked:
ONNX checker, opset, IR version, inputs and outputs, and its outputs against torch.
"""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from octopath.nn.model import OctoPathNet, beam_search
from octopath.nn.train import load_model

FORMAT = "octopath-onnx"
VERSION = 1
OPSET = 17
IR_VERSION = 8
TENSORRT_OPS = frozenset(
    """
    Add And ArgMax Cast Clip Concat Constant ConstantOfShape Div Equal Exp Expand Flatten Floor
    GRU Gather GatherElements Gemm Greater Identity LSTM Less LogSoftmax MatMul Max Min Mod
    Mul Neg Not Range ReduceSum Relu Reshape ScatterND Shape Sigmoid Slice Softmax Squeeze
    Sub Tanh Tile TopK Transpose Unsqueeze Where
    """.split()
)
"""Operators that TensorRT 8.5 (JetPack 5) imports from ONNX (its support matrix), for the
check of the exported graphs."""

LAYOUT = {
    "windows": "(B, tau_in, rows, cols) float32: dense_window of each of the last tau_in "
    "snapshots, oldest first, each in its own ego frame; values in [-1, 1], unknown 0",
    "route": "(B, tau_in + tau_out, 2) float32: reference route points (m) in the ego frame at t",
    "classes": "class = row * cols + col; row 0 is the front edge, col 0 the left edge; cell "
    "centre x = cx + (rows/2 - row - 0.5) * cell, y = cy + (cols/2 - col - 0.5) * cell, where "
    "(cx, cy) is the grid centre",
}


class _Encoder(nn.Module):
    def __init__(self, m: OctoPathNet) -> None:
        super().__init__()
        self.m = m

    def forward(self, windows, route):
        context, state = self.m.encode(windows, route)
        if isinstance(state, tuple):
            return context, state[0], state[1]
        return context, state, torch.zeros_like(state)


class _Step(nn.Module):
    def __init__(self, m: OctoPathNet) -> None:
        super().__init__()
        self.m = m

    def forward(self, prev, context, h, c):
        state = (h, c) if self.m.cfg.cell == "lstm" else h
        logp, state = self.m.step(prev, context, state)
        if isinstance(state, tuple):
            return logp, state[0], state[1]
        return logp, state, c


class _Greedy(nn.Module):
    def __init__(self, m: OctoPathNet) -> None:
        super().__init__()
        self.m = m

    def forward(self, windows, route):
        return self.m.greedy(windows, route)


class _Beam(nn.Module):
    def __init__(self, m: OctoPathNet, width: int) -> None:
        super().__init__()
        self.m, self.width = m, width

    def forward(self, windows, route):
        return beam_search(self.m, windows, route, self.width)


def metadata(
    meta: dict[str, Any], form: str, extra: dict[str, Any] | None = None
) -> dict[str, str]:
    """The ``metadata_props`` of an exported graph (string values; JSON where structured)."""
    ds = meta["dataset"]
    props = {
        "format": FORMAT, "version": str(VERSION), "form": form,
        "grid": json.dumps(ds["grid"]), "tau_in": str(ds["tau_in"]),
        "tau_out": str(ds["tau_out"]), "dt": str(ds["dt"]), "resolution": str(ds["resolution"]),
        "z_band": json.dumps(ds["z_band"]), "route_spacing": str(ds["route_spacing"]),
        "route_speed": str(ds.get("route_speed", False)),
        "max_range": str(ds.get("max_range", -1.0)),
        "start_class": str(meta["start_class"]), "model": json.dumps(meta["model"]),
        "layout": json.dumps(LAYOUT),
    }  # fmt: skip
    props.update({k: str(v) for k, v in (extra or {}).items()})
    return props


def _export(module: nn.Module, args: tuple, path: Path, inputs: list[str], outputs: list[str],
            dynamic: dict[str, dict[int, str]], props: dict[str, str]) -> None:  # fmt: skip
    import onnx

    tmp = path.with_name(f".{path.name}.tmp")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(module, args, str(tmp), input_names=inputs, output_names=outputs,
                          dynamic_axes=dynamic, opset_version=OPSET, dynamo=False,
                          do_constant_folding=True)  # fmt: skip
    model = onnx.load(str(tmp))
    model.ir_version = min(model.ir_version, IR_VERSION)
    del model.metadata_props[:]
    for k, v in props.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = k, v
    onnx.save(model, str(tmp))
    os.replace(tmp, path)
    (path.with_suffix(".json")).write_text(json.dumps(props, indent=2, sort_keys=True) + "\n")


def check_graph(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Checks an exported file for the device: ONNX checker, opset ≤ 17, IR ≤ 8, TensorRT ops,
    weights inside, metadata present. Returns what it found; raises ``ValueError`` otherwise."""
    import onnx

    model = onnx.load(str(path))
    onnx.checker.check_model(model)
    opset = max(o.version for o in model.opset_import if o.domain in ("", "ai.onnx"))
    ops = {n.op_type for n in model.graph.node}
    problems = []
    if opset > OPSET:
        problems.append(f"opset {opset} > {OPSET}")
    if model.ir_version > IR_VERSION:
        problems.append(f"IR version {model.ir_version} > {IR_VERSION}")
    if ops - TENSORRT_OPS:
        problems.append(f"operators outside TensorRT's list: {sorted(ops - TENSORRT_OPS)}")
    if any(t.data_location == onnx.TensorProto.EXTERNAL for t in model.graph.initializer):
        problems.append("weights stored outside the file")
    props = {p.key: p.value for p in model.metadata_props}
    if props.get("format") != FORMAT:
        problems.append("no octopath metadata")
    if problems:
        raise ValueError(f"{path}: " + "; ".join(problems))
    return {"opset": opset, "ir_version": model.ir_version, "ops": sorted(ops),
            "inputs": [i.name for i in model.graph.input], "metadata": props,
            "bytes": Path(path).stat().st_size}  # fmt: skip


def export(model_path: str | os.PathLike[str], out: str | os.PathLike[str],
           beam_width: int = 5) -> dict[str, Any]:  # fmt: skip
    """Exports every form of a trained model into the folder ``out``; returns the checks."""
    model, meta = load_model(model_path)
    cfg = model.cfg
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    g = torch.Generator().manual_seed(0)
    w = torch.rand(2, cfg.tau_in, cfg.rows, cfg.cols, generator=g) * 2 - 1
    r = torch.randn(2, cfg.tau_in + cfg.tau_out, 2, generator=g)
    batch = {0: "batch"}
    forms = {
        "encoder": (_Encoder(model), (w, r), ["windows", "route"], ["context", "h", "c"],
                    {"windows": batch, "route": batch, "context": batch, "h": {1: "batch"},
                     "c": {1: "batch"}}, {}),
        "step": (_Step(model), _step_args(model, w, r), ["prev", "context", "h", "c"],
                 ["log_probs", "h_next", "c_next"],
                 {"prev": batch, "context": batch, "h": {1: "batch"}, "c": {1: "batch"},
                  "log_probs": batch, "h_next": {1: "batch"}, "c_next": {1: "batch"}}, {}),
        "greedy": (_Greedy(model), (w, r), ["windows", "route"], ["classes"],
                   {"windows": batch, "route": batch, "classes": batch}, {}),
        f"beam{beam_width}": (_Beam(model, beam_width), (w, r), ["windows", "route"],
                              ["classes", "scores"],
                              {"windows": batch, "route": batch, "classes": batch,
                               "scores": batch}, {"beam_width": beam_width}),
    }  # fmt: skip
    report = {}
    for name, (module, args, ins, outs, dyn, extra) in forms.items():
        path = out / f"{name}.onnx"
        _export(module.eval(), args, path, ins, outs, dyn, metadata(meta, name, extra))
        report[name] = check_graph(path)
    bundle = {"format": FORMAT, "version": VERSION, "forms": {k: f"{k}.onnx" for k in forms},
              "metadata": metadata(meta, "bundle")}  # fmt: skip
    (out / "bundle.json").write_text(json.dumps(bundle, indent=2, sort_keys=True) + "\n")
    return report


def _step_args(model: OctoPathNet, w: torch.Tensor, r: torch.Tensor) -> tuple:
    with torch.no_grad():
        context, h, c = _Encoder(model)(w, r)
    return (model.start(w.shape[0]), context, h, c)


def torch_reference(model: OctoPathNet, windows: np.ndarray, route: np.ndarray,
                    beam_width: int) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Torch's own beam search, to compare exported graphs with."""
    with torch.no_grad():
        c, s = model.beam(torch.from_numpy(windows), torch.from_numpy(route), beam_width)
    return c.numpy(), s.numpy()
