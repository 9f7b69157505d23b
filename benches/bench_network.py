"""The OctoPath network at the paper's size (64 x 64 grid, 256 units), batch 1.

* Greedy decoding first (issue 19's <= 2 ms): today's graphs against the previous export's
  and against a fused step tried and not adopted, session.run and Predictor.predict, paired
  in one round-robin, 2 threads, with and without spinning; and what one small operator
  costs without the profiler.
* Latency: onnxruntime (the graphs as first exported, today's fused float32 graphs, and their
  int8 forms) against eager torch (``OctoPathNet.greedy`` / ``OctoPathNet.beam``) in the same
  run, 1 and 2 threads, measured round-robin so that every variant sees the same load; medians
  and minimums (on this shared machine the minimum is the closer to the idle cost).
* Where the time goes: onnxruntime's profiler, per graph and per operator, and how many
  operators each graph runs (each costs microseconds of its own, however small its tensors).
* The targets, from the latency table: beam 5 and greedy, 2 threads, float32 and int8.
* Every millisecond accounted for: the profiler's per-node minima summed by part (output layer,
  the LSTM's gate product and element-wise ops, the encoder, ranking, shape ops), as shares of
  the plain run, at 1 and 2 threads; the operators each graph runs; the Python side of
  Predictor.predict; and whether onnxruntime splits the output layer's product over two
  threads (one Gemm against column halves, on intra-op threads and with ORT_PARALLEL).
* The decoder's step: ways to rank a beam step, in paired CPU time on one thread (the
  calling thread's own time, which the other processes' load does not inflate), and the
  output layer's product alone in float32 and int8, the floor of each step.
* Session options, chosen by measurement: optimisation level, the memory arena, IO binding
  with pre-allocated outputs, beam search on the host over the one-step graph; then intra-op
  threads 1 and 2, with and without spinning, in wall and CPU time (a planner sharing two
  cores with the mapper should not spin).
* int8 agreement: a model trained here on simulated drives, float32 against int8 on its
  held-out samples (share with the identical best trajectory, RMSE to the driven path).
* Training throughput and model size (the planning cycle is bench_cycle.py's, through
  octopath.LocalPlanner).

Targets (issue 19): beam 5, 2 threads, <= 3 ms float32 and <= 2 ms int8, >= 4x eager torch;
greedy <= 2 ms; int8 agreement >= 98 %. The timing tools (sessions, the profiler, the
accounting) are in ``onnx_timing.py``.
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import torch
from onnx_timing import accounting, breakdown, head_threads, op_overhead, profile, session

from octopath.data.dataset import DatasetConfig, build_dataset, load_split
from octopath.nn import export as onnx_export
from octopath.nn.export import IR_VERSION, export
from octopath.nn.model import ModelConfig, OctoPathNet, beam_search
from octopath.nn.train import TrainConfig, load_model, train
from octopath.serve import Predictor
from octopath.testing.drives import write_drive


def round_robin(fns: dict[str, object],
                repeats: int = 40) -> dict[str, tuple[float, float, float]]:  # fmt: skip
    """Median wall and CPU (process) time and minimum wall time in ms of each callable, calling
    them in turn so that a changing machine load falls on all of them alike (the minimum, a
    call that no other process interrupted, is the closer to the idle machine's cost)."""
    for fn in fns.values():
        fn()
    wall: dict[str, list[float]] = {k: [] for k in fns}
    cpu: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            c0, t0 = time.process_time(), time.perf_counter()
            fn()
            wall[k].append(time.perf_counter() - t0)
            cpu[k].append(time.process_time() - c0)
    return {k: (1e3 * float(np.median(wall[k])), 1e3 * float(np.median(cpu[k])),
                1e3 * min(wall[k])) for k in fns}  # fmt: skip


class _FirstGreedy(torch.nn.Module):
    def __init__(self, m: OctoPathNet) -> None:
        super().__init__()
        self.m = m

    def forward(self, windows, route):
        return self.m.greedy(windows, route)


class _FirstBeam(torch.nn.Module):
    def __init__(self, m: OctoPathNet) -> None:
        super().__init__()
        self.m = m

    def forward(self, windows, route):
        return beam_search(self.m, windows, route, 5)


def first_graphs(model: OctoPathNet, out: Path) -> dict[str, Path]:
    """The unrolled graphs as the first export wrote them (the model's own decoding traced),
    to measure today's against."""
    cfg = model.cfg
    w = torch.zeros(1, cfg.tau_in, cfg.rows, cfg.cols)
    r = torch.zeros(1, cfg.tau_in + cfg.tau_out, 2)
    paths = {}
    for name, module, outs in (("greedy", _FirstGreedy(model), ["classes"]),
                               ("beam5", _FirstBeam(model), ["classes", "scores"])):  # fmt: skip
        paths[name] = out / f"first_{name}.onnx"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            torch.onnx.export(module.eval(), (w, r), str(paths[name]), opset_version=17,
                              input_names=["windows", "route"], output_names=outs,
                              dynamo=False)  # fmt: skip
    return paths


def latency(model: OctoPathNet, onnx: Path, first: dict[str, Path], w, r) -> list[str]:
    """The latency table: every decoding, 1 and 2 threads, round-robin."""
    tw, tr = torch.from_numpy(w[None]), torch.from_numpy(r[None])
    feeds = {"windows": w[None], "route": r[None]}
    rows = ["Each cell: wall median / minimum of 60 calls, round-robin, and the process's CPU "
            "time (all threads), median, in brackets (ms).", "",
            "| decoding, threads | first export | float32 | int8 | eager torch "
            "| float32 vs torch (medians) | int8 vs torch |",
            "|---|---|---|---|---|---|---|"]  # fmt: skip
    found = {}
    for threads in (1, 2):
        torch.set_num_threads(threads)
        f32 = Predictor(onnx, threads=threads)
        i8 = Predictor(onnx, threads=threads, precision="int8")
        for name, k in (("greedy", 1), ("beam 5", 5)):
            old = session(first["greedy" if k == 1 else "beam5"], threads)
            t = round_robin({
                "first": lambda s=old: s.run(None, feeds),
                "f32": lambda p=f32, k=k: p.predict(w, r, beam_width=k),
                "int8": lambda p=i8, k=k: p.predict(w, r, beam_width=k),
                "torch": (lambda: model.greedy(tw, tr)) if k == 1 else
                         (lambda: model.beam(tw, tr, 5)),
            }, repeats=60)  # fmt: skip
            ms = {key: v[0] for key, v in t.items()}
            found.update({(name, threads, key): v for key, v in t.items()})
            cell = {key: f"{v[0]:.2f} / {v[2]:.2f} ({v[1]:.2f})" for key, v in t.items()}
            rows.append(f"| {name}, {threads} | {cell['first']} | {cell['f32']} | "
                        f"{cell['int8']} | {cell['torch']} | {ms['torch'] / ms['f32']:.1f}x | "
                        f"{ms['torch'] / ms['int8']:.1f}x |")  # fmt: skip
    return [*rows, "", *targets(found)]


TARGETS = (("beam 5", 2, "f32", 3.0), ("beam 5", 2, "int8", 2.0), ("greedy", 2, "f32", 2.0),
           ("greedy", 2, "int8", 2.0))  # fmt: skip
"""Issue 19's targets: (decoding, intra-op threads, precision, median ms); and >= 4x torch."""


def targets(found: dict) -> list[str]:
    """The targets against the latency table's figures (Predictor.predict, batch 1)."""
    rows = [
        "| target (issue 19) | median (ms) | minimum (ms) | CPU, median (ms) "
        "| eager torch, median (ms) | vs torch | met? |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, threads, precision, goal in TARGETS:
        wall, cpu, low = found[name, threads, precision]
        torch_ms = found[name, threads, "torch"][0]
        met = "yes" if wall <= goal else "on the minimum only" if low <= goal else "no"
        met += "" if torch_ms >= 4 * wall else ", under 4x torch"
        what = "float32" if precision == "f32" else precision
        rows.append(f"| {name} {what}, {threads} threads, <= {goal:.0f} ms and >= 4x torch | "
                    f"{wall:.2f} | {low:.2f} | {cpu:.2f} | {torch_ms:.2f} | "
                    f"{torch_ms / wall:.1f}x | {met} |")  # fmt: skip
    return rows


def load_share(onnx: Path, feeds: dict, rounds: int = 3, calls: int = 40) -> list[str]:
    """How much of the latency is the machine's load: the graphs as the Predictor runs them, in
    a few rounds of round-robin calls, each round's median wall time, the minimum over all, and
    on one thread the calling thread's own CPU time (which the time other processes take the
    core does not inflate)."""
    graphs = {"greedy float32": "greedy", "beam 5 float32": "beam5", "greedy int8": "greedy_int8",
              "beam 5 int8": "beam5_int8"}  # fmt: skip
    sessions = {(name, threads): session(onnx / f"{form}.onnx", threads)
                for name, form in graphs.items() for threads in (1, 2)}  # fmt: skip
    for s in sessions.values():
        s.run(None, feeds)
    wall: dict = {k: [[] for _ in range(rounds)] for k in sessions}
    cpu: dict = {k: [] for k in sessions}
    for r in range(rounds):
        for _ in range(calls):
            for k, s in sessions.items():
                c0, t0 = time.thread_time(), time.perf_counter()
                s.run(None, feeds)
                wall[k][r].append(1e3 * (time.perf_counter() - t0))
                cpu[k].append(1e3 * (time.thread_time() - c0))
    rows = [f"| graph, intra-op threads | wall, median of each of {rounds} rounds (ms) "
            "| wall, minimum (ms) | CPU of the calling thread, median (ms) |",
            "|---|---|---|---|"]  # fmt: skip
    for (name, threads), rs in wall.items():
        medians = " / ".join(f"{np.median(x):.2f}" for x in rs)
        own = f"{np.median(cpu[name, threads]):.2f}" if threads == 1 else "-"
        rows.append(f"| {name}, {threads} | {medians} | {min(min(x) for x in rs):.2f} | {own} |")
    return rows


def options(onnx: Path, feeds: dict) -> list[str]:
    """Session options on the beam-5 float32 graph, 2 threads, round-robin."""
    import onnxruntime as ort

    path = onnx / "beam5.onnx"
    variants = {
        "Predictor's: level all, no spinning, arena on": session(path, 2),
        "optimisation level basic": session(path, 2, level="basic"),
        "optimisation level extended": session(path, 2, level="extended"),
        "memory arena off": session(path, 2, arena=False),
    }
    fns = {k: (lambda s=s: s.run(None, feeds)) for k, s in variants.items()}
    host = Predictor(onnx, threads=2)
    fns["one step graph, beam search on the host"] = lambda: host._host_beam(
        feeds["windows"], feeds["route"], 5, None
    )
    s = variants["Predictor's: level all, no spinning, arena on"]
    bind = s.io_binding()
    for name, value in feeds.items():
        bind.bind_cpu_input(name, value)
    classes, scores = s.run(None, feeds)
    for name, like in (("classes", classes), ("scores", scores)):
        bind.bind_ortvalue_output(name, ort.OrtValue.ortvalue_from_numpy(np.empty_like(like)))
    fns["IO binding, pre-allocated outputs"] = lambda: s.run_with_iobinding(bind)
    t = round_robin(fns, repeats=40)
    base = t["Predictor's: level all, no spinning, arena on"]
    rows = ["| session option (beam 5 float32, 2 threads) | wall (ms) | CPU, all threads (ms) "
            "| wall vs Predictor's |", "|---|---|---|---|"]  # fmt: skip
    for k, (wall, cpu, _) in t.items():
        rows.append(f"| {k} | {wall:.2f} | {cpu:.2f} | {wall / base[0]:.2f}x |")
    return rows


def threads_spinning(onnx: Path, feeds: dict) -> list[str]:
    """Intra-op threads and spinning, wall and CPU time (of all threads), round-robin: spinning
    trades CPU the mapper needs for the wake-up latency of the second thread."""
    graphs = {"greedy float32": "greedy", "beam 5 float32": "beam5", "greedy int8": "greedy_int8",
              "beam 5 int8": "beam5_int8"}  # fmt: skip
    fns = {}
    for name, form in graphs.items():
        for threads in (1, 2):
            for spin in (False, True):
                s = session(onnx / f"{form}.onnx", threads, spin=spin)
                fns[name, threads, spin] = lambda s=s: s.run(None, feeds)
    t = round_robin(fns, repeats=30)
    rows = ["Sixteen sessions in turn, each with its own copy of the weights: they evict each "
            "other from the cache, so compare within this table only.", "",
            "| graph, intra-op threads | wall, no spinning (ms) | CPU, no spinning (ms) "
            "| wall, spinning (ms) | CPU, spinning (ms) |", "|---|---|---|---|---|"]  # fmt: skip
    for name in graphs:
        for threads in (1, 2):
            (w0, c0, _), (w1, c1, _) = t[name, threads, False], t[name, threads, True]
            rows.append(f"| {name}, {threads} | {w0:.2f} | {c0:.2f} | {w1:.2f} | {c1:.2f} |")
    return rows


def paired_cpu(paths: dict[str, Path], feeds: dict, repeats: int = 150) -> dict[str, tuple]:
    """Each graph's CPU time on one intra-op thread (the calling thread's own, so that the time
    other processes take the core from it is not counted), the graphs run back to back in
    alternating order; returns each graph's median (ms) and the median of its per-round ratio
    to the first graph's (the pairs see the same cache and load)."""
    sessions = {k: session(p, 1) for k, p in paths.items()}
    for s in sessions.values():
        s.run(None, feeds)
    names = list(sessions)
    cpu = np.zeros((repeats, len(names)))
    for i in range(repeats):
        for j in range(len(names)) if i % 2 == 0 else reversed(range(len(names))):
            c0 = time.thread_time()
            sessions[names[j]].run(None, feeds)
            cpu[i, j] = 1e3 * (time.thread_time() - c0)
    return {k: (float(np.median(cpu[:, j])), float(np.median(cpu[:, j] / cpu[:, 0])))
            for j, k in enumerate(names)}  # fmt: skip


class _MaxBeam(onnx_export._Beam):
    """The beam graph as the previous export ranked: top-k of the logits, and the normaliser
    ``max + log Σ exp(z − max)`` written out in five operators."""

    def ranked(self, z, k):
        top, cls = z.topk(k, dim=1)
        best = top[:, :1]
        return (top - best) - torch.log(torch.exp(z - best).sum(dim=1, keepdim=True)), cls


class _BlockBeam(onnx_export._Beam):
    """Top-k by blocks (the grid's rows), exact: each of the k best classes lies in a block
    whose maximum is among the k best blocks' maxima, so a top-k of the 64 maxima, those blocks
    gathered in index order (ties stay lower first) and a top-k of their k * 64 classes."""

    def ranked(self, z, k):
        rows, cols = self.m.cfg.rows, self.m.cfg.cols
        blocks = torch.log_softmax(z, dim=1).reshape(-1, rows, cols)
        _, which = blocks.amax(dim=2).topk(k, dim=1)
        which = which.float().topk(k, dim=1, largest=False)[0].long()  # index order
        cand = blocks.gather(1, which[:, :, None].expand(-1, -1, cols)).reshape(-1, k * cols)
        top, j = cand.topk(k, dim=1)
        return top, which.gather(1, torch.div(j, cols, rounding_mode="trunc")) * cols + j % cols


class _OneTopKBeam(onnx_export._Beam):
    """One top-k per step over all ``K · N`` (beam, class) sums, as the reference ranks: no
    per-beam top-k first, so three operators fewer per step but a top-k over 20,480 values."""

    def extend(self, scores, z):
        k, n = self.width, self.m.cfg.num_classes
        total = (scores + torch.log_softmax(z, dim=1)).reshape(-1, k * n)
        best, idx = total.topk(k, dim=1)
        parent = torch.div(idx, n, rounding_mode="trunc")
        return best, parent, (idx - parent * n).reshape(-1)


def decoder_step(model: OctoPathNet, meta: dict, onnx: Path, root: Path, feeds: dict) -> list[str]:
    """Ways to rank each beam step, each exported and checked against today's graph, in
    paired CPU time."""
    cfg = model.cfg
    args = (torch.zeros(1, cfg.tau_in, cfg.rows, cfg.cols),
            torch.zeros(1, cfg.tau_in + cfg.tau_out, 2))  # fmt: skip
    props = onnx_export.metadata(meta, "beam5", {"beam_width": 5})
    paths = {"top-k of the logits, normaliser in five operators (the previous export)":
             root / "beam5_max.onnx"}  # fmt: skip
    onnx_export._export(_MaxBeam(model, 5).eval(), args, paths[next(iter(paths))],
                        ["windows", "route"], ["classes", "scores"], {}, props)  # fmt: skip
    paths["the previous export again, a second session (the noise of this table)"] = (
        root / "beam5_max.onnx"
    )
    paths["LogSoftmax, then top-k (today's beam5.onnx)"] = onnx / "beam5.onnx"
    paths["LogSoftmax, top-k by blocks of a grid row"] = root / "beam5_blocks.onnx"
    onnx_export._export(_BlockBeam(model, 5).eval(), args, root / "beam5_blocks.onnx",
                        ["windows", "route"], ["classes", "scores"], {}, props)  # fmt: skip
    paths["LogSoftmax, one top-k over all K x N sums (the reference's ranking)"] = (
        root / "beam5_one.onnx"
    )
    onnx_export._export(_OneTopKBeam(model, 5).eval(), args, root / "beam5_one.onnx",
                        ["windows", "route"], ["classes", "scores"], {}, props)  # fmt: skip
    paths["today's beam5_int8.onnx"] = onnx / "beam5_int8.onnx"
    want = session(onnx / "beam5.onnx", 1).run(None, feeds)
    for p in paths.values():  # every variant decodes the same beams
        got = session(p, 1).run(None, feeds)
        assert p.name.endswith("_int8.onnx") or np.array_equal(got[0], want[0]), p
    t = paired_cpu(paths, feeds, repeats=250)
    rows = ["| beam 5 step, ranked by (1 intra-op thread) | CPU time, median (ms) "
            "| vs the previous export (median of paired ratios) |", "|---|---|---|"]  # fmt: skip
    rows += [f"| {k} | {ms:.2f} | {ratio:.3f} |" for k, (ms, ratio) in t.items()]
    return rows


def head_alone(steps: int = 10) -> list[str]:
    """The output layer's product alone (256 x 4096, as the unrolled graphs run it ten times):
    float32 and onnxruntime's int8 kernels, for greedy's one row and beam search's five."""
    import onnxruntime as ort
    from onnx import TensorProto, helper, numpy_helper

    rng = np.random.default_rng(0)
    hidden, classes = 256, 4096
    weight = (rng.standard_normal((hidden, classes)) * 0.05).astype(np.float32)

    def graph(rows: int, precision: str) -> bytes:
        inits = [numpy_helper.from_array(np.array(v, np.int64), n)
                 for n, v in (("start", [0]), ("end", [hidden]), ("axis", [1]))]  # fmt: skip
        if precision == "float32":
            inits.append(numpy_helper.from_array(weight, "w"))
        else:  # per class, as quantize() does: uint8 about 128, or 7-bit int8 about 0
            top = 63 if precision == "int8 (7-bit)" else 127
            scale = np.abs(weight).max(0) / top
            q = np.round(weight / scale)
            q, zero = ((q + 128).astype(np.uint8), np.full(classes, 128, np.uint8)) if top == 127 \
                else (q.astype(np.int8), np.zeros(classes, np.int8))  # fmt: skip
            inits += [numpy_helper.from_array(q, "wq"),
                      numpy_helper.from_array(scale.astype(np.float32), "ws"),
                      numpy_helper.from_array(zero, "wz")]  # fmt: skip
        nodes, x = [], "x"
        for i in range(steps):  # each product's input is the previous one's first columns
            if precision == "float32":
                nodes.append(helper.make_node("MatMul", [x, "w"], [f"z{i}"]))
            else:
                nodes.append(helper.make_node("DynamicQuantizeMatMul", [x, "wq", "ws", "wz"],
                                              [f"z{i}"], domain="com.microsoft"))  # fmt: skip
            nodes.append(helper.make_node("Slice", [f"z{i}", "start", "end", "axis"], [f"x{i}"]))
            x = f"x{i}"
        value = helper.make_tensor_value_info
        g = helper.make_graph(nodes, "head", [value("x", TensorProto.FLOAT, [rows, hidden])],
                              [value(x, TensorProto.FLOAT, None)], inits)  # fmt: skip
        opsets = [helper.make_opsetid("", 17), helper.make_opsetid("com.microsoft", 1)]
        m = helper.make_model(g, opset_imports=opsets)
        m.ir_version = IR_VERSION
        return m.SerializeToString()

    o = ort.SessionOptions()
    o.intra_op_num_threads = o.inter_op_num_threads = 1
    o.add_session_config_entry("session.intra_op.allow_spinning", "0")
    precisions = ("float32", "uint8", "int8 (7-bit)")
    runs = {}
    for rows in (1, 5):
        x = rng.standard_normal((rows, hidden)).astype(np.float32)
        for precision in precisions:
            s = ort.InferenceSession(graph(rows, precision), o, providers=["CPUExecutionProvider"])
            runs[rows, precision] = lambda s=s, x=x: s.run(None, {"x": x})
    cpu: dict = {k: [] for k in runs}
    for fn in runs.values():
        fn()
    for _ in range(60):
        for k, fn in runs.items():
            c0 = time.thread_time()
            fn()
            cpu[k].append(1e6 * (time.thread_time() - c0) / steps)
    rows_ = ["| output layer product alone, 1 thread (CPU µs per step, median / minimum) "
             "| float32 | uint8 weights | int8 (7-bit) weights |", "|---|---|---|---|"]  # fmt: skip
    for rows, what in ((1, "greedy: 1 row"), (5, "beam 5: 5 rows")):
        cells = " | ".join(f"{np.median(cpu[rows, p]):.0f} / {min(cpu[rows, p]):.0f}"
                           for p in precisions)  # fmt: skip
        rows_.append(f"| {what} | {cells} |")
    return rows_


class _FusedGreedy(onnx_export._Greedy):
    """Greedy decoding with one product per step, tried and not adopted (see
    :func:`greedy_paired`): each step's output multiplied once by the output layer's and the
    LSTM's recurrent weights side by side (``(H, N + 4H)``), so that a step hands one product,
    not two, to the second intra-op thread; the next step adds its class embedding's own small
    product. Quantising that product (the recurrent weights with the head's) kept 96.3 % of
    the trained model's greedy decodings (81 held-out samples), against 100 % for the head
    alone."""

    def __init__(self, m: OctoPathNet) -> None:
        super().__init__(m)
        last = self.dec.cells[-1]
        n_x = last.w_xh.shape[0] - last.hidden
        self.register_buffer("w_x", last.w_xh[:n_x].clone())
        big = torch.cat([self.dec.head.weight_t, last.w_xh[n_x:]], 1).contiguous()
        self.register_buffer("head_hh", big)

    def forward(self, windows, route):
        dec = self.dec
        context, state = self.m.encode(windows, route)
        hs, cs = onnx_export._layers(state)
        fixed = dec.fixed(context)
        prev = self.m.start(windows.shape[0])
        n, last = dec.head.weight_t.shape[1], len(dec.cells) - 1
        addend = torch.cat([dec.head.bias.expand(hs[last].shape[0], -1),
                            fixed[last].expand(hs[last].shape[0], -1)], 1)  # fmt: skip
        gh, out = None, []
        for _ in range(self.m.cfg.tau_out):
            x = dec.embed[prev]
            for i, cell in enumerate(dec.cells):
                if i < last or gh is None:
                    x, cs[i] = cell(x, fixed[i], hs[i], cs[i])
                else:
                    x, cs[i] = cell.gates(torch.addmm(gh, x, self.w_x), cs[i])
                hs[i] = x
            z, gh = torch.addmm(addend, x, self.head_hh).split([n, self.head_hh.shape[1] - n], 1)
            prev = z.argmax(dim=-1)
            out.append(prev)
        return onnx_export._steps(out)


def greedy_paired(model: OctoPathNet, meta: dict, onnx: Path, root: Path, w: np.ndarray,
                  r: np.ndarray, repeats: int = 300) -> list[str]:  # fmt: skip
    """Greedy decoding, today's graphs against the previous export's in one round-robin: the
    previous int8 graph leaves the quantiser's split ``Gemm``s split (no ``_rejoin_gemms``);
    the float32 graph is the same as before but for the output's one Concat (its previous
    form stacked an Unsqueeze per step), so the float32 rows set it against the fused step
    tried (:class:`_FusedGreedy`). Plain session.run and Predictor.predict, 2 intra-op threads,
    no spinning (today's also spinning)."""
    cfg = model.cfg
    args = (torch.zeros(1, cfg.tau_in, cfg.rows, cfg.cols),
            torch.zeros(1, cfg.tau_in + cfg.tau_out, 2))  # fmt: skip
    io = (["windows", "route"], ["classes"], {"windows": {0: "b"}, "route": {0: "b"}})
    props = onnx_export.metadata(meta, "greedy")
    prev = {"float32": root / "prev_greedy.onnx", "int8": root / "prev_greedy_int8.onnx"}
    onnx_export._export(onnx_export._Greedy(model).eval(), args, prev["float32"], *io, props)
    fused = root / "fused_greedy.onnx"
    onnx_export._export(_FusedGreedy(model).eval(), args, fused, *io, props)
    unfolded = root / "prev_unfolded.onnx"
    onnx_export._export(onnx_export._Greedy(model, fold=False).eval(), args, unfolded, *io,
                        props)  # fmt: skip
    rejoin, onnx_export._rejoin_gemms = onnx_export._rejoin_gemms, lambda model: 0
    try:
        onnx_export.quantize(unfolded, prev["int8"])
    finally:
        onnx_export._rejoin_gemms = rejoin
    now = {"float32": onnx / "greedy.onnx", "int8": onnx / "greedy_int8.onnx"}
    feeds = {"windows": w[None], "route": r[None]}
    fns, counts = {}, {}
    for precision in ("float32", "int8"):
        pairs = [("previous", prev[precision]), ("today", now[precision])]
        if precision == "float32":
            pairs = [("today", now[precision]), ("one product per step (not adopted)", fused)]
        for when, path in pairs:
            s = session(path, 2)
            assert (s.run(None, feeds)[0] == session(now[precision], 2).run(None, feeds)[0]).all()
            p = Predictor(path, threads=2)
            fns[(precision, when, "run")] = lambda s=s: s.run(None, feeds)
            fns[(precision, when, "predict")] = lambda p=p: p.predict(w, r, beam_width=1)
            counts[(precision, when)] = profile(path, feeds, runs=3)[1]
        spin = session(now[precision], 2, spin=True)
        fns[(precision, "today, spinning", "run")] = lambda s=spin: s.run(None, feeds)
    t = round_robin(fns, repeats)
    rows = ["| greedy, 2 threads, one round-robin (ms) | operators run | session.run, median / "
            "minimum | Predictor.predict, median / minimum | run vs the first row (medians) |",
            "|---|---|---|---|---|"]  # fmt: skip
    for precision in ("float32", "int8"):
        whens = [w_ for (p_, w_, k) in fns if p_ == precision and k == "run"]
        base = t[(precision, whens[0], "run")][0]
        for when in whens:
            run = t[(precision, when, "run")]
            pred = t.get((precision, when, "predict"))
            n = counts.get((precision, when), counts[(precision, "today")])
            rows.append(f"| {precision}, {when} | {n} | {run[0]:.2f} / {run[2]:.2f} | "
                        + (f"{pred[0]:.2f} / {pred[2]:.2f}" if pred else "-")
                        + f" | {run[0] / base:.2f}x |")  # fmt: skip
    return rows


def agreement(root: Path) -> list[str]:
    """A paper-size model trained here on simulated drives; float32 against int8 on its
    held-out (test) samples."""
    for i in range(16):
        write_drive(root / f"drive{i:02d}", i)
    cfg = DatasetConfig(resolution=0.2)
    build_dataset(sorted(root.glob("drive*")), root / "ds", cfg, workers=1, progress=False)
    summary = train(root / "ds", root / "run", TrainConfig(epochs=10, batch_size=32, patience=5,
                                                           threads=2), progress=False)  # fmt: skip
    export(root / "run" / "model.pt", root / "onnx")
    test = load_split(root / "ds", "test")
    f32 = Predictor(root / "onnx", threads=2)
    i8 = Predictor(root / "onnx", threads=2, precision="int8")
    model, meta = load_model(root / "run" / "model.pt")
    rows = [f"Trained here: {len(load_split(root / 'ds', 'train'))} samples from 16 simulated "
            f"drives, {summary['best_epoch']} epochs, validation NLL "
            f"{summary['best_val_nll']:.2f}; {len(test)} held-out test samples.", "",
            "| decoding | same best trajectory, int8 vs float32 | same as eager torch, float32 "
            "| RMSE to driven, float32 (m) | int8 (m) | RMSE int8 vs float32 (m) |",
            "|---|---|---|---|---|---|"]  # fmt: skip
    for name, k in (("greedy", 1), ("beam 5", 5)):
        a = f32.predict(test.windows, test.route, beam_width=k)
        b = i8.predict(test.windows, test.route, beam_width=k)
        with torch.no_grad():
            tw, tr = torch.from_numpy(test.windows), torch.from_numpy(test.route)
            c = model.greedy(tw, tr) if k == 1 else model.beam(tw, tr, k)[0][:, 0]
        eager = f32.grid.centres(c.numpy())
        same = np.all(a == b, axis=(1, 2)).mean()
        same_torch = np.all(np.abs(a - eager) < 1e-6, axis=(1, 2)).mean()

        def rmse(x, y):
            return math.sqrt(((x - y) ** 2).sum(-1).mean())

        rows.append(f"| {name} | {100 * same:.1f} % | {100 * same_torch:.1f} % | "
                    f"{rmse(a, test.future):.3f} | {rmse(b, test.future):.3f} | "
                    f"{rmse(a, b):.3f} |")  # fmt: skip
    return [*rows, "", *what_to_quantise(model, meta, root, test, f32)]


def what_to_quantise(model, meta, root: Path, test, f32: Predictor) -> list[str]:
    """Beam 5 with more of the graph in int8: the choice behind :func:`quantize`'s default."""
    beam = onnx_export._Beam(model, 5, fold=False).eval()
    cfg = model.cfg
    args = (
        torch.zeros(1, cfg.tau_in, cfg.rows, cfg.cols),
        torch.zeros(1, cfg.tau_in + cfg.tau_out, 2),
    )
    src = root / "beam5_unfolded.onnx"
    props = onnx_export.metadata(meta, "beam5", {"beam_width": 5})
    onnx_export._export(beam, args, src, ["windows", "route"], ["classes", "scores"],
                        {"windows": {0: "b"}, "route": {0: "b"}}, props)  # fmt: skip
    feeds = {"windows": test.windows[:1], "route": test.route[:1]}
    ref = f32.predict(test.windows, test.route, beam_width=5)
    rows = ["| int8 parts (beam 5) | weights | same best trajectory as float32 "
            "| CPU time, 1 thread, median (ms) | vs float32 (paired) |",
            "|---|---|---|---|---|"]  # fmt: skip
    variants = [(("head",), {}), (("head",), {"unsigned": False, "reduce_range": True}),
                (("head", "cells"), {}), (("head", "cells", "encoder"), {})]  # fmt: skip
    paths, found = {"float32": root / "onnx" / "beam5.onnx"}, []
    for i, (parts, how) in enumerate(variants):
        dst = root / f"beam5_{i}_int8.onnx"
        onnx_export.quantize(src, dst, parts=parts, **how)
        q = Predictor(dst, threads=2)
        same = np.all(q.predict(test.windows, test.route, beam_width=5) == ref, axis=(1, 2)).mean()
        weights = q.sessions["beam5_int8"].get_modelmeta().custom_metadata_map["weights"]
        paths[str(i)] = dst
        found.append((" + ".join(parts), weights, same))
    t = paired_cpu(paths, feeds)
    for i, (parts, weights, same) in enumerate(found):
        ms, ratio = t[str(i)]
        rows.append(f"| {parts} | {weights} | {100 * same:.1f} % | {ms:.2f} | {ratio:.2f}x |")
    return rows


WINDOW = [
    "The decoder scores all 64 x 64 classes at every step: neither OctoPathNet.step nor beam "
    "search masks cells outside a kinematic window (only the caller's `blocked` cells, on the "
    "host), so a head restricted to a window would change each step's log-softmax normaliser "
    "and could change the beams; it was not built. The product's cost is the floor: the head "
    "is ten of these products per decoding."
]
"""Why the output layer still computes every class (the windowed head of issue 19's ideas)."""


HEAD_THREADS = [
    "Does the output layer's product use both threads? On 2 intra-op threads, a calling "
    "thread's CPU time well below the 1-thread figure means onnxruntime (MLAS) gave part of "
    "the product to the second thread; the wall time then shows what the hand-off to a "
    "sleeping (non-spinning) thread costs back. Column halves compute the same float math per "
    "column (the outputs are asserted identical)."
]

TENSORRT = [
    "TensorRT and CUDA: untested; no GPU machine was lent to this task (issue 19 asks for "
    "them only when one is)."
]


def progress(rows: list[str]) -> None:
    """The tables so far, on stderr (the whole run takes minutes)."""
    print("\n".join(rows), file=sys.stderr, flush=True)


def main() -> str:
    start = loadavg()
    cfg = DatasetConfig()
    mcfg = ModelConfig()
    torch.manual_seed(0)
    model = OctoPathNet(mcfg, cfg.grid.origin_class()).eval()
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        meta = {"model": mcfg.to_dict(), "train": {}, "start_class": cfg.grid.origin_class(),
                "dataset": json.loads(json.dumps(cfg.to_dict()))}  # fmt: skip
        torch.save({"meta": meta, "model": model.state_dict()}, d / "model.pt")
        report = export(d / "model.pt", d / "onnx")
        first = first_graphs(model, d)
        rng = np.random.default_rng(0)
        w = rng.uniform(-1, 1, (cfg.tau_in, 64, 64)).astype(np.float32)
        r = rng.normal(0, 3, (cfg.tau_in + cfg.tau_out, 2)).astype(np.float32)
        feeds = {"windows": w[None], "route": r[None]}
        rows = greedy_paired(model, meta, d / "onnx", d, w, r)
        rows += ["", *op_overhead()]
        progress(rows)
        rows += ["", *latency(model, d / "onnx", first, w, r)]
        rows += ["", *load_share(d / "onnx", feeds)]
        progress(rows)
        rows += ["", *breakdown(d / "onnx", first, feeds)]
        rows += ["", *accounting(d / "onnx", feeds, w, r)]
        rows += ["", *HEAD_THREADS, "", *head_threads()]
        progress(rows)
        rows += ["", *decoder_step(model, meta, d / "onnx", d, feeds), "",
                 *head_alone(), "", *WINDOW]  # fmt: skip
        progress(rows)
        rows += ["", *options(d / "onnx", feeds)]
        progress(rows)
        rows += ["", *threads_spinning(d / "onnx", feeds)]
        progress(rows)
        rows += ["", *agreement(d / "trained")]
    # Training throughput on random data of the real shapes.
    torch.set_num_threads(2)
    model.train()
    opt = torch.optim.Adam(model.parameters(), lr=3e-4)
    b = 64
    wb = torch.rand(b, cfg.tau_in, 64, 64) * 2 - 1
    rb = torch.randn(b, cfg.tau_in + cfg.tau_out, 2)
    yb = torch.randint(0, 4096, (b, cfg.tau_out))
    t0 = time.perf_counter()
    steps = 10
    for _ in range(steps):
        loss = torch.nn.functional.nll_loss(model(wb, rb, yb).flatten(0, 1), yb.flatten())
        opt.zero_grad()
        loss.backward()
        opt.step()
    sps = steps * b / (time.perf_counter() - t0)
    mb = {k: report[k]["bytes"] / 1e6 for k in ("greedy", "greedy_int8")}
    rows += ["", "| measure | value |", "|---|---|",
             f"| model size (greedy.onnx / greedy_int8.onnx) | {mb['greedy']:.1f} / "
             f"{mb['greedy_int8']:.1f} MB |",
             f"| training throughput (batch 64, 2 threads) | {sps:.0f} samples/s |"]  # fmt: skip
    load = f"Load average (1, 5, 15 min) at the start {start}, at the end {loadavg()}."
    return "\n".join([load, "", *rows, "", *TENSORRT])


def loadavg() -> str:
    """The machine's load averages (the other engineers' work shares these CPUs)."""
    return ", ".join(f"{x:.1f}" for x in os.getloadavg())
