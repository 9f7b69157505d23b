"""Perturbed expert drives: recoveries in the data, clean labels."""

from __future__ import annotations

import numpy as np
import pytest

import octopath as op
from octopath.data.dataset import DatasetConfig, samples_from_recording
from octopath.data.recording import Recording
from octopath.grid import GridSpec
from octopath.sim import default_calibration, record_episode


def _log(sim: op.Simulator, seed: int) -> dict[str, np.ndarray]:
    ep = sim.episode(seed)
    while ep.next_frame() is not None:
        pass
    return ep.log()


def test_no_perturbation_changes_nothing():
    plain = _log(op.Simulator("indoor", None, duration=8.0), 3)
    off = _log(op.Simulator("indoor", None, duration=8.0, perturb_rate=0.0), 3)
    for k in plain:
        np.testing.assert_array_equal(plain[k], off[k], err_msg=k)
    assert not plain["perturbed"].any()


def test_perturbed_steps_hold_the_perturbing_turn_and_the_expert_recovers():
    sim = op.Simulator("outdoor", None, duration=30.0, perturb_rate=0.4,
                       perturb_duration=(0.5, 1.0), perturb_yaw_rate=0.6)  # fmt: skip
    log = _log(sim, 5)
    p = log["perturbed"].astype(bool)
    assert 0.02 < p.mean() < 0.5
    np.testing.assert_allclose(np.abs(log["cmd_omega"][p]), 0.6)
    # every perturbation is one run of 0.5 to 1.0 s
    edges = np.flatnonzero(np.diff(p.astype(int)))
    runs = np.diff(edges)[::2] * 0.01 if p[0] == 0 else np.diff(edges)[1::2] * 0.01
    assert np.all((runs > 0.49) & (runs < 1.02)), runs
    assert not log["in_collision"].any()
    assert sim.params["perturb_rate"] == 0.4
    # the same seed gives the same perturbations
    np.testing.assert_array_equal(_log(sim, 5)["perturbed"], log["perturbed"])


def test_bad_perturbation_parameters():
    with pytest.raises(ValueError, match="perturb_rate"):
        op.Simulator("indoor", None, perturb_rate=-1.0)
    with pytest.raises(ValueError, match="perturb_duration"):
        op.Simulator("indoor", None, perturb_rate=1.0, perturb_duration=(2.0, 1.0))


def test_dataset_keeps_only_samples_whose_future_is_the_experts(tmp_path):
    cal = default_calibration()
    if cal is None:
        pytest.skip("the Pandar40P calibration next to the repository is absent")
    sim = op.Simulator("outdoor", cal, duration=12.0, azimuth_step=2.0, perturb_rate=0.5)
    record_episode(sim, 9, tmp_path / "rec")
    states = Recording(tmp_path / "rec").states()
    perturbed_t = states["t"][states["perturbed"] > 0.5]
    assert len(perturbed_t) > 0
    cfg = DatasetConfig(grid=GridSpec(cell=0.5, rows=24, cols=24, x_min=-2.0, y_min=-6.0),
                        resolution=0.4, tau_in=2, tau_out=3, dt=0.5)  # fmt: skip
    s = samples_from_recording(tmp_path / "rec", cfg)
    assert len(s["t"]) > 0
    for t in s["t"]:
        assert not np.any((perturbed_t > t - 1e-9) & (perturbed_t <= t + 1.5 + 1e-9))
    # and some samples start right after a perturbation: the recoveries
    ends = perturbed_t[np.flatnonzero(np.diff(perturbed_t) > 0.02)]
    assert any(np.any((s["t"] > e) & (s["t"] < e + 1.0)) for e in ends)
