"""The experiment config is typed and checked before any work (issue 16): a typo at any
nesting level names its key path and nothing is created; every shipped config loads and
comes back from its plain form; the command line's defaults are the configs' own."""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import json
from pathlib import Path

import pytest

import octopath as op
import octopath.cli as cli
from octopath.data.inputs import DatasetConfig
from octopath.evaluate.config import (
    ExperimentConfig,
    HybridAStarConfig,
    RRTConfig,
    builtin_config,
    config_from_dict,
    load_config,
    stale_stages,
)
from octopath.grid import GridSpec
from octopath.nn.config import ModelConfig, TrainConfig

CONFIGS = sorted((Path(op.__file__).parent / "configs").glob("*.json"))

SMALL = {
    "seed": 3,
    "settings": [{"name": "indoor", "family": "indoor", "train": {"circle": 2},
                  "test": {"circle": 1}}],
    "dataset": {"resolution": 0.4, "tau_in": 2,
                "grid": {"cell": 0.5, "rows": 16, "cols": 16, "x_min": -2.0, "y_min": -4.0}},
    "octopath": {"epochs": 1, "mirror": True, "model": {"hidden": 16}},
    "heatmap": {"model": {"width": 4}},
    "ablation": {"models": [{}, {"layers": 2}]},
    "hybrid_astar": {"time_budget": 0.1, "footprint": [0.9, 0.7]},
    "rrt": {"max_iterations": 50},
    "perturb": {"perturb_rate": 0.1},
    "closed_loop": {"episodes": 0},
}  # fmt: skip


def _with_typo(path: str) -> dict:
    """SMALL with ``path`` (``a.b[1].c``) set: its last key is the typo."""
    cfg = json.loads(json.dumps(SMALL))
    keys = path.replace("[", ".").replace("]", "").split(".")
    node = cfg
    for k in keys[:-1]:
        node = node[int(k)] if isinstance(node, list) else node.setdefault(k, {})
    node[keys[-1]] = 1
    return cfg


TYPOS = ["epochz", "settings[0].famliy", "dataset.resolutoin", "dataset.grid.rowz",
         "octopath.epocs", "octopath.model.hiden", "regression.model.layerz",
         "heatmap.model.depth", "hybrid_astar.step_lenght", "rrt.max_iteratons",
         "ablation.epoch", "ablation.models[1].layerz", "closed_loop.episodez",
         "perturb.perturb_rat"]  # fmt: skip


@pytest.mark.parametrize("path", TYPOS)
def test_a_typo_at_any_level_names_its_key_path_before_any_work(tmp_path, capsys, path):
    (tmp_path / "bad.json").write_text(json.dumps(_with_typo(path)))
    out = tmp_path / "run"
    assert cli.main(["evaluate", str(tmp_path / "bad.json"), str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"octopath evaluate: config.{path}: unknown key"), err
    assert not out.exists()


def test_a_close_typo_gets_the_key_it_meant():
    with pytest.raises(ValueError, match=r"step_lenght: unknown key \(did you mean `step_length`"):
        config_from_dict(_with_typo("hybrid_astar.step_lenght"))


def test_a_bad_value_names_the_path_of_its_field():
    cases = {("dataset", "grid", "rows"): (2.5, "config.dataset.grid.rows must be a whole"),
             ("octopath", "model", "dropout"): (1.5, "config.octopath.model.dropout must be <"),
             ("octopath", "model", "rows"): (8, "config.octopath.model.rows: comes from the"),
             ("dataset", "seed"): (4, "config.dataset.seed: the dataset uses"),
             ("hybrid_astar", "heading_bins"): (0, "config.hybrid_astar: "),
             ("closed_loop", "episodes"): (-1, "config.closed_loop.episodes must be >= 0"),
             }  # fmt: skip
    for keys, (value, message) in cases.items():
        cfg = json.loads(json.dumps(SMALL))
        node = cfg
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        node[keys[-1]] = value
        with pytest.raises(ValueError) as info:
            config_from_dict(cfg)
        assert str(info.value).startswith(message), (keys, str(info.value))


def test_the_sections_are_typed_with_what_they_derive():
    cfg = config_from_dict(SMALL)
    assert isinstance(cfg.dataset, DatasetConfig) and cfg.dataset.seed == 3
    assert cfg.dataset.grid == GridSpec(0.5, 16, 16, -2.0, -4.0)
    assert isinstance(cfg.octopath, TrainConfig) and cfg.octopath.seed == 3
    model = cfg.octopath.model
    assert isinstance(model, ModelConfig) and model.hidden == 16
    assert (model.rows, model.cols, model.tau_in, model.tau_out) == (16, 16, 2, 10)
    assert cfg.regression.model == ModelConfig(rows=16, cols=16, tau_in=2)
    assert cfg.heatmap.model == {"width": 4}
    assert isinstance(cfg.hybrid_astar, HybridAStarConfig) and isinstance(cfg.rrt, RRTConfig)
    assert cfg.hybrid_astar.kwargs() == {"footprint": (0.9, 0.7), "time_budget": 0.1}
    with pytest.warns(DeprecationWarning, match="kwargs"):
        assert dict(**cfg.hybrid_astar) == cfg.hybrid_astar.kwargs()
    with pytest.warns(DeprecationWarning):
        assert cfg.rrt["max_iterations"] == 50 and "seed" not in cfg.rrt
    # typed sections are taken as they are, and still checked against the rest
    same = dataclasses.replace(
        cfg, hybrid_astar=HybridAStarConfig(time_budget=0.1, footprint=(0.9, 0.7))
    )
    assert same == cfg
    with pytest.raises(ValueError, match=r"config\.dataset\.seed: is 0, the experiment's is 3"):
        dataclasses.replace(cfg, dataset=DatasetConfig())
    with pytest.raises(ValueError, match=r"config.octopath.model.rows is 64, the dataset's is 16"):
        dataclasses.replace(cfg, octopath=TrainConfig(model=ModelConfig()))
    grid = SMALL["dataset"]["grid"]
    with pytest.raises(ValueError, match=r"config\.octopath\.mirror: needs a grid symmetric"):
        dataclasses.replace(cfg, dataset={**SMALL["dataset"], "grid": {**grid, "y_min": -3.0}})


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.name)
def test_every_shipped_config_loads_and_comes_back_from_its_plain_form(path):
    raw = json.loads(path.read_text())
    cfg = load_config(path)
    assert cfg == load_config(path.stem) and builtin_config(path.stem) == path
    plain = cfg.to_dict()
    assert config_from_dict(plain) == cfg
    assert json.loads(json.dumps(plain)) == plain
    # a run folder holds the file's own (sparse) form or the full one: the same stages
    assert stale_stages(config_from_dict(raw).to_dict(), plain) == []
    for key, value in raw.items():  # whatever the file sets is what the config holds
        if key in ("hybrid_astar", "rrt"):
            assert plain[key] == value, key


def test_the_planner_sections_name_exactly_the_planners_keywords():
    """The typed sections hold every keyword of what they feed, so none drifts: hybrid A*'s
    from the binding's stub (which tests/test_stubs.py holds to the compiled module), Neural
    RRT*'s from its signature plus :class:`~octopath.RRTStar`'s (the stub) that it passes on."""
    tree = ast.parse((Path(op.__file__).parent / "_core.pyi").read_text())

    def keywords(name: str) -> list[str]:
        (cls,) = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == name]
        (new,) = [n for n in cls.body if isinstance(n, ast.FunctionDef) and n.name == "__new__"]
        return [a.arg for a in new.args.kwonlyargs]

    assert [f.name for f in dataclasses.fields(HybridAStarConfig)] == keywords("HybridAStar")
    pytest.importorskip("torch")
    from octopath.nn.heatmap import NeuralRRTStar

    own = [p for p, v in inspect.signature(NeuralRRTStar).parameters.items()
           if v.kind == v.KEYWORD_ONLY and p not in ("robot", "seed")]  # fmt: skip
    passed_on = set(keywords("RRTStar")) - {"step_size", "seed"} - set(own)
    assert {f.name for f in dataclasses.fields(RRTConfig)} == set(own) | passed_on


def _parse(command: list[str]) -> argparse.Namespace:
    return cli.build_parser().parse_args(command)


def test_the_command_lines_defaults_are_the_configs_defaults():
    """``octopath dataset`` and ``octopath train`` with no options build the configs' defaults,
    and every other default is that of the function or config it feeds."""
    assert cli.dataset_config(_parse(["dataset", "rec", "out"])) == DatasetConfig()
    train = cli.train_config(_parse(["train", "data", "out"]))
    assert dataclasses.replace(train, model={}) == TrainConfig()
    assert ModelConfig(**train.model) == ModelConfig()
    experiment = {f.name: f.default for f in dataclasses.fields(ExperimentConfig)}
    assert _parse(["export", "m", "o"]).beam_width == experiment["beam_width"]
    sim = _parse(["simulate", "out"])
    assert (sim.duration, sim.azimuth_step) == (experiment["duration"], experiment["azimuth_step"])
    from octopath.latency import bench_latency

    bl = _parse(["bench-latency", "m"])
    for name in ("threads", "iterations", "beam_width"):
        assert getattr(bl, name) == inspect.signature(bench_latency).parameters[name].default
