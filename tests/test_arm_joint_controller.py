"""The joint-space arm controller of issue 19 (wormjax.tasks.arm.controller), its kinematic
surrogate, the forward kinematics and the motor stage's training."""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from wormjax.circuit.circuit import Role, SynapseType
from wormjax.controllers.base import controller_init, controller_step
from wormjax.tasks.arm import env as E
from wormjax.tasks.arm.controller import (
    MOTORS,
    PRIMITIVES,
    SENSOR_SIGMA_PER_MV,
    SENSORS,
    TRIGGERS,
    arm_circuit,
    make_arm_controller,
)
from wormjax.tasks.arm.kinematics import grip_fk, grip_ik
from wormjax.tasks.arm.scenes import TEST_RANGES, TRAIN_RANGES, draw_scenes, scene_key
from wormjax.tasks.arm.scripted import scripted_policy
from wormjax.tasks.arm.surrogate import (
    surrogate_episode,
    surrogate_metrics,
    surrogate_reset,
    surrogate_step,
)


@functools.lru_cache(maxsize=1)
def _env():
    return E.make_env(ranges=TEST_RANGES)


def test_grip_fk_is_the_models_kinematics():
    m = E.load_model()
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    fk = jax.jit(grip_fk)
    for _ in range(20):
        q = rng.uniform(-1.5, 1.5, 7)
        d.qpos[:7] = q
        mujoco.mj_kinematics(m, d)
        np.testing.assert_allclose(np.asarray(fk(jnp.asarray(q))), d.site("grip").xpos, atol=1e-5)
    p = jnp.array([0.3, 0.12, 0.05])
    np.testing.assert_allclose(np.asarray(fk(grip_ik(p))), np.asarray(p), atol=1e-5)


def test_circuit_follows_the_design():
    c = arm_circuit()
    names = [n.name for n in c.neurons]
    roles = {r: [names[i] for i in c.neurons_with_role(r)] for r in Role}
    assert tuple(roles[Role.SENSORY]) == SENSORS and len(SENSORS) == 15
    assert tuple(roles[Role.MOTOR]) == MOTORS and len(MOTORS) == 16
    assert tuple(roles[Role.COMMAND]) == PRIMITIVES
    # every synapse is trainable (w, mu and sigma; gap junctions w) and says why it exists
    for s in c.synapses:
        assert s.rule in (1, 2, 3, 4, 5) and s.origin
        want = {"w"} if s.kind == SynapseType.GAP_JUNCTION else {"w", "mu", "sigma"}
        assert s.trainable == frozenset(want)
    # attention sparsity: each joint-angle sensor couples to exactly two upper interneurons
    gap = SynapseType.GAP_JUNCTION
    for j in E.JOINTS:
        i = c.index(f"q_{j}")
        targets = {names[s.post] for s in c.synapses if s.kind == gap and s.pre == i}
        assert len(targets) == 2 and targets <= set(TRIGGERS[1:])
    # the servo's sign is left to training: the sensor a joint's target depends on reaches its
    # servo neurons both ways (the bearing the roll, the range the pitch joints), at the wider
    # slope; the other one does not reach them
    exc, inh = SynapseType.EXCITATORY, SynapseType.INHIBITORY
    for n, sensor, other in (
        ("a_shoulder_roll+", "object_bearing", "object_range"),
        ("b_wrist_pitch-", "b_range", "b_bearing"),
    ):
        for kind in (exc, inh):
            k = c.find_synapse(sensor, n, kind)
            assert k is not None and c.synapses[k].sigma_per_mv == SENSOR_SIGMA_PER_MV
            assert c.find_synapse(other, n, kind) is None
    # another coupling seed draws other pairs
    other = arm_circuit(coupling_seed=1)
    assert [s.post for s in other.synapses if s.kind == gap] != [
        s.post for s in c.synapses if s.kind == gap
    ]


def test_controller_reads_the_observations_by_name():
    ctl = make_arm_controller()
    obs = jnp.zeros((E.OBS_SIZE,), jnp.float32).at[E.obs_index("object_range")].set(0.3)
    v, action = controller_step(ctl, ctl.params, controller_init(ctl, ctl.params), obs)
    assert action.shape == (E.ACTION_SIZE,)
    assert np.all(np.isfinite(np.asarray(v)))
    # each sensory neuron reads its observation by name, -70 mV at its range's low end and -20 mV
    # at its high end (object_range's range is 0.1-0.45 m: 0.3 m is -41.43 mV)
    assert ctl.input_obs == tuple(E.OBS_NAMES.index(n) for n in SENSORS)
    k = SENSORS.index("object_range")
    assert ctl.input_gain[k] * 0.3 + ctl.input_offset[k] == pytest.approx(-70 + 50 * 0.2 / 0.35)


def test_the_scripted_manoeuvre_places_the_cube_in_the_surrogate():
    env = _env()
    scenes = draw_scenes(scene_key(4, "test"), 16, TEST_RANGES)

    def one(scene):
        return surrogate_metrics(env, surrogate_episode(env, scripted_policy(), scene).state)

    m = jax.jit(jax.vmap(one))(scenes)
    assert np.asarray(m["success"]).all()
    assert np.asarray(m["place_error_m"]).max() < 0.01


@pytest.mark.slow
def test_the_motor_stage_lowers_its_loss():
    from wormjax.tasks.arm.stages import forced_controller, motor_loss, train_motor_stage

    env = E.make_env(ranges=TRAIN_RANGES)
    ctl = make_arm_controller()
    test = draw_scenes(scene_key(1, "train"), 4, TRAIN_RANGES)
    forced = forced_controller(ctl, env.config)
    ev = jax.jit(lambda p: jnp.mean(jax.vmap(lambda s: motor_loss(forced, env, p, s))(test)))
    before = float(ev(ctl.params))
    params, history = train_motor_stage(
        ctl, env, lambda k, n: draw_scenes(k, n, TRAIN_RANGES), steps=6, batch=4, lr=0.02
    )
    assert len(history) == 6 and np.isfinite(history).all()
    assert float(ev(params)) < 0.8 * before
    assert float(jnp.min(params.w)) >= 0.0
    # only the motor network changed
    names = ctl.structure.names
    changed = np.flatnonzero(np.asarray(params.w) != np.asarray(ctl.params.w))
    into = {names[int(ctl.structure.syn_post[i])] for i in changed}
    assert not into & set(TRIGGERS + PRIMITIVES)


def test_trigger_labels_follow_the_surrogate_state():
    from wormjax.tasks.arm.stages import trigger_labels

    env = _env()
    scene = jax.tree.map(lambda a: a[0], draw_scenes(scene_key(4, "test"), 1, TEST_RANGES))
    s = surrogate_reset(env, scene)
    np.testing.assert_array_equal(np.asarray(trigger_labels(s)), [1, 0, 0, 0, 0])
    at_a = dataclasses.replace(s, grip=scene.place_a, held=jnp.array(True))
    np.testing.assert_array_equal(np.asarray(trigger_labels(at_a)), [1, 1, 1, 0, 0])
    up = scene.place_a + jnp.array([0.0, 0.0, 0.08])
    lifted = dataclasses.replace(at_a, grip=up, obj=up)
    np.testing.assert_array_equal(np.asarray(trigger_labels(lifted)), [1, 0, 1, 1, 0])
    at_b = dataclasses.replace(s, grip=scene.place_b)
    np.testing.assert_array_equal(np.asarray(trigger_labels(at_b)), [1, 0, 0, 0, 1])


@pytest.mark.slow
def test_the_trigger_stage_lowers_its_loss_and_trains_only_the_triggers():
    from wormjax.tasks.arm.stages import train_trigger_stage, trigger_loss

    env = E.make_env(ranges=TRAIN_RANGES)
    ctl = make_arm_controller()
    test = draw_scenes(scene_key(1, "train"), 4, TRAIN_RANGES)
    ev = jax.jit(lambda p: jnp.mean(jax.vmap(lambda s: trigger_loss(ctl, env, p, s))(test)))
    before = float(ev(ctl.params))
    params, history = train_trigger_stage(
        ctl,
        env,
        lambda k, n: draw_scenes(k, n, TRAIN_RANGES),
        params=ctl.params,
        steps=8,
        batch=4,
        lr=0.05,
    )
    assert float(ev(params)) < 0.8 * before
    names = ctl.structure.names
    changed = np.flatnonzero(np.asarray(params.w) != np.asarray(ctl.params.w))
    assert changed.size and {names[int(ctl.structure.syn_post[i])] for i in changed} <= set(
        TRIGGERS
    )


def test_the_surrogate_grasps_only_when_closing_on_the_cube():
    """Closing with the grip at the cube's centre holds it; closing 2 cm beside it (or 12 mm across
    the fingers' axis) does not, and fingers already closed do not pick it up when they come to
    it."""
    from wormjax.tasks.arm.kinematics import OPEN_M

    env = _env()
    scene = jax.tree.map(lambda a: a[0], draw_scenes(scene_key(4, "test"), 1, TEST_RANGES))
    s = surrogate_reset(env, scene)
    close = jnp.zeros(E.ACTION_SIZE).at[7].set(-1.0)  # the finger's full closing speed

    def close_at(grip_offset_m, opening_m):
        q = grip_ik(scene.place_a + jnp.asarray(grip_offset_m, jnp.float32))
        target = jnp.concatenate([q, jnp.array([opening_m])])
        state = dataclasses.replace(s, target=target)
        for _ in range(40):
            state = surrogate_step(env, state, close)
        return bool(state.held)

    assert close_at([0.0, 0.0, 0.0], OPEN_M)
    assert not close_at([0.02, 0.0, 0.0], OPEN_M)
    assert not close_at([0.0, 0.0, 0.0], 0.0)
    # the measured region (GRASP_ALONG_M, GRASP_ACROSS_M): 12 mm off along the cube's folded x axis
    # grasps, 12 mm off across it does not
    yaw = float(E.fold_yaw(scene.yaw))
    along = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    across = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    assert close_at(0.012 * along, OPEN_M)
    assert not close_at(0.012 * across, OPEN_M)
    # vertically (GRASP_BELOW_M, GRASP_ABOVE_M): 6 mm below the centre grasps, 5 mm above does not
    assert close_at([0.0, 0.0, -0.006], OPEN_M)
    assert not close_at([0.0, 0.0, 0.005], OPEN_M)


def test_grasp_holds_adds_the_hold_synapses_last():
    from wormjax.tasks.arm.controller import HOLDS_STILL

    plain, holds = arm_circuit(), arm_circuit(grasp_holds=True)
    assert holds.synapses[: len(plain.synapses)] == plain.synapses
    added = holds.synapses[len(plain.synapses) :]
    names = [n.name for n in holds.neurons]
    joints = {f"{j}{s}" for j in E.JOINTS for s in "+-"}
    assert {(names[s.pre], names[s.post]) for s in added} == {
        (p, m) for p in HOLDS_STILL for m in joints
    }
    assert all(s.kind == SynapseType.INHIBITORY and s.rule == 5 and s.origin for s in added)
    assert all(s.trainable == frozenset({"w", "mu", "sigma"}) for s in added)
