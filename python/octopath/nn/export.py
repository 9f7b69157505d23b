"""ONNX export of a trained OctoPath network, in the shapes the device wants.

Forms (each a self-contained ``.onnx`` with the weights inside):

* ``encoder.onnx`` + ``step.onnx``: the encoder, and one decoder step; beam search runs on the
  host (:class:`octopath.serve.Predictor`), so the beam width is chosen at run time and cells
  can be masked (for example the occupied ones).
* ``greedy.onnx`` and ``beam5.onnx``: the whole decoding unrolled into one graph (fastest, and
  friendly to TensorRT), with each step fused (:class:`_Decoder`) and beam search's top-k taken
  in two stages (:class:`_Beam`).
* ``greedy_int8.onnx`` and ``beam5_int8.onnx``: the same graphs with the output layer
  dynamically quantised to int8 (onnxruntime's ``MatMulInteger``; :func:`quantize`), for
  onnxruntime on the CPU only.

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

from octopath.atomic import write_atomic
from octopath.nn.model import OctoPathNet
from octopath.nn.train import load_model

FORMAT = "octopath-onnx"
VERSION = 1
OPSET = 17
IR_VERSION = 8
TENSORRT_OPS = frozenset(
    """
    Add And ArgMax Cast Clip Concat Constant ConstantOfShape Div Equal Exp Expand Flatten Floor
    GRU Gather GatherElements Gemm Greater Identity LSTM Less Log LogSoftmax MatMul Max Min Mod
    Mul Neg Not Range ReduceSum Relu Reshape ScatterND Shape Sigmoid Slice Softmax Split Squeeze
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


class _Head(nn.Module):
    """The decoder's output logits. With ``fold``, one matrix product: the position head's term
    ``inv · (locate(y) @ posᵀ − ½‖p‖²)`` is linear in ``y`` (see :meth:`OctoPathNet.logits`), so
    it folds into the output layer's weights and bias. Without, for the int8 graphs: only the
    free logits' product ``y @ weight_t`` is quantised (:func:`quantize` picks it by its
    weight), and the located term, whose scale ``inv`` is large (1/σ², σ about a cell), stays in
    float32 as two small products, ``μ = y @ locate_t`` (two columns) and ``μ @ pos_t``."""

    def __init__(self, m: OctoPathNet, fold: bool = True) -> None:
        super().__init__()
        self.located = m.cfg.position_head and not fold
        with torch.no_grad():
            weight, bias = m.out.weight.double(), m.out.bias.double()  # (N, H), (N,)
            if m.cfg.position_head:
                pos = m.class_embed.position.double()
                inv = torch.exp(-2.0 * m.log_sigma.double())
                if fold:
                    weight = weight + inv * pos @ m.locate.weight.double()
                    bias = bias + inv * (pos @ m.locate.bias.double())
                bias = bias - inv * 0.5 * (pos * pos).sum(-1)
                loc = (inv * m.locate.weight.double()).T  # (H, 2)
                self.register_buffer("locate_t", loc.float().contiguous())
                self.register_buffer("locate_b", (inv * m.locate.bias.double()).float())
                self.register_buffer("pos_t", pos.T.float().contiguous())  # (2, N)
        self.register_buffer("weight_t", weight.T.float().contiguous())
        self.register_buffer("bias", bias.float())

    def forward(self, y):
        z = torch.matmul(y, self.weight_t) + self.bias
        if not self.located:
            return z
        mu = torch.matmul(y, self.locate_t) + self.locate_b  # (B, 2)
        return z + torch.matmul(mu, self.pos_t)


class _Cell(nn.Module):
    """One layer of the decoder's LSTM or GRU (PyTorch's equations) written as matrix products,
    so that the part of the input that never changes while decoding (the context, in layer 0)
    is projected once per graph, not once per step (``fixed``), and each step is few operators
    (each costs onnxruntime microseconds of its own, however small): for an LSTM one product of
    ``[x, h]`` with the stacked weights, added to ``fixed`` in the same ``Gemm``, and the gates
    reordered (i, f, o, g) so that one sigmoid and one split cover three of them. ``x`` is the
    layer's changing input."""

    def __init__(self, rnn: nn.Module, layer: int, fixed_from: int) -> None:
        super().__init__()
        self.lstm = isinstance(rnn, nn.LSTM)
        w_ih = getattr(rnn, f"weight_ih_l{layer}").detach()
        w_hh = getattr(rnn, f"weight_hh_l{layer}").detach()
        b_ih = getattr(rnn, f"bias_ih_l{layer}").detach()
        b_hh = getattr(rnn, f"bias_hh_l{layer}").detach()
        self.hidden = hidden = w_hh.shape[1]
        if self.lstm:  # PyTorch's (i, f, g, o) as (i, f, o, g); both biases add to every gate
            order = torch.cat([torch.arange(2 * hidden), torch.arange(3 * hidden, 4 * hidden),
                               torch.arange(2 * hidden, 3 * hidden)])  # fmt: skip
            w_ih, w_hh, b = w_ih[order], w_hh[order], (b_ih + b_hh)[order]
            self.register_buffer("w_xh", torch.cat([w_ih[:, :fixed_from], w_hh], 1).T.contiguous())
            self.register_buffer("w_fixed", w_ih[:, fixed_from:].T.contiguous())
            self.register_buffer("b_fixed", b)
            return
        # GRU: the candidate gate's recurrent bias sits inside r * (...), so h has its own product
        self.register_buffer("w_x", w_ih[:, :fixed_from].T.contiguous())
        self.register_buffer("w_fixed", w_ih[:, fixed_from:].T.contiguous())
        self.register_buffer("w_h", w_hh.T.contiguous())
        self.register_buffer("b_fixed", b_ih + torch.cat([b_hh[: 2 * hidden],
                                                          0 * b_hh[2 * hidden :]]))  # fmt: skip
        self.register_buffer("b_h", torch.cat([0 * b_hh[: 2 * hidden], b_hh[2 * hidden :]]))

    def fixed(self, rest: torch.Tensor | None) -> torch.Tensor:
        """The step-invariant part of the gates."""
        if rest is None or self.w_fixed.shape[0] == 0:
            return self.b_fixed
        return torch.matmul(rest, self.w_fixed) + self.b_fixed

    def forward(self, x, fixed, h, c):
        n = self.hidden
        if self.lstm:
            return self.gates(torch.addmm(fixed, torch.cat([x, h], -1), self.w_xh), c)
        rzx, nx = (torch.matmul(x, self.w_x) + fixed).split([2 * n, n], -1)
        rzh, nh = (torch.matmul(h, self.w_h) + self.b_h).split([2 * n, n], -1)
        r, z = torch.sigmoid(rzx + rzh).split([n, n], -1)
        cand = torch.tanh(nx + r * nh)
        return cand + z * (h - cand), c

    def gates(self, g, c):
        """An LSTM's output and cell state from its gates' pre-activations ``g`` (i, f, o, g)."""
        n = self.hidden
        ifo, cand = g.split([3 * n, n], -1)
        i, f, o = torch.sigmoid(ifo).split([n, n, n], -1)
        c = f * c + i * torch.tanh(cand)
        return o * torch.tanh(c), c


class _Decoder(nn.Module):
    """What the unrolled graphs repeat at every step, fused: one gather for the class embedding
    (its table plus the linear map of each cell's position, summed once here), the recurrent
    cells with the context's projection taken once (:class:`_Cell`), and the folded output layer
    (:class:`_Head`). Returns logits, not log-probabilities: their order is the same, so greedy
    decoding needs no softmax at all and beam search only each row's normaliser. The states are
    lists of ``(B, H)``, one per layer, so that the unrolled graphs never stack and slice them."""

    def __init__(self, m: OctoPathNet, fold: bool = True) -> None:
        super().__init__()
        cfg = m.cfg
        with torch.no_grad():
            e = m.class_embed
            table = e.table.weight + e.from_position(e.position)
        self.register_buffer("embed", table.contiguous())
        self.cells = nn.ModuleList(
            _Cell(m.decoder, i, cfg.class_embed if i == 0 else cfg.hidden)
            for i in range(cfg.layers)
        )
        self.head = _Head(m, fold)

    def fixed(self, context: torch.Tensor) -> list[torch.Tensor]:
        """The gates' step-invariant parts, once per graph."""
        return [cell.fixed(context if i == 0 else None) for i, cell in enumerate(self.cells)]

    def forward(self, prev, fixed, hs, cs):
        """Previous classes ``(B,)``, :meth:`fixed`, states (lists of ``(B, H)``) → logits
        ``(B, N)`` and the next states."""
        x = self.embed[prev]
        hs, cs = list(hs), list(cs)
        for i, cell in enumerate(self.cells):
            x, cs[i] = cell(x, fixed[i], hs[i], cs[i])
            hs[i] = x
        return self.head(x), hs, cs


def _layers(state) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
    """(h, c) of an LSTM state, (h, zeros) of a GRU's, each as a list of layers."""
    h, c = state if isinstance(state, tuple) else (state, torch.zeros_like(state))
    return [h[i] for i in range(len(h))], [c[i] for i in range(len(c))]


class _Step(nn.Module):
    """One decoder step for the host's beam search: log-probabilities over all classes (the
    host may mask cells before ranking), through the same fused step as the unrolled graphs."""

    def __init__(self, m: OctoPathNet) -> None:
        super().__init__()
        self.m, self.dec = m, _Decoder(m)

    def forward(self, prev, context, h, c):
        hs, cs = _layers((h, c))
        z, hs, cs = self.dec(prev, self.dec.fixed(context), hs, cs)
        return torch.log_softmax(z, dim=-1), torch.stack(hs), torch.stack(cs)


class _Greedy(nn.Module):
    def __init__(self, m: OctoPathNet, fold: bool = True) -> None:
        super().__init__()
        self.m, self.dec = m, _Decoder(m, fold)

    def forward(self, windows, route):
        context, state = self.m.encode(windows, route)
        hs, cs = _layers(state)
        fixed = self.dec.fixed(context)
        prev = self.m.start(windows.shape[0])
        out = []
        for _ in range(self.m.cfg.tau_out):
            z, hs, cs = self.dec(prev, fixed, hs, cs)
            prev = z.argmax(dim=-1)  # argmax of the logits is argmax of the log-softmax
            out.append(prev)
        return _steps(out)


def _steps(out: list[torch.Tensor]) -> torch.Tensor:
    """Each step's classes ``(B,)`` as ``(B, steps)``: one Concat and a transpose, not an
    Unsqueeze per step."""
    return torch.cat(out).reshape(len(out), -1).transpose(0, 1)


class _Beam(nn.Module):
    """:func:`octopath.nn.model.beam_search`, to the same classes, with less work per step:

    * a two-stage top-k: the ``width`` best extensions overall are among each beam's own
      ``width`` best classes, so each step ranks only those ``width²`` candidates
      (:meth:`ranked`);
    * each beam's log-probabilities in one ``LogSoftmax``, then its top-k: measured faster
      than the top-k of the logits with the normaliser ``max + log Σ exp(z − max)`` written
      out in five operators (``benches/bench_network.py``, "decoder step");
    * the first step runs once per sample, not once per beam: every beam starts from the same
      state, and the reference's extra beams (score −1e9) can never win it;
    * the history is one ``(B·K, t)`` tensor, reordered by one gather per step.

    Ties break as in the reference, the lower (beam, class) first (ONNX ``TopK`` is stable)."""

    def __init__(self, m: OctoPathNet, width: int, fold: bool = True) -> None:
        super().__init__()
        self.m, self.width, self.dec = m, width, _Decoder(m, fold)

    def ranked(self, z: torch.Tensor, k: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Each row's ``k`` best log-probabilities ``(R, k)``, best first, and their classes,
        from the logits ``z`` ``(R, N)``."""
        return torch.log_softmax(z, dim=1).topk(k, dim=1)

    def extend(
        self, scores: torch.Tensor, z: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """One step of the search: from the beams' scores ``(B·K, 1)`` and logits ``(B·K, N)``,
        the ``K`` best extensions of each sample, best first: their scores ``(B, K)``, parent
        beams ``(B, K)`` and classes ``(B·K,)``."""
        k, kk = self.width, min(self.width, self.m.cfg.num_classes)
        top, cls = self.ranked(z, kk)  # (B*K, kk), each row best first
        total = (scores + top).reshape(-1, k * kk)
        best, idx = total.topk(k, dim=1)
        parent = torch.div(idx, kk, rounding_mode="trunc")  # idx >= 0: trunc is floor
        return best, parent, cls.reshape(-1, k * kk).gather(1, idx).reshape(-1)

    def forward(self, windows, route):
        m, k = self.m, self.width
        b = windows.shape[0]
        context, state = m.encode(windows, route)
        hs, cs = _layers(state)
        fixed = self.dec.fixed(context)
        z, hs, cs = self.dec(m.start(b), fixed, hs, cs)
        top, cls = self.ranked(z, k)  # needs width <= N, as the reference's first step does
        scores = top.reshape(-1, 1)  # (B*K, 1); -1, not b: no shape ops
        prev = cls.reshape(-1)
        hs = [t.repeat_interleave(k, dim=0) for t in hs]
        cs = [t.repeat_interleave(k, dim=0) for t in cs]
        fixed = [f.repeat_interleave(k, dim=0) if f.dim() == 2 else f for f in fixed]
        base = (torch.arange(b) * k)[:, None]
        history = prev[:, None]
        for _ in range(m.cfg.tau_out - 1):
            z, hs, cs = self.dec(prev, fixed, hs, cs)
            best, parent, prev = self.extend(scores, z)
            scores = best.reshape(-1, 1)
            rows = (base + parent).reshape(-1)
            hs = [t.index_select(0, rows) for t in hs]
            cs = [t.index_select(0, rows) for t in cs]
            history = torch.cat([history.index_select(0, rows), prev[:, None]], dim=1)
        return history.reshape(-1, k, m.cfg.tau_out), scores.reshape(-1, k)


def metadata(
    meta: dict[str, Any], form: str, extra: dict[str, Any] | None = None
) -> dict[str, str]:
    """The ``metadata_props`` of an exported graph (string values; JSON where structured)."""
    ds = meta["dataset"]
    props = {
        "format": FORMAT, "version": str(VERSION), "form": form, "precision": "float32",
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

    def write(tmp: Path) -> None:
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

    write_atomic(path, write)
    write_atomic(path.with_suffix(".json"), json.dumps(props, indent=2, sort_keys=True) + "\n")


def check_graph(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Checks an exported file for the device: ONNX checker, opset ≤ 17, IR ≤ 8, TensorRT ops
    (float graphs), weights inside, metadata present. Returns what it found; raises
    ``ValueError`` otherwise."""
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
    int8 = {p.key: p.value for p in model.metadata_props}.get("precision") == "int8"
    if ops - TENSORRT_OPS and not int8:  # int8 graphs use onnxruntime's own operators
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


def has_vnni() -> bool:
    """Whether this CPU has the VNNI int8 dot-product instructions (``/proc/cpuinfo``; False
    where that cannot be read)."""
    try:
        flags = Path("/proc/cpuinfo").read_text()
    except OSError:
        return False
    return any(f in flags.split() for f in ("avx512_vnni", "avx_vnni"))


PARTS = ("head", "cells", "encoder")
"""The parts of an unrolled graph :func:`quantize` can quantise: the output layer's free logits
(the ``MatMul`` by ``head.weight_t``; the located term's two small products stay float32), the
recurrent cells (``/cells.``), and the encoder (every other ``MatMul``; see :class:`_Decoder`)."""


def _part(node: Any) -> str | None:
    if "/head" in node.name:
        return "head" if any(i.endswith("head.weight_t") for i in node.input) else None
    return "cells" if "/cells." in node.name else "encoder"


def _rejoin_gemms(model: Any) -> int:
    """Puts back each ``Gemm`` that onnxruntime's dynamic quantiser split into ``<name>_MatMul``
    + ``<name>_Add`` and then left in float32 (it splits every ``Gemm`` before choosing; the
    cells' one, whose addend is the per-sample context projection, onnxruntime's own fusion
    does not rejoin): one operator per step instead of two. Returns how many it rejoined."""
    import onnx

    graph = model.graph
    users: dict[str, int] = {}
    for n in graph.node:
        for i in n.input:
            users[i] = users.get(i, 0) + 1
    outputs = {o.name for o in graph.output}
    adds = {n.name: n for n in graph.node if n.op_type == "Add"}
    nodes, dropped, rejoined = [], set(), 0
    for n in graph.node:
        add = adds.get(n.name[: -len("_MatMul")] + "_Add") if n.name.endswith("_MatMul") else None
        if (n.op_type != "MatMul" or add is None or users.get(n.output[0]) != 1
                or n.output[0] in outputs or n.output[0] not in add.input):  # fmt: skip
            nodes.append(n)
            continue
        addend = add.input[1] if add.input[0] == n.output[0] else add.input[0]
        nodes.append(onnx.helper.make_node("Gemm", [*n.input, addend], list(add.output),
                                           name=n.name[: -len("_MatMul")]))  # fmt: skip
        dropped.add(add.name)
        rejoined += 1
    del graph.node[:]
    graph.node.extend(n for n in nodes if n.name not in dropped)
    return rejoined


def quantize(src: str | os.PathLike[str], dst: str | os.PathLike[str],
             unsigned: bool | None = None, parts: tuple[str, ...] = ("head",),
             reduce_range: bool = False) -> None:  # fmt: skip
    """Writes ``dst``, the int8 form of the exported unrolled graph ``src``: onnxruntime's
    dynamic quantisation (weights per output channel, activations at run time, so no
    calibration data) of the output layer's free logits, each step's ``MatMul`` by
    ``head.weight_t`` (:class:`_Head`, unfolded), which is four fifths of the weights read per
    step; its ``MatMulInteger`` reads a quarter of the bytes. The rest stays float32, by measurement
    on a trained model (``benches/bench_network.py``, "int8 parts"): quantising the recurrent
    cells and the encoder too (the window embedding and the context's projection, run once,
    whose error reaches every step) changes the best trajectory of several times more samples.

    ``unsigned`` weights (uint8) by default where the CPU lacks VNNI: there onnxruntime's int8
    kernels multiply uint8 by int8 with AVX2's saturating 16-bit multiply-add (full-range
    int8 weights gave garbage on this AVX2 EPYC, and 7-bit ``reduce_range`` ones lost agreement),
    while uint8 × uint8 widens first. ``parts`` (of :data:`PARTS`) quantises others, and
    ``reduce_range`` (7-bit weights) is onnxruntime's remedy for that saturation, to measure.
    The float32 ``Gemm``s the quantiser splits come back whole (:func:`_rejoin_gemms`). The
    metadata is the source's, with form ``<form>_int8``, ``precision`` int8, and what was
    quantised how."""
    import onnx
    from onnxruntime.quantization import QuantType, quantize_dynamic

    src, dst = Path(src), Path(dst)
    u8 = not has_vnni() if unsigned is None else unsigned
    if set(parts) - set(PARTS):
        raise ValueError(f"parts must be among {sorted(PARTS)}, got {parts}")
    # the quantiser splits a Gemm (the cells') into <name>_MatMul + <name>_Add before it looks
    nodes = [n.name if n.op_type == "MatMul" else f"{n.name}_MatMul"
             for n in onnx.load(str(src)).graph.node
             if n.op_type in ("MatMul", "Gemm") and _part(n) in parts]  # fmt: skip
    if not nodes:
        raise ValueError(f"{src}: no MatMul of {parts} to quantise (not an unrolled graph?)")
    props = {p.key: p.value for p in onnx.load(str(src), load_external_data=False).metadata_props}
    props.update(
        form=f"{props['form']}_int8",
        precision="int8",
        weights=("uint8" if u8 else "int8") + (" (7-bit)" if reduce_range else ""),
        quantised=",".join(parts),
    )

    def write(tmp: Path) -> None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            quantize_dynamic(str(src), str(tmp), op_types_to_quantize=["MatMul"],
                             per_channel=True,
                             weight_type=QuantType.QUInt8 if u8 else QuantType.QInt8,
                             nodes_to_quantize=nodes, reduce_range=reduce_range)  # fmt: skip
        model = onnx.load(str(tmp))
        _rejoin_gemms(model)
        model.ir_version = min(model.ir_version, IR_VERSION)
        del model.metadata_props[:]
        for k, v in props.items():
            entry = model.metadata_props.add()
            entry.key, entry.value = k, v
        onnx.save(model, str(tmp))

    write_atomic(dst, write)
    write_atomic(dst.with_suffix(".json"), json.dumps(props, indent=2, sort_keys=True) + "\n")


def export(model_path: str | os.PathLike[str], out: str | os.PathLike[str],
           beam_width: int = 5, int8: bool = True) -> dict[str, Any]:  # fmt: skip
    """Exports every form of a trained model into the folder ``out`` (with ``int8``, also the
    quantised unrolled graphs); returns the checks."""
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
    if int8:  # from graphs whose located term stays out of the quantised product (_Head)
        unfolded = {"greedy": _Greedy(model, fold=False),
                    f"beam{beam_width}": _Beam(model, beam_width, fold=False)}  # fmt: skip
        for name, module in unfolded.items():
            _, args, ins, outs, dyn, extra = forms[name]
            src = out / f".{name}_unfolded.onnx"
            _export(module.eval(), args, src, ins, outs, dyn, metadata(meta, name, extra))
            quantize(src, out / f"{name}_int8.onnx")
            src.unlink()
            src.with_suffix(".json").unlink()
            report[f"{name}_int8"] = check_graph(out / f"{name}_int8.onnx")
    bundle = {"format": FORMAT, "version": VERSION, "forms": {k: f"{k}.onnx" for k in report},
              "metadata": metadata(meta, "bundle")}  # fmt: skip
    write_atomic(out / "bundle.json", json.dumps(bundle, indent=2, sort_keys=True) + "\n")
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
