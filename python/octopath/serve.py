"""Serving an exported OctoPath network with onnxruntime: :class:`Predictor`.

It reads what the exported files say about themselves (grid, τi, τo, layout; see
:mod:`octopath.nn.export`) and refuses inputs that do not match, decodes greedily or with beam
search, and turns classes into trajectories in metres, in the ego frame and, given the robot's
pose, in the world frame. Sessions are tuned for batch 1, by measurement
(``benches/bench_network.py``): full graph optimisation, one inter-op thread, the CPU memory
arena on, and no thread spinning (a planner sharing two cores with the mapper must not burn
them waiting; on the loaded two-core machine spinning measured no faster, and it costs CPU
time). IO binding with pre-allocated outputs measured no faster than ``run``, and beam search
on the host over the one-step graph about twice as slow as the unrolled graph, so decoding
uses the unrolled graphs wherever nothing is masked. ``precision="int8"`` picks the quantised
unrolled graphs (:func:`octopath.nn.export.quantize`).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from octopath.grid import GridSpec, ego_to_world


@dataclass
class Prediction:
    """A prediction for one sample."""

    trajectory: np.ndarray
    """``(τo, 2)`` ego-frame points (m), the best hypothesis."""
    classes: np.ndarray
    """``(τo,)`` its classes."""
    hypotheses: np.ndarray
    """``(K, τo, 2)`` every beam's trajectory, best first (K = 1 for greedy decoding)."""
    scores: np.ndarray
    """``(K,)`` their total log-probabilities (NaN for greedy graphs, which give none)."""
    world: np.ndarray | None = None
    """``(τo, 2)`` the best trajectory in the world frame, when the pose was given."""


def _session(path: Path, threads: int | None, providers: list[str] | None = None) -> Any:
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    opts.intra_op_num_threads = threads or 0
    opts.inter_op_num_threads = 1
    opts.add_session_config_entry("session.intra_op.allow_spinning", "0")
    return ort.InferenceSession(str(path), opts, providers=providers or ["CPUExecutionProvider"])


def _form(path: Path) -> str | None:
    sidecar = path.with_suffix(".json")
    if sidecar.is_file():
        return json.loads(sidecar.read_text()).get("form")
    return None


PRECISIONS = ("float32", "int8")
"""The precisions an export offers (:func:`octopath.nn.export.quantize` makes the int8 graphs)."""

PER_GRAPH = ("form", "beam_width", "precision", "weights", "quantised")
"""Metadata that may differ between the graphs of one export."""


def _top(total: np.ndarray, k: int) -> np.ndarray:
    """The indices of each row's ``k`` largest values, best first, ties to the lower index:
    ``argsort(-total, stable)[:, :k]`` without sorting whole rows (a partition finds each row's
    k-th value, and only the values at or above it are sorted)."""
    if k >= total.shape[1]:
        return np.argsort(-total, axis=1, kind="stable")[:, :k]
    kth = -np.partition(-total, k - 1, axis=1)[:, k - 1]
    out = np.empty((len(total), k), np.int64)
    for i, row in enumerate(total):
        cand = np.flatnonzero(row >= kth[i])
        out[i] = cand[np.argsort(-row[cand], kind="stable")[:k]]
    return out


class Predictor:
    """OctoPath on onnxruntime. ``path`` is an export folder (``bundle.json``) or one ``.onnx``
    file of any form (an ``encoder.onnx`` finds its ``step.onnx`` beside it). ``providers`` are
    onnxruntime execution providers (default: the CPU; ``TensorrtExecutionProvider`` or
    ``CUDAExecutionProvider`` on a Jetson or GPU machine). ``precision`` ``"int8"`` decodes with
    the quantised unrolled graphs (``greedy_int8.onnx``, ``beam5_int8.onnx``; the encoder and
    step graphs stay float32); by default it is int8 for an ``*_int8.onnx`` file and float32
    otherwise, and a float32 predictor does not load the int8 files of a folder."""

    def __init__(
        self,
        path: str | os.PathLike[str],
        threads: int | None = None,
        providers: list[str] | None = None,
        precision: str | None = None,
    ) -> None:
        from octopath.errors import FormatError
        from octopath.nn.export import FORMAT, VERSION

        path = Path(path)
        if precision is None:
            precision = "int8" if path.name.endswith("_int8.onnx") else "float32"
        if precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
        self.precision = precision
        self._suffix = "_int8" if precision == "int8" else ""
        folder = path if path.is_dir() else path.parent
        files = sorted(folder.glob("*.onnx")) if path.is_dir() else [path]
        if path.is_dir() and precision == "float32":
            files = [f for f in files if not f.name.endswith("_int8.onnx")]
        if path.is_file() and _form(path) == "encoder":
            files.append(folder / "step.onnx")
        self.sessions: dict[str, Any] = {}
        self.metadata: dict[str, str] = {}
        for f in files:
            if not f.is_file():
                raise FileNotFoundError(f"{f}: missing (an encoder needs its step graph)")
            sess = _session(f, threads, providers)
            props = sess.get_modelmeta().custom_metadata_map
            if props.get("format") != FORMAT or props.get("version") != str(VERSION):
                raise FormatError(f"{f}: not an {FORMAT} v{VERSION} graph")
            shared = {k: v for k, v in props.items() if k not in PER_GRAPH}
            if self.metadata and shared != self.metadata:
                raise FormatError(f"{f}: its metadata differs from the other graphs' in {folder}")
            self.metadata = shared
            self.sessions[props["form"]] = sess
        if not self.sessions:
            raise FileNotFoundError(f"{path}: no .onnx files")
        if precision == "int8" and not any(f.endswith("_int8") for f in self.sessions):
            raise FileNotFoundError(f"{path}: no *_int8.onnx graphs (export with int8=True)")
        m = self.metadata
        self.grid = GridSpec(**json.loads(m["grid"]))
        self.tau_in, self.tau_out = int(m["tau_in"]), int(m["tau_out"])
        self.start_class = int(m["start_class"])
        self._centres = self.grid.centres(np.arange(self.grid.num_classes)).astype(np.float32)

    @property
    def forms(self) -> list[str]:
        """The loaded graph forms (``encoder``, ``step``, ``greedy``, ``beam5``, ``beam5_int8``,
        ...)."""
        return sorted(self.sessions)

    def _check(self, windows: Any, route: Any) -> tuple[np.ndarray, np.ndarray, bool]:
        w, r = np.asarray(windows), np.asarray(route)
        single = w.ndim == 3
        if single:
            w, r = w[None], r[None]
        want_w = (self.tau_in, self.grid.rows, self.grid.cols)
        want_r = (self.tau_in + self.tau_out, 2)
        if w.ndim != 4 or w.shape[1:] != want_w:
            raise ValueError(
                f"windows must have shape (B, {', '.join(map(str, want_w))}) (this model's "
                f"tau_in and grid), got {np.shape(windows)}"
            )
        if r.ndim != 3 or r.shape[1:] != want_r or len(r) != len(w):
            raise ValueError(
                f"reference route must have shape (B, {want_r[0]}, 2), got {np.shape(route)}"
            )
        if not np.all(np.isfinite(r)):
            raise ValueError("route has non-finite values")
        largest = float(np.abs(w).max(initial=0))  # one pass: NaN and inf reach the maximum
        if not np.isfinite(largest):
            raise ValueError("windows has non-finite values")
        if largest > 1.0 + 1e-6:
            raise ValueError("windows must lie in [-1, 1] (Octree.dense_window's scale)")
        return np.ascontiguousarray(w, np.float32), np.ascontiguousarray(r, np.float32), single

    def decode(
        self, windows: Any, route: Any, beam_width: int = 5, blocked: Any = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Classes ``(B, K, τo)`` and scores ``(B, K)`` for a batch: from the unrolled graph of
        this width and precision where there is one and nothing is ``blocked``, else by beam
        search on the host over the (float32) encoder and step graphs."""
        w, r, _ = self._check(windows, route)
        return self._decode(w, r, beam_width, blocked)

    def _decode(
        self, w: np.ndarray, r: np.ndarray, beam_width: int, blocked: Any
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`decode` of inputs :meth:`_check` has passed (checked once per call)."""
        if beam_width < 1:
            raise ValueError(f"beam_width must be >= 1, got {beam_width}")
        feeds = {"windows": w, "route": r}
        greedy, beam = f"greedy{self._suffix}", f"beam{beam_width}{self._suffix}"
        if blocked is None and beam_width == 1 and greedy in self.sessions:
            (classes,) = self.sessions[greedy].run(None, feeds)
            return classes[:, None], np.full((len(w), 1), np.nan, np.float32)
        if blocked is None and beam in self.sessions:
            classes, scores = self.sessions[beam].run(None, feeds)
            return classes, scores
        if not {"encoder", "step"} <= set(self.sessions):
            what = f"beam width {beam_width}" + (" with a mask" if blocked is not None else "")
            raise ValueError(f"{what} needs the encoder and step graphs; loaded: {self.forms}")
        return self._host_beam(w, r, beam_width, blocked)

    def _host_beam(self, w: np.ndarray, r: np.ndarray, k: int, blocked: Any):
        b, n = len(w), self.grid.num_classes
        context, h, c = self.sessions["encoder"].run(None, {"windows": w, "route": r})
        context = np.repeat(context, k, axis=0)
        h, c = np.repeat(h, k, axis=1), np.repeat(c, k, axis=1)
        penalty = None
        if blocked is not None:
            mask = np.asarray(blocked, bool).reshape(b, n)
            penalty = np.repeat(np.where(mask, -1e9, 0.0).astype(np.float32), k, axis=0)
        scores = np.full((b, k), -1e9, np.float32)
        scores[:, 0] = 0.0
        prev = np.full(b * k, self.start_class, np.int64)
        history = np.zeros((b * k, 0), np.int64)
        step = self.sessions["step"]
        for _ in range(self.tau_out):
            logp, h, c = step.run(None, {"prev": prev, "context": context, "h": h, "c": c})
            if penalty is not None:
                logp = logp + penalty
            total = (scores.reshape(b * k, 1) + logp).reshape(b, k * n)
            idx = _top(total, k)
            scores = np.take_along_axis(total, idx, axis=1)
            parent, cls = np.divmod(idx, n)
            rows = (np.arange(b)[:, None] * k + parent).reshape(-1)
            prev = cls.reshape(-1).astype(np.int64)
            h, c = h[:, rows], c[:, rows]
            history = np.concatenate([history[rows], prev[:, None]], axis=1)
        return history.reshape(b, k, self.tau_out), scores

    def predict(
        self,
        windows: Any,
        route: Any,
        beam_width: int = 5,
        blocked: Any = None,
    ) -> np.ndarray:
        """The next τo points (m, ego frame at t) of the best hypothesis: ``(τo, 2)`` for one
        sample (``windows`` ``(τi, rows, cols)``, ``route`` ``(τi + τo, 2)``), ``(B, τo, 2)``
        for a batch. :meth:`predict_full` also gives the beams, scores and world frame."""
        w, r, single = self._check(windows, route)
        if blocked is not None and single:
            blocked = np.asarray(blocked)[None]
        classes, _ = self._decode(w, r, beam_width, blocked)
        traj = self._centres[classes[:, 0]]
        return traj[0] if single else traj

    def predict_full(
        self,
        windows: Any,
        route: Any,
        beam_width: int = 5,
        pose: Any = None,
        blocked: Any = None,
    ) -> Any:
        """Like :meth:`predict`, as a :class:`Prediction` (a list of them for a batch): the best
        trajectory, its classes, every beam's trajectory and score, and with ``pose``
        ``(x, y, yaw)`` the world frame. ``blocked`` ``(rows, cols)`` bool masks cells (for
        example occupied ones) out of the search."""
        w, r, single = self._check(windows, route)
        if blocked is not None and single:
            blocked = np.asarray(blocked)[None]
        classes, scores = self._decode(w, r, beam_width, blocked)
        out = []
        for i in range(len(w)):
            hyps = self._centres[classes[i]]
            world = None
            if pose is not None:
                p = np.asarray(pose, dtype=np.float64)
                world = ego_to_world(hyps[0], p if p.ndim == 1 else p[i])
            out.append(Prediction(hyps[0], classes[i, 0], hyps, scores[i], world))
        return out[0] if single else out
