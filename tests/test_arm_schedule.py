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
    assert [name for name, _ in stages] == ["0-motor", "1-triggers", "2-kinematic", "3-mjx"]
    assert all(c.task.action_mode == "joint" for _, c in stages)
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
    assert main(args + ["--simulator", "surrogate", "--json"]) == 0
    row = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert {"success_rate", "command_order_ok_rate"} <= set(row) and row["scenes"] == 2
    assert main(args + ["--simulator", "gazebo", "--json"]) == 2
    assert "mujoco, mjx, surrogate" in capsys.readouterr().err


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
