"""OctoPath's encoder-decoder (paper §4.1 and Fig. 1).

* Encoder: a recurrent network over the τi inputs. Step i reads the flattened octree window
  ``X^<i>`` (no convolutions, as the paper states) through one linear embedding, concatenated
  with the reference route ``z_ref`` (all τi + τo ego points, scaled by the grid size). Its final
  state is the context ("thought vector").
* Decoder: a recurrent network started from the context; step k reads the embedding of the
  previous class (the robot's own cell at k = 1; see :class:`CellEmbedding`) and the context,
  and a linear layer gives log-probabilities over the N grid cells (log-softmax, trained with NLL).

LSTM by default, as the paper's text says; GRU as an option, since its equations are GRU's.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from octopath.nn.config import ModelConfig


class CellEmbedding(nn.Module):
    """Embedding of a class: a learned vector per cell plus a linear map of the cell's position
    (row and column scaled to [-1, 1]), so that neighbouring cells start out similar."""

    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        self.table = nn.Embedding(cfg.num_classes, cfg.class_embed)
        rows = torch.arange(cfg.num_classes) // cfg.cols
        cols = torch.arange(cfg.num_classes) % cfg.cols
        pos = torch.stack(
            [2 * rows / max(cfg.rows - 1, 1) - 1, 2 * cols / max(cfg.cols - 1, 1) - 1], 1
        )
        self.register_buffer("position", pos.float(), persistent=False)
        self.from_position = nn.Linear(2, cfg.class_embed)

    def forward(self, classes: torch.Tensor) -> torch.Tensor:
        return self.table(classes) + self.from_position(self.position[classes])


def add_encoder(m: nn.Module, cfg: ModelConfig) -> None:
    """The encoder's layers on ``m`` (OctoPath's and the regression baseline's are the same):
    ``window_embed``, ``encoder`` and ``drop``, read by :func:`encode`."""
    rnn = nn.LSTM if cfg.cell == "lstm" else nn.GRU
    route_dim = 2 * (cfg.tau_in + cfg.tau_out)
    m.window_embed = nn.Linear(cfg.rows * cfg.cols, cfg.window_embed)
    m.encoder = rnn(cfg.window_embed + route_dim, cfg.hidden, cfg.layers, batch_first=True)
    m.drop = nn.Dropout(cfg.dropout)


def encode(m: nn.Module, windows: torch.Tensor, route: torch.Tensor):
    """The encoder shared by OctoPath and the regression baseline: each window through the
    linear embedding (and dropout), with the scaled route, into the recurrent encoder; returns
    the context (its last layer's final state, after dropout) and the whole final state."""
    cfg = m.cfg
    b = windows.shape[0]
    x = m.drop(torch.relu(m.window_embed(windows.reshape(b, cfg.tau_in, -1))))
    r = (route.reshape(b, 1, -1) / cfg.route_scale).expand(-1, cfg.tau_in, -1)
    _, state = m.encoder(torch.cat([x, r], dim=-1))
    h = state[0] if isinstance(state, tuple) else state
    return m.drop(h[-1]), state


class OctoPathNet(nn.Module):
    """The encoder-decoder; ``forward`` is teacher-forced training, the rest is decoding."""

    def __init__(self, cfg: ModelConfig, start_class: int) -> None:
        super().__init__()
        self.cfg = cfg
        self.start_class = start_class
        add_encoder(self, cfg)
        rnn = nn.LSTM if cfg.cell == "lstm" else nn.GRU
        self.class_embed = CellEmbedding(cfg)
        self.decoder = rnn(cfg.class_embed + cfg.hidden, cfg.hidden, cfg.layers, batch_first=True)
        self.out = nn.Linear(cfg.hidden, cfg.num_classes)
        if cfg.position_head:
            self.locate = nn.Linear(cfg.hidden, 2)
            self.log_sigma = nn.Parameter(torch.tensor(math.log(2.0 / max(cfg.rows, cfg.cols))))

    def logits(self, y: torch.Tensor) -> torch.Tensor:
        """Output logits over the N cells for decoder outputs ``y`` ``(..., hidden)``.

        A free logit per cell (``out``), plus with ``position_head`` a located term: the
        log-density of an isotropic Gaussian at ``μ = locate(y)`` over the cells' positions
        (row and column scaled to [-1, 1]), ``−‖p − μ‖² / 2σ²`` with a learned σ, written
        without the per-step constant ``‖μ‖²``. Still a softmax over classes, but the network
        can say *where* before it has learned *which cell*, so it trains from far fewer drives;
        the free logits keep it multi-modal."""
        z = self.out(y)
        if not self.cfg.position_head:
            return z
        pos = self.class_embed.position
        inv = torch.exp(-2.0 * self.log_sigma)
        return z + inv * (self.locate(y) @ pos.T - 0.5 * (pos * pos).sum(-1))

    def encode(self, windows: torch.Tensor, route: torch.Tensor):
        """Windows ``(B, τi, rows, cols)`` and route ``(B, τi+τo, 2)`` → (context, state)."""
        return encode(self, windows, route)

    def step(self, prev: torch.Tensor, context: torch.Tensor, state):
        """One decoder step: previous classes ``(B,)`` → log-probabilities ``(B, N)``, state."""
        x = torch.cat([self.class_embed(prev), context], dim=-1).unsqueeze(1)
        y, state = self.decoder(x, state)
        return torch.log_softmax(self.logits(y[:, 0]), dim=-1), state

    def start(self, batch: int, device: torch.device | None = None) -> torch.Tensor:
        """The start tokens: the robot's own cell."""
        return torch.full((batch,), self.start_class, dtype=torch.long, device=device)

    def forward(
        self, windows: torch.Tensor, route: torch.Tensor, labels: torch.Tensor
    ) -> torch.Tensor:
        """Teacher forcing: log-probabilities ``(B, τo, N)`` of each step given the true past."""
        context, state = self.encode(windows, route)
        b = windows.shape[0]
        prev = torch.cat([self.start(b, windows.device)[:, None], labels[:, :-1]], dim=1)
        x = torch.cat([self.class_embed(prev), context[:, None].expand(-1, self.cfg.tau_out, -1)],
                      dim=-1)  # fmt: skip
        y, _ = self.decoder(x, state)
        return torch.log_softmax(self.logits(y), dim=-1)

    @torch.no_grad()
    def greedy(self, windows: torch.Tensor, route: torch.Tensor) -> torch.Tensor:
        """Most likely class at each step ``(B, τo)``."""
        context, state = self.encode(windows, route)
        prev = self.start(windows.shape[0], windows.device)
        out = []
        for _ in range(self.cfg.tau_out):
            logp, state = self.step(prev, context, state)
            prev = logp.argmax(dim=-1)
            out.append(prev)
        return torch.stack(out, dim=1)

    @torch.no_grad()
    def beam(
        self,
        windows: torch.Tensor,
        route: torch.Tensor,
        width: int = 5,
        blocked: torch.Tensor | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Beam search: the ``width`` best class sequences ``(B, width, τo)`` and their total
        log-probabilities ``(B, width)``, best first. ``blocked`` ``(B, N)`` bool masks cells
        (for example occupied ones) out of every step."""
        return beam_search(self, windows, route, width, blocked)


NEG = -1.0e9
"""Score of an impossible hypothesis (finite, so exported graphs need no infinities)."""


def beam_search(model: OctoPathNet, windows, route, width: int, blocked=None):
    """Beam search written with fixed-shape tensor ops only, so tracing unrolls it into one
    ONNX graph; see :meth:`OctoPathNet.beam`."""
    b, n, k = windows.shape[0], model.cfg.num_classes, width
    context, state = model.encode(windows, route)

    def expand(t: torch.Tensor) -> torch.Tensor:  # (L, B, H) -> (L, B*K, H)
        return t.repeat_interleave(k, dim=1)

    state = tuple(expand(s) for s in state) if isinstance(state, tuple) else expand(state)
    context = context.repeat_interleave(k, dim=0)
    penalty = None if blocked is None else blocked.float().repeat_interleave(k, dim=0) * NEG
    first = torch.full((1, k), NEG, dtype=windows.dtype, device=windows.device)
    first[0, 0] = 0.0
    scores = first.expand(b, k)
    prev = model.start(b * k, windows.device)
    history = []
    base = (torch.arange(b, device=windows.device) * k)[:, None]
    for _ in range(model.cfg.tau_out):
        logp, state = model.step(prev, context, state)
        if penalty is not None:
            logp = logp + penalty
        total = (scores.reshape(b * k, 1) + logp).reshape(b, k * n)
        scores, idx = total.topk(k, dim=1)
        parent = torch.div(idx, n, rounding_mode="trunc")  # idx >= 0: trunc is floor, no Xor
        prev = (idx - parent * n).reshape(b * k)
        rows = (base + parent).reshape(b * k)
        state = (
            tuple(s.index_select(1, rows) for s in state)
            if isinstance(state, tuple)
            else state.index_select(1, rows)
        )
        history = [h.index_select(0, rows) for h in history] + [prev]
    return torch.stack(history, dim=1).reshape(b, k, model.cfg.tau_out), scores


class RegressionNet(nn.Module):
    """The regression baseline (after Altché and de La Fortelle, 2017): OctoPath's encoder with
    a head that regresses the τo ego positions directly (MSE)."""

    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        self.cfg = cfg
        add_encoder(self, cfg)
        self.head = nn.Linear(cfg.hidden, 2 * cfg.tau_out)

    def forward(self, windows: torch.Tensor, route: torch.Tensor) -> torch.Tensor:
        """Positions ``(B, τo, 2)`` in metres, ego frame."""
        context, _ = encode(self, windows, route)
        return self.head(context).reshape(-1, self.cfg.tau_out, 2) * self.cfg.route_scale
