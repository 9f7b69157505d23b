"""Where the time goes in the exported graphs, for ``bench_network.py``: onnxruntime sessions
with the options under test, its profiler per operator and per node (each node's minimum, summed
by part of the decoding), what one small operator and Predictor's Python side cost, and whether
the output layer's product is split over two threads."""

from __future__ import annotations

import collections
import json
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

from octopath.nn.export import IR_VERSION
from octopath.serve import Predictor


def profiled_events(path: Path, feeds: dict, threads: int, runs: int) -> list:
    """The events of onnxruntime's profiler over ``runs`` runs of the graph at ``path`` on
    ``threads`` intra-op threads, without spinning."""
    import onnxruntime as ort

    o = ort.SessionOptions()
    o.intra_op_num_threads, o.inter_op_num_threads = threads, 1
    o.add_session_config_entry("session.intra_op.allow_spinning", "0")
    o.enable_profiling = True
    with tempfile.TemporaryDirectory() as d:
        o.profile_file_prefix = str(Path(d) / "p")
        s = ort.InferenceSession(str(path), o, providers=["CPUExecutionProvider"])
        for _ in range(runs):
            s.run(None, feeds)
        return json.loads(Path(s.end_profiling()).read_text())


def session(path: Path, threads: int, spin: bool = False, level: str = "all",
            arena: bool = True):  # fmt: skip
    """An onnxruntime session with the options under test (the Predictor's are the defaults)."""
    import onnxruntime as ort

    o = ort.SessionOptions()
    o.graph_optimization_level = {
        "basic": ort.GraphOptimizationLevel.ORT_ENABLE_BASIC,
        "extended": ort.GraphOptimizationLevel.ORT_ENABLE_EXTENDED,
        "all": ort.GraphOptimizationLevel.ORT_ENABLE_ALL,
    }[level]
    o.intra_op_num_threads, o.inter_op_num_threads = threads, 1
    o.enable_cpu_mem_arena = arena
    o.add_session_config_entry("session.intra_op.allow_spinning", "1" if spin else "0")
    return ort.InferenceSession(str(path), o, providers=["CPUExecutionProvider"])


def profile(path: Path, feeds: dict, threads: int = 2,
            runs: int = 30) -> tuple[float, int, list]:  # fmt: skip
    """onnxruntime's profiler over ``runs`` runs: kernel time per run (ms), operators run per
    run (after onnxruntime's graph optimisation), and the operators' shares, largest first."""
    events = profiled_events(path, feeds, threads, runs)
    per_op: dict[str, float] = collections.defaultdict(float)
    nodes = 0
    for e in events:
        if e.get("cat") == "Node" and e["name"].endswith("_kernel_time"):
            per_op[e["args"]["op_name"]] += e["dur"]
            nodes += 1
    total = sum(per_op.values())
    shares = sorted(((k, v / total) for k, v in per_op.items()), key=lambda x: -x[1])
    return total / runs / 1e3, nodes // runs, shares


def breakdown(onnx: Path, first: dict[str, Path], feeds: dict) -> list[str]:
    """The profiler's per-operator shares of each graph (2 threads)."""
    rows = ["| graph | kernel time per run (ms) | operators per run | largest operators (share of "
            "kernel time) |", "|---|---|---|---|"]  # fmt: skip
    graphs = {"greedy, first export": first["greedy"], "beam 5, first export": first["beam5"],
              "greedy float32": onnx / "greedy.onnx", "beam 5 float32": onnx / "beam5.onnx",
              "greedy int8": onnx / "greedy_int8.onnx",
              "beam 5 int8": onnx / "beam5_int8.onnx"}  # fmt: skip
    for name, path in graphs.items():
        ms, nodes, shares = profile(path, feeds)
        top = ", ".join(f"{op_} {100 * s:.0f} %" for op_, s in shares[:6])
        rows.append(f"| {name} | {ms:.2f} | {nodes} | {top} |")
    return rows


SHAPE_OPS = frozenset(
    "Shape Reshape Concat Gather Unsqueeze Squeeze Expand ConstantOfShape "
    "Flatten Range Tile Transpose Slice Cast Identity".split()
)
"""Operators that only move, copy or index data (the candidates for folding and hoisting)."""


ONCE = "encoder: window embedding, LSTM, the context's projection (once)"


PRODUCTS = frozenset(
    "Gemm MatMul FusedMatMul DynamicQuantizeMatMul MatMulInteger DynamicQuantizeLinear".split()
)


def part(node: str, op_type: str) -> str:
    """Which part of the decoding an optimised graph's node belongs to, from its name."""
    if "/head" in node and op_type in PRODUCTS | {"Mul", "Add", "Cast"}:
        return "output layer (head) products"
    if op_type in SHAPE_OPS:
        return "shape, gather and concat ops"
    if "/cells." in node:
        return ("decoder LSTM: gate product" if op_type in PRODUCTS
                else "decoder LSTM: gate element-wise ops")  # fmt: skip
    if "/dec" not in node and op_type in PRODUCTS | {"LSTM", "GRU", "Relu"}:
        return ONCE
    return "ranking: ArgMax / LogSoftmax / TopK / Div / Add"


PARTS_ORDER = ("output layer (head) products", "decoder LSTM: gate product",
               "decoder LSTM: gate element-wise ops", ONCE,
               "ranking: ArgMax / LogSoftmax / TopK / Div / Add",
               "shape, gather and concat ops")  # fmt: skip


def node_minima(path: Path, feeds: dict, threads: int, runs: int = 60) -> tuple[dict, float]:
    """onnxruntime's profiler: each node's minimum kernel time over ``runs`` runs (µs; the
    minimum is the run no other process interrupted) with its operator type, and the minimum
    wall time of the whole ``run`` (µs) in a session without the profiler."""
    events = profiled_events(path, feeds, threads, runs)
    durs: dict = collections.defaultdict(list)
    ops = {}
    for e in events[len(events) // 10 :]:  # the first runs warm the caches
        if e.get("cat") == "Node" and e["name"].endswith("_kernel_time"):
            durs[e["name"]].append(e["dur"])
            ops[e["name"]] = e["args"]["op_name"]
    plain = session(path, threads)  # without the profiler's own cost per node
    whole = []
    for _ in range(runs):
        t0 = time.perf_counter()
        plain.run(None, feeds)
        whole.append(1e6 * (time.perf_counter() - t0))
    return {k: (ops[k], min(v)) for k, v in durs.items()}, min(whole[runs // 10 :])


def accounting(onnx: Path, feeds: dict, w: np.ndarray, r: np.ndarray) -> list[str]:
    """Where each millisecond goes: every node's minimum kernel time, summed by part of the
    decoding, for greedy and beam 5, float32 and int8, 1 and 2 intra-op threads, as shares of
    the plain run's minimum (the profiler's own cost per node inflates every node, so its
    absolute sum overstates the run); the operators each graph runs; and what
    Predictor.predict adds over session.run (paired CPU time of the calling thread)."""
    graphs = {"greedy float32": "greedy", "beam 5 float32": "beam5",
              "greedy int8": "greedy_int8", "beam 5 int8": "beam5_int8"}  # fmt: skip
    cols, table, counts = [], collections.defaultdict(dict), {}
    for name, form in graphs.items():
        for threads in (1, 2):
            col = f"{name}, {threads}"
            cols.append(col)
            nodes, whole = node_minima(onnx / f"{form}.onnx", feeds, threads)
            for node, (op_type, us) in nodes.items():
                key = part(node, op_type)
                table[key][col] = table[key].get(col, 0.0) + us
            kernels = sum(us for _, us in nodes.values())
            for key in PARTS_ORDER:  # the plain run, split in the profiled shares
                table[key][col] = table[key].get(col, 0.0) * whole / kernels
            table["the nodes' sum under the profiler"][col] = kernels
            table["session.run, minimum (no profiler)"][col] = whole
            shape = collections.Counter(op for op, _ in nodes.values() if op in SHAPE_OPS)
            counts[name] = (len(nodes), shape)
    rows = ["Each node's minimum over 54 runs (onnxruntime's profiler), summed by part, as "
            "shares of the minimum of session.run without the profiler (ms per decoding; the "
            "profiler adds its own cost to every node, so its sum is the larger).", "",
            "| part | " + " | ".join(cols) + " |",
            "|---|" + "---|" * len(cols)]  # fmt: skip
    for key in (*PARTS_ORDER, "the nodes' sum under the profiler",
                "session.run, minimum (no profiler)"):  # fmt: skip
        cells = " | ".join(f"{table[key].get(c, 0.0) / 1e3:.2f}" for c in cols)
        rows.append(f"| {key} | {cells} |")
    rows += ["", "| graph | operators after optimisation | of which shape, gather and concat |",
             "|---|---|---|"]  # fmt: skip
    for name, (n, shape) in counts.items():
        what = ", ".join(f"{k} {v}" for k, v in shape.most_common())
        rows.append(f"| {name} | {n} | {sum(shape.values())}: {what} |")
    return [*rows, "", *python_side(onnx, w, r)]


def op_overhead(ops: int = 200, repeats: int = 300) -> list[str]:
    """What one small operator costs onnxruntime without the profiler: a chain of ``ops``
    Sigmoids on a ``(1, 256)`` tensor (an LSTM gate's size) against a chain of one, paired
    medians and minimums, 1 and 2 intra-op threads, no spinning."""
    from onnx import TensorProto, helper

    def graph(n: int) -> bytes:
        nodes = [helper.make_node("Sigmoid", [f"x{i}"], [f"x{i + 1}"]) for i in range(n)]
        g = helper.make_graph(nodes, "chain",
                              [helper.make_tensor_value_info("x0", TensorProto.FLOAT, [1, 256])],
                              [helper.make_tensor_value_info(f"x{n}", TensorProto.FLOAT,
                                                             [1, 256])])  # fmt: skip
        model = helper.make_model(g, opset_imports=[helper.make_opsetid("", 17)])
        model.ir_version = IR_VERSION
        return model.SerializeToString()

    import onnxruntime as ort

    x = {"x0": np.random.default_rng(0).random((1, 256), dtype=np.float32)}
    rows = [
        "| one small operator (Sigmoid on 1 x 256), no profiler | µs per operator, median "
        "| minimum | session.run of one operator, minimum (µs) |",
        "|---|---|---|---|",
    ]
    for threads in (1, 2):
        o = ort.SessionOptions()
        o.intra_op_num_threads, o.inter_op_num_threads = threads, 1
        o.add_session_config_entry("session.intra_op.allow_spinning", "0")
        one, many = (ort.InferenceSession(graph(n), o, providers=["CPUExecutionProvider"])
                     for n in (1, ops + 1))  # fmt: skip
        a, b = [], []
        for _ in range(repeats):
            for s, t in ((one, a), (many, b)):
                t0 = time.perf_counter()
                s.run(None, x)
                t.append(time.perf_counter() - t0)
        med = (np.median(b) - np.median(a)) / ops * 1e6
        low = (min(b) - min(a)) / ops * 1e6
        rows.append(f"| {threads} intra-op thread{'s' if threads > 1 else ''} | {med:.2f} | "
                    f"{low:.2f} | {1e6 * min(a):.0f} |")  # fmt: skip
    rows += [
        "",
        "The profiler's per-node times (the tables below) hold its own cost per node: "
        "without it a small operator costs about a microsecond, so each operator cut from "
        "a graph saves about that (the 18 cut from greedy int8, some 20 µs).",
    ]
    return rows


def python_side(onnx: Path, w: np.ndarray, r: np.ndarray, repeats: int = 200) -> list[str]:
    """What Predictor.predict costs over the bare session.run (input checks, the feeds, the
    classes to metres): paired CPU time of the calling thread on 1 intra-op thread, and
    predict with the session replaced by its recorded outputs (the Python side alone; the
    paired difference also holds the cache misses the checks cause the graph)."""
    feeds = {"windows": w[None], "route": r[None]}
    rows = ["| Python side, 1 thread (calling thread's CPU, median of paired differences) "
            "| session.run (ms) | Predictor.predict (ms) | predict less run (µs) "
            "| input checks alone (µs) | predict without the session, minimum (µs) |",
            "|---|---|---|---|---|---|"]  # fmt: skip
    for precision in ("float32", "int8"):
        p = Predictor(onnx, threads=1, precision=precision)
        suffix = "_int8" if precision == "int8" else ""
        for name, k in (("greedy", 1), ("beam 5", 5)):
            form = ("greedy" if k == 1 else f"beam{k}") + suffix
            s = p.sessions[form]
            fns = {"run": lambda s=s: s.run(None, feeds),
                   "predict": lambda p=p, k=k: p.predict(w, r, beam_width=k),
                   "check": lambda p=p: p._check(w, r)}  # fmt: skip
            cpu = {key: [] for key in fns}
            for fn in fns.values():
                fn()
            for _ in range(repeats):
                for key, fn in fns.items():
                    c0 = time.thread_time()
                    fn()
                    cpu[key].append(1e3 * (time.thread_time() - c0))
            run, pred = np.array(cpu["run"]), np.array(cpu["predict"])
            p.sessions[form] = _Recorded(s.run(None, feeds))
            alone = min(timeit.repeat(lambda p=p, k=k: p.predict(w, r, beam_width=k),
                                      number=500, repeat=5)) / 500  # fmt: skip
            p.sessions[form] = s
            rows.append(f"| {name} {precision} | {np.median(run):.2f} | {np.median(pred):.2f} | "
                        f"{1e3 * np.median(pred - run):.0f} | "
                        f"{1e3 * np.median(cpu['check']):.0f} | {1e6 * alone:.0f} |")  # fmt: skip
    return rows


class _Recorded:
    """A session that returns the outputs it was given: Predictor's Python side alone."""

    def __init__(self, outputs: list) -> None:
        self.outputs = outputs

    def run(self, names: object, feeds: object) -> list:
        return self.outputs


def head_threads(steps: int = 10, repeats: int = 80) -> list[str]:
    """Does onnxruntime (MLAS) split the output layer's product over two intra-op threads?
    Ten 256 x 4096 products (as the unrolled graphs run them) as one Gemm each, or as two
    Gemms of column halves and a Concat (the same float math per column: the results are
    asserted identical), on 1 and 2 intra-op threads and with ``ORT_PARALLEL`` (two inter-op
    threads running the halves side by side). The calling thread's CPU time below the wall
    time of the whole product on one thread means the other thread took part of it."""
    import onnxruntime as ort
    from onnx import TensorProto, helper, numpy_helper

    rng = np.random.default_rng(0)
    hidden, classes = 256, 4096
    weight = (rng.standard_normal((hidden, classes)) * 0.05).astype(np.float32)
    bias = (rng.standard_normal(classes) * 0.05).astype(np.float32)

    def graph(halves: bool) -> bytes:
        half = classes // 2
        arrays = {"start": np.array([0]), "end": np.array([hidden]), "axis": np.array([1])}
        if halves:
            arrays.update(w0=weight[:, :half], w1=weight[:, half:], b0=bias[:half],
                          b1=bias[half:])  # fmt: skip
        else:
            arrays.update(w=weight, b=bias)
        inits = [numpy_helper.from_array(np.ascontiguousarray(v), k) for k, v in arrays.items()]
        nodes, x = [], "x"
        for i in range(steps):  # each product's input is the previous one's first columns
            if halves:
                nodes += [
                    helper.make_node("Gemm", [x, "w0", "b0"], [f"lo{i}"]),
                    helper.make_node("Gemm", [x, "w1", "b1"], [f"hi{i}"]),
                    helper.make_node("Concat", [f"lo{i}", f"hi{i}"], [f"z{i}"], axis=1),
                ]
            else:
                nodes.append(helper.make_node("Gemm", [x, "w", "b"], [f"z{i}"]))
            nodes.append(helper.make_node("Slice", [f"z{i}", "start", "end", "axis"], [f"x{i}"]))
            x = f"x{i}"
        value = helper.make_tensor_value_info
        g = helper.make_graph(nodes, "head", [value("x", TensorProto.FLOAT, [None, hidden])],
                              [value(x, TensorProto.FLOAT, None)], inits)  # fmt: skip
        m = helper.make_model(g, opset_imports=[helper.make_opsetid("", 17)])
        m.ir_version = IR_VERSION
        return m.SerializeToString()

    def sess(halves: bool, intra: int, parallel: bool = False):
        o = ort.SessionOptions()
        o.intra_op_num_threads, o.inter_op_num_threads = intra, 2 if parallel else 1
        if parallel:
            o.execution_mode = ort.ExecutionMode.ORT_PARALLEL
        o.add_session_config_entry("session.intra_op.allow_spinning", "0")
        o.add_session_config_entry("session.inter_op.allow_spinning", "0")
        return ort.InferenceSession(graph(halves), o, providers=["CPUExecutionProvider"])

    variants = {
        "one Gemm, 1 intra-op thread": (False, 1, False),
        "one Gemm, 2 intra-op threads": (False, 2, False),
        "column halves + Concat, 2 intra-op threads": (True, 2, False),
        "column halves, ORT_PARALLEL, 2 inter-op x 1 intra-op": (True, 1, True),
        "column halves, ORT_PARALLEL, 2 inter-op x 2 intra-op": (True, 2, True),
    }
    rows = [f"| output layer product, {steps} steps (µs per step) | rows | wall, minimum "
            "| wall, median | calling thread's CPU, median | process CPU, median |",
            "|---|---|---|---|---|---|"]  # fmt: skip
    for n in (1, 5):
        x = {"x": rng.standard_normal((n, hidden)).astype(np.float32)}
        ss = {k: sess(*v) for k, v in variants.items()}
        want = next(iter(ss.values())).run(None, x)[0]
        for k, s in ss.items():  # the halves are the same float math per column
            assert np.array_equal(s.run(None, x)[0], want), k
        t = {k: ([], [], []) for k in ss}
        for _ in range(repeats):
            for k, s in ss.items():
                t0, c0, p0 = time.perf_counter(), time.thread_time(), time.process_time()
                s.run(None, x)
                t[k][0].append(time.perf_counter() - t0)
                t[k][1].append(time.thread_time() - c0)
                t[k][2].append(time.process_time() - p0)
        for k, (wall, own, proc) in t.items():
            us = 1e6 / steps
            rows.append(f"| {k} | {n} | {us * min(wall):.0f} | {us * np.median(wall):.0f} | "
                        f"{us * np.median(own):.0f} | {us * np.median(proc):.0f} |")  # fmt: skip
    return rows
