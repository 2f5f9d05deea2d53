"""The arm task's schedule (experiments/mjx_arm.toml), its CLI and its stage costs under jit (a file
of its own so that the suite's workers share the arm's tests)."""

from __future__ import annotations

import json
from pathlib import Path

import jax
import numpy as np
import pytest

from wormjax.circuit.compiled import count_trainable
from wormjax.tasks.arm.task import MjxArmTask

CONFIG = Path(__file__).resolve().parents[1] / "experiments" / "mjx_arm.toml"


def test_schedule_runs_stages_in_sequence_and_resumes(tmp_path):
    """The shipped schedule's stages in order; a two-stage file at tiny settings: the second stage
    starts from the first's result; resuming a finished schedule runs nothing again."""
    from wormjax.experiments.schedule import run_schedule, stage_configs

    tiny = [
        "memetic.pop_size=4",
        "memetic.local_steps=1",
        "memetic.max_rounds=1",
        "gradient.steps=1",
        "task.scenes=1",
        "output.plots=false",
        "output.progress=false",
    ]
    stages = stage_configs(CONFIG, tiny)
    assert [name for name, _ in stages] == [
        "0-motor",
        "1-triggers",
        "2-kinematic",
        "3-wide",
        "4-wider",
        "5-edge",
        "6-calibrate",
        "7-mjx",
    ]
    assert all(c.task.action_mode == "joint" for _, c in stages)
    edge = dict(stages)["5-edge"]  # its own training scenes, from wider squares
    assert (edge.task.workspace_m, edge.task.scenes, edge.experiment.seed) == (0.14, 128, 1)
    assert dict(stages)["7-mjx"].task.workspace_m == 0.1
    text = CONFIG.read_text().split("[[schedule]]")[0]
    two = tmp_path / "two.toml"
    two.write_text(
        text
        + '[[schedule]]\nname = "triggers"\nset = ["task.stage=triggers", '
        + '"optimizer.name=gradient"]\n'
        + '[[schedule]]\nname = "kinematic"\nset = ["task.stage=kinematic"]\n'
    )
    out = tmp_path / "run"
    first = run_schedule(two, out, tiny)
    assert (out / "1-kinematic" / "summary.json").is_file()
    assert "0-triggers" in (out / "1-kinematic" / "config.toml").read_text()
    total = count_trainable(MjxArmTask.build("motor", scenes=1).controller.mask)
    assert first[0].best_vector.shape == (total,)
    again = run_schedule(None, out, resume=True)
    assert again[-1].best_cost == first[-1].best_cost


def test_evaluate_cli_reads_the_arm_schedule(tmp_path, capsys):
    """`wormjax evaluate experiments/mjx_arm.toml --params DIR ... --json`: one JSON line with the
    interface's fields (the surrogate keeps it cheap)."""
    from wormjax.cli import main

    task = MjxArmTask.build("mjx", scenes=1)
    np.save(tmp_path / "best.npy", task.full_vector(task.initial_vector()))
    args = ["evaluate", str(CONFIG), "--params", str(tmp_path), "--scenes", "2", "--seed", "1"]
    record = tmp_path / "results" / "r.jsonl"
    more = ["--simulator", "surrogate", "--json", "--record", str(record), "--label", "design"]
    assert main(args + more) == 0
    row = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert {"success_rate", "command_order_ok_rate"} <= set(row) and row["scenes"] == 2
    # --record: the same figures, with what reruns them
    (saved,) = [json.loads(line) for line in record.read_text().splitlines()]
    assert {k: saved[k] for k in row} == row and saved["label"] == "design"
    assert saved["command"].startswith("wormjax evaluate ") and "--record" in saved["command"]
    assert saved["benchmark"] == "wormjax_evaluate" and saved["params"] == str(tmp_path)
    assert {"device", "versions", "commit"} <= set(saved) and "jax" in saved["versions"]
    assert main(args + ["--simulator", "gazebo", "--json"]) == 2
    assert "mujoco, mjx, surrogate" in capsys.readouterr().err


def test_render_cli_takes_the_scene_kind(tmp_path, capsys):
    """`wormjax render RUN --scene workspace_10cm`: a stage trained on other squares (the edge
    stage's 14 cm) is drawn on the test distribution's; an unknown kind names the choices."""
    from wormjax.cli import main

    run = tmp_path / "run"
    run.mkdir()
    base = CONFIG.read_text().split("[[schedule]]")[0]
    (run / "config.toml").write_text(base.replace("workspace_m = 0.1 ", "workspace_m = 0.14 "))
    assert "workspace_m = 0.14" in (run / "config.toml").read_text()
    task = MjxArmTask.build("motor", scenes=1)
    np.save(run / "best.npy", task.full_vector(task.initial_vector()))
    args = ["render", str(run), "--seed", "1", "--every", "1000", "--simulator", "surrogate"]
    assert main(args + ["--scene", "workspace_10cm"]) == 0
    wrote = capsys.readouterr().out
    assert all(f"wrote {run / name}" in wrote for name in ("episode.png", "commands.png", "episode.gif"))
    assert main(args + ["--scene", "workspace_5cm"]) == 2
    assert "workspace_10cm" in capsys.readouterr().err


def test_evaluate_cli_tries_the_whole_trained_vector(tmp_path):
    """The schedule's last stage trains only the weights; `evaluate` / `render` must still run
    the trained thresholds and slopes (they once came from the design: a controller that placed
    half the cubes on the C engine placed none through the CLI)."""
    from wormjax.cli.run import _task_and_vector

    design = MjxArmTask.build("motor", scenes=1, grasp_holds=True)  # the mjx stage's design
    raw = design.full_vector(design.initial_vector())
    raw = raw + np.random.default_rng(0).uniform(0.0, 0.3, raw.shape).astype(raw.dtype)
    moved = MjxArmTask.build("motor", scenes=1, base=raw, grasp_holds=True)
    full = moved.full_vector(moved.initial_vector())  # made feasible, as every stage leaves it
    np.save(tmp_path / "best.npy", full)
    _, task, x = _task_and_vector(CONFIG, str(tmp_path))
    assert task.stage == "mjx"
    np.testing.assert_allclose(task.full_vector(x), full, rtol=0, atol=1e-6)


def test_a_wrong_length_init_vector_is_a_config_error_naming_the_key(tmp_path):
    from wormjax.experiments.config import ConfigError
    from wormjax.experiments.runner import build_task
    from wormjax.experiments.schedule import stage_configs

    np.save(tmp_path / "best.npy", np.zeros(5))
    sets = ["task.init=params", f"task.init_params={tmp_path}"]
    config = stage_configs(CONFIG, sets)[0][1]
    with pytest.raises(ConfigError, match=r"task.init_params .*need \("):
        build_task(config)


def test_a_stage_cost_traces_again_without_leaking():
    """The forced controller the motor stage builds on first use is cached on the task: a second
    trace (the gradient after the cost) must not meet the first trace's values."""
    task = MjxArmTask.build("motor", scenes=1, seed=3)
    x = task.initial_vector()
    with jax.checking_leaks():
        cost = jax.jit(task.cost)(x)
        grad = jax.jit(jax.grad(task.cost))(x)
    assert np.isfinite(float(cost)) and np.all(np.isfinite(np.asarray(grad)))


def test_the_robust_cost_averages_the_weights_and_fixed_perturbations_of_them():
    """``weight_noise_std`` / ``noise_draws``: the first copy is the vector itself, the others
    fixed perturbations of its weights (the same on every call, drawn from the seed); the cost is
    their mean. A supervised stage with noise is refused, naming the stage."""
    import jax.numpy as jnp

    plain = MjxArmTask.build("kinematic", scenes=1, seed=3)
    noisy = MjxArmTask.build("kinematic", scenes=1, seed=3, weight_noise_std=0.05, noise_draws=3)
    assert noisy.weight_noise.shape == (3, plain.dim)
    np.testing.assert_array_equal(np.asarray(noisy.weight_noise[0]), 0.0)
    again = MjxArmTask.build("kinematic", scenes=1, seed=3, weight_noise_std=0.05, noise_draws=3)
    np.testing.assert_array_equal(np.asarray(noisy.weight_noise), np.asarray(again.weight_noise))
    x = plain.initial_vector()
    cost = jax.jit(plain.cost)  # one compile for the three copies
    copies = [float(cost(x + n)) for n in noisy.weight_noise]
    assert float(jax.jit(noisy.cost)(x)) == pytest.approx(np.mean(copies), rel=1e-5)
    assert float(jnp.std(noisy.weight_noise[1:])) == pytest.approx(0.05, rel=0.1)
    with pytest.raises(ValueError, match="not 'motor'"):
        MjxArmTask.build("motor", scenes=1, weight_noise_std=0.05, noise_draws=3)


def test_weight_noise_config_errors_name_the_key():
    from wormjax.tasks.arm.config import ArmTaskConfig

    keys = [k for k, _ in ArmTaskConfig(stage="motor", weight_noise_std=0.1).problems()]
    assert "weight_noise_std" in keys
    keys = [
        k
        for k, _ in ArmTaskConfig(
            stage="kinematic", weight_noise_std=-1.0, noise_draws=0
        ).problems()
    ]
    assert {"weight_noise_std", "noise_draws"} <= set(keys)
