"""The arm's calibration stage (wormjax.tasks.arm.calibration): the two scalars it sets, its
config's errors, a grid run on the C engine that picks the cheapest point, and its resume."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import wormjax.tasks.arm.calibration as C
from wormjax.experiments.config import ConfigError, config_from_dict
from wormjax.experiments.schedule import stage_configs
from wormjax.tasks.arm.task import MjxArmTask

ROOT = Path(__file__).resolve().parents[1]
EDGE = ROOT / "experiments/results/mjx_arm/stages/5-edge"


def _config(**task):
    table = {
        "kind": "mjx_arm_calibration",
        "init": "params",
        "init_params": str(EDGE),
        "scenes": 2,
        "hold_weights": [0.0, 4.0],
        "release_gains": [1.0],
        "calibration_seeds": [7],
        **task,
    }
    return config_from_dict({"task": table, "output": {"progress": False}})


def test_calibrated_params_set_the_hold_and_scale_the_release_trigger():
    task = MjxArmTask.build("kinematic", scenes=1, grasp_holds=True)
    hold, release = C.hold_synapses(task.controller), C.release_synapses(task.controller)
    names = task.controller.structure.names
    assert hold.size == 14 and release.size == 10
    assert {names[task.controller.structure.syn_post[i]] for i in release} == {"t_at_b"}
    params = C.calibrated_params(task.controller, task.base, 3.0, 1.5)
    w0, w = np.asarray(task.base.w), np.asarray(params.w)
    np.testing.assert_array_equal(w[hold], 3.0)
    np.testing.assert_allclose(w[release], 1.5 * w0[release], rtol=1e-6)
    rest = np.setdiff1d(np.arange(w.size), np.concatenate([hold, release]))
    np.testing.assert_array_equal(w[rest], w0[rest])
    plain = MjxArmTask.build("kinematic", scenes=1)
    with pytest.raises(ValueError, match="no hold synapses"):
        C.calibrated_params(plain.controller, plain.base, 1.0, 1.0)


@pytest.mark.parametrize(
    "task, key",
    [
        ({"grasp_holds": False}, "task.grasp_holds"),
        ({"hold_weights": []}, "task.hold_weights"),
        ({"release_gains": [-1.0]}, "task.release_gains"),
        ({"calibration_seeds": []}, "task.calibration_seeds"),
    ],
)
def test_config_errors_name_the_key(task, key):
    with pytest.raises(ConfigError, match=key):
        _config(**task)


def test_the_schedule_calibrates_after_edge_and_trains_the_hold_design_in_mjx():
    stages = {f.split("-", 1)[1]: c for f, c in stage_configs(ROOT / "experiments/mjx_arm.toml")}
    names = list(stages)
    assert names.index("calibrate") == names.index("edge") + 1 == names.index("mjx") - 1
    assert stages["calibrate"].task.kind == "mjx_arm_calibration"
    assert stages["calibrate"].task.grasp_holds and stages["mjx"].task.grasp_holds


def test_a_grid_run_keeps_the_cheapest_point_and_resumes(tmp_path, monkeypatch):
    config = _config()
    summary = C.run_calibration(config, tmp_path)
    rows = [json.loads(line) for line in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    assert [(r["hold_w"], r["release_gain"]) for r in rows] == [(0.0, 1.0), (4.0, 1.0)]
    for r in rows:
        assert r["cost"] == pytest.approx(10.0 * (1 - r["in_order"]) + (1 - r["placed"]))
    best = min(rows, key=lambda r: r["cost"])
    assert (summary["hold_w"], summary["best_cost"]) == (best["hold_w"], best["cost"])
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved["hold_w"] == best["hold_w"] and saved["total_s"] > 0
    vector = np.load(tmp_path / "best.npy")
    task = MjxArmTask.build("kinematic", scenes=1, base=vector, grasp_holds=True)
    assert vector.shape == (850,)  # the hold design's whole vector
    np.testing.assert_array_equal(
        np.asarray(task.base.w)[C.hold_synapses(task.controller)], best["hold_w"]
    )
    # evaluate / render try a calibration run's vector on the arm task's hold design
    from wormjax.cli.run import _task_and_vector
    from wormjax.experiments.config import config_to_toml

    (tmp_path / "config.toml").write_text(config_to_toml(config))
    _, arm, x = _task_and_vector(tmp_path / "config.toml", tmp_path)
    assert (arm.stage, arm.grasp_holds) == ("mjx", True)
    np.testing.assert_allclose(arm.full_vector(x), vector, rtol=0, atol=1e-6)
    # a resumed run reads its points back and evaluates nothing again
    monkeypatch.setattr(C, "_rates", lambda *a: pytest.fail("a finished point ran again"))
    with open(tmp_path / "metrics.jsonl", "a") as f:  # a line a crash cut short: skipped
        f.write('{"phase": "calib')
    again = C.run_calibration(config, tmp_path, resume=True)
    assert len((tmp_path / "metrics.jsonl").read_text().splitlines()) == 2
    assert again["best_cost"] == summary["best_cost"]
    np.testing.assert_array_equal(np.load(tmp_path / "best.npy"), vector)


def test_the_shipped_vector_is_of_the_hold_design():
    from wormjax.tasks.arm.task import holds_design

    assert holds_design(np.load(ROOT / "experiments/results/mjx_arm/best.npy"))
    assert not holds_design(np.load(EDGE / "best.npy"))
    with pytest.raises(ValueError, match="808, 850"):
        holds_design(np.zeros(5))


def test_noisy_copies_average_into_a_point(tmp_path, monkeypatch):
    """With weight noise each point's rates are the mean over its perturbed copies: the first
    unperturbed, the others different from it and from each other."""
    seen = []

    def rates(task, scenes, x):
        seen.append(np.asarray(x))
        return (len(seen) % 2, 1.0)  # placed 1, 0, 1 ... by copy

    monkeypatch.setattr(C, "_rates", rates)
    config = _config(hold_weights=[4.0], weight_noise_std=0.02, noise_draws=3)
    summary = C.run_calibration(config, tmp_path)
    assert len(seen) == 3
    np.testing.assert_allclose(np.std(seen[1] - seen[0]), 0.02, rtol=0.2)
    assert not np.array_equal(seen[1], seen[2])
    assert summary["placed"] == pytest.approx(2 / 3)
    row = json.loads((tmp_path / "metrics.jsonl").read_text())
    assert (row["weight_copies"], row["weight_noise_std"]) == (3, 0.02)
