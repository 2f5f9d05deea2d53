"""The arm task of issue 19 (wormjax.tasks.arm.task): stages, vectors, the schedule, evaluation,
the Brax interface."""

from __future__ import annotations

import json
from pathlib import Path

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from wormjax.circuit.compiled import count_trainable
from wormjax.tasks.arm import env as E
from wormjax.tasks.arm import kinematics
from wormjax.tasks.arm.stages import SIGMA_RANGE_PER_MV
from wormjax.tasks.arm.task import (
    MjxArmTask,
    command_order_ok,
    evaluate_arm,
    weight_mask,
)

CONFIG = Path(__file__).resolve().parents[1] / "experiments" / "mjx_arm.toml"


@pytest.fixture(scope="module")
def motor_task():
    return MjxArmTask.build("motor", scenes=2, seed=0)


def test_model_loads_in_mujoco_and_mjx():
    from mujoco import mjx

    m = E.load_model()
    assert m.nu == 8 and m.njnt == 10  # 7 joints, 2 fingers, the cube's free joint
    mjx.put_model(m)


def test_ik_puts_the_grip_point_there_pointing_down():
    m = E.load_model()
    d = mujoco.MjData(m)
    for target in ([0.3, 0.1, 0.015], [0.22, -0.2, 0.1], [0.2, 0.0, 0.2]):
        d.qpos[:7] = np.asarray(kinematics.grip_ik(jnp.asarray(target, jnp.float32)))
        mujoco.mj_kinematics(m, d)
        np.testing.assert_allclose(d.site("grip").xpos, target, atol=1e-4)
        z_axis = d.site("grip").xmat.reshape(3, 3)[:, 2]
        np.testing.assert_allclose(z_axis, [0, 0, -1], atol=1e-4)
        assert np.all((d.qpos[:7] >= m.jnt_range[:7, 0]) & (d.qpos[:7] <= m.jnt_range[:7, 1]))


def test_stage_vectors_chain(motor_task):
    """A stage's entries go into the whole vector and come back; the next stage keeps them."""
    total = count_trainable(motor_task.controller.mask)
    x = motor_task.initial_vector() + 0.1
    full = motor_task.full_vector(x)
    assert full.shape == (total,)
    np.testing.assert_allclose(motor_task.stage_vector(full), x, rtol=1e-6)
    other = MjxArmTask.build("triggers", scenes=1, base=full)
    np.testing.assert_allclose(other.full_vector(other.initial_vector()), full, rtol=1e-6)


def test_fine_tuning_trains_every_synaptic_weight_and_nothing_else():
    task = MjxArmTask.build("kinematic", scenes=1)
    c = task.controller.circuit
    mask = weight_mask(task.controller)
    assert int(np.sum(mask.w)) + int(np.sum(mask.gap_w)) == len(c.synapses) == task.dim
    assert not np.any(mask.mu_mv) and not np.any(mask.sigma_per_mv)


def test_vectors_are_made_feasible(motor_task):
    """A search may step outside (negative conductances, slopes out of range): the circuit the task
    runs stays a valid one."""
    x = motor_task.initial_vector()
    params = motor_task.params_of(-10.0 * jnp.abs(x) - 1.0)
    assert float(jnp.min(params.w)) >= 0.0 and float(jnp.min(params.gap_w)) >= 0.0
    assert float(jnp.min(params.sigma_per_mv)) >= np.float32(SIGMA_RANGE_PER_MV[0])


def test_a_bad_base_vector_and_stage_are_named():
    with pytest.raises(ValueError, match=r"need \("):
        MjxArmTask.build("motor", scenes=1, base=np.zeros(5))
    with pytest.raises(ValueError, match="stage must be one of motor, triggers"):
        MjxArmTask.build("grip", scenes=1)


@pytest.mark.slow  # 40 s on 2 cores
def test_a_short_fine_tuning_lowers_its_cost():
    from wormjax.optim import memetic

    task = MjxArmTask.build("kinematic", scenes=2)
    config = memetic.MemeticConfig(pop_size=16, local_steps=2, max_changed=10, step_size=0.3)
    state = memetic.init(jax.random.key(0), task.initial_vector(), config)
    start = float(task.cost(task.initial_vector()))
    round_fn = jax.jit(lambda s: memetic.run_round(s, task.population_cost, config))
    for _ in range(3):
        state = round_fn(state)
    assert float(state.best_cost) < start


def test_command_order_check(motor_task):
    controller = motor_task.controller
    names = controller.structure.names
    v = np.full((50, len(names)), -70.0)
    for k, p in enumerate(("reach_a", "grasp", "lift", "carry", "release")):
        v[5 + 8 * k :, names.index(p)] = -20.0
    assert command_order_ok(controller, v)
    v[:, names.index("lift")] = -70.0
    assert not command_order_ok(controller, v)


def test_evaluate_reports_the_interface_fields_and_per_scene_lines(motor_task, tmp_path):
    per = tmp_path / "scenes.jsonl"
    r = evaluate_arm(motor_task, motor_task.initial_vector(), 2, 5, "surrogate", per_scene=per)
    assert {"success_rate", "command_order_ok_rate", "mean_place_error_m"} <= set(r)
    assert r["split"] == "test" and r["workspace_m"] == pytest.approx(0.1)
    lines = [json.loads(x) for x in per.read_text().splitlines()]
    assert len(lines) == 2 and {"place_a", "place_b", "success"} <= set(lines[0])


@pytest.mark.slow  # 15 s: draws 64-scene batches
def test_test_scenes_are_not_the_training_scenes(motor_task):
    test = motor_task.test_scenes(2, seed=0)
    assert not np.allclose(np.asarray(test.place_a), np.asarray(motor_task.scenes.place_a))
    wide = motor_task.test_scenes(64, seed=0, workspace_m=0.3)
    narrow = motor_task.test_scenes(64, seed=0)
    assert np.ptp(np.asarray(wide.place_a)[:, 0]) > np.ptp(np.asarray(narrow.place_a)[:, 0])


def test_the_config_names_a_bad_action_mode_and_workspace():
    from wormjax.experiments.config import ConfigError, config_from_dict

    with pytest.raises(ConfigError, match="action_mode.*command the joints"):
        config_from_dict({"task": {"kind": "mjx_arm", "action_mode": "grip"}})
    with pytest.raises(ConfigError, match="workspace_m"):
        config_from_dict({"task": {"kind": "mjx_arm", "workspace_m": 0.5}})


@pytest.mark.slow  # 3 minutes on 2 cores: XLA's CPU code for vmapped MJX arm kinematics (episodes.py)
def test_brax_arm_env_runs_under_brax_wrappers():
    """BraxArmEnv under Brax's EpisodeWrapper and VmapWrapper (a short episode): the return is
    minus the environment's cost, the episode ends at its length, the metrics carry the task's."""
    from brax.envs.wrappers.training import EpisodeWrapper, VmapWrapper

    from wormjax.tasks.arm.brax_env import BraxArmEnv

    ticks = 20
    env = VmapWrapper(EpisodeWrapper(BraxArmEnv(), episode_length=ticks, action_repeat=1))

    @jax.jit
    def episode(keys):
        def tick(carry, _):
            s, ret = carry
            s = env.step(s, jnp.full((1, E.ACTION_SIZE), 0.3))
            return (s, ret + s.reward), None

        s = env.reset(keys)
        return jax.lax.scan(tick, (s, jnp.zeros(1)), None, length=ticks)[0]

    final, ret = episode(jax.random.split(jax.random.key(0), 1))
    cost = np.asarray(final.pipeline_state.cost)
    assert final.obs.shape == (1, E.OBS_SIZE) and (cost > 0).all()
    np.testing.assert_allclose(-np.asarray(ret), cost, rtol=1e-4)
    assert np.asarray(final.done).all()
    assert {"place_error_m", "success"} <= set(final.metrics)


def test_controller_names_a_neuron_without_encoding():
    from wormjax.circuit.circuit import Role
    from wormjax.tasks.arm.controller import arm_circuit, make_arm_controller

    bad = arm_circuit().add_neuron("thermometer", Role.SENSORY)
    with pytest.raises(ValueError, match="no encoding for input neuron 'thermometer'"):
        make_arm_controller(bad)


def test_balanced_error_does_not_reward_staying_off():
    from wormjax.tasks.arm.stages import balanced_error

    label = jnp.zeros((100, 2)).at[:10, 0].set(1.0)
    assert float(balanced_error(label, label)) == 0.0
    off = float(balanced_error(jnp.zeros((100, 2)), label))
    on = float(balanced_error(jnp.ones((100, 2)), label))
    assert off == pytest.approx(0.25) and on == pytest.approx(0.75)


def test_margin_error_is_zero_only_past_the_command_threshold_with_a_margin():
    """A trigger just under its command's -40 mV threshold while it must fire costs, as does one
    just over it while it must stay off; -30 / -50 mV and beyond cost nothing."""
    from wormjax.tasks.arm.stages import TRIGGER_OFF_MV, TRIGGER_ON_MV, margin_error

    label = jnp.zeros((100, 1)).at[:50, 0].set(1.0)
    right = jnp.where(label > 0.5, TRIGGER_ON_MV, TRIGGER_OFF_MV)
    assert float(margin_error(right, label)) == 0.0
    assert float(margin_error(right + jnp.where(label > 0.5, 5.0, -5.0), label)) == 0.0
    near_on = jnp.where(label > 0.5, -40.5, -70.0)  # what the level error let through
    assert float(margin_error(near_on, label)) == pytest.approx(0.5 * 1.05**2)
    near_off = jnp.where(label > 0.5, -20.0, -39.5)
    assert float(margin_error(near_off, label)) == pytest.approx(0.5 * 1.05**2)


@pytest.fixture(scope="module")
def shipped_vector():
    return np.load(Path(__file__).parents[1] / "experiments/results/mjx_arm/stages/5-edge/best.npy")


def test_grasp_holds_carries_a_plain_vector_over_and_holds_the_arm(shipped_vector):
    """The design with ``grasp`` holding the joints takes a vector trained without it (every
    shared entry kept, the added synapses at the operators' defaults), and while ``grasp`` alone
    runs the shoulder and pitch joints are commanded exactly 0 rad/s, where the plain design's
    motor pairs leak a velocity (docs/mjx_arm.md)."""
    from wormjax.dynamics.maps import decode_motors

    plain = MjxArmTask.build("kinematic", scenes=1, base=shipped_vector)
    holds = MjxArmTask.build("kinematic", scenes=1, base=shipped_vector, grasp_holds=True)
    full = holds.full_vector(holds.initial_vector())
    assert full.shape == (shipped_vector.size + 3 * 14,)
    np.testing.assert_array_equal(holds.carry_over(shipped_vector), full)
    np.testing.assert_array_equal(holds.carry_over(full), full)
    with pytest.raises(ValueError, match=r"need \("):
        plain.carry_over(full)
    n = len(plain.controller.circuit.synapses)
    added = holds.controller.circuit.synapses[n:]
    assert {s.w for s in added} == {1.0} and {s.mu_mv for s in added} == {-40.0}

    def grasp_only_speeds(task):
        scenes = task.test_scenes(3, 558)
        _, rec = task.episodes(task.initial_vector(), scenes, "surrogate", record=True)
        v = rec["v_mv"].reshape(-1, rec["v_mv"].shape[-1])
        names = task.controller.structure.names
        on = lambda p: v[:, names.index(p)] > -40.0  # noqa: E731
        only = on("grasp") & ~on("reach_a") & ~on("lift")
        assert only.sum() > 50
        act = np.asarray(decode_motors(task.controller.motor_map, jnp.asarray(v.T))).T
        joints = [E.JOINTS.index(j) for j in ("shoulder_roll", "shoulder_pitch", "elbow_pitch")]
        return np.abs(act[only][:, joints])

    assert grasp_only_speeds(holds).max() == 0.0
    assert grasp_only_speeds(plain).max() > 1e-3


def test_the_hold_stage_trains_the_hold_weights_alone(shipped_vector):
    t = MjxArmTask.build("hold", scenes=1, base=shipped_vector, grasp_holds=True)
    assert t.dim == 14
    np.testing.assert_array_equal(np.asarray(t.initial_vector()), np.ones(14))
    full = t.full_vector(np.full(14, 2.5))
    carried = t.carry_over(shipped_vector)
    changed = np.flatnonzero(full != carried)
    assert changed.size == 14 and np.all(full[changed] == 2.5)
    with pytest.raises(ValueError, match="needs grasp_holds"):
        MjxArmTask.build("hold", scenes=1)


def test_the_place_weight_default_is_the_tasks_constant():
    from wormjax.tasks.arm.config import ArmTaskConfig
    from wormjax.tasks.arm.task import PLACE_WEIGHT

    assert ArmTaskConfig().place_weight == PLACE_WEIGHT
    assert MjxArmTask.build("kinematic", scenes=1).place_weight == PLACE_WEIGHT
    problems = dict(ArmTaskConfig(place_weight=0.0).problems())
    assert "must be > 0" in problems["place_weight"]
