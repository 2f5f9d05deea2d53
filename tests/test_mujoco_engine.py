"""MuJoCo's C engine as a closed-loop simulator (wormjax.envs.mujoco_engine), proved on the
cart-pole: it follows MJX's trajectory, is deterministic, rejects bad arguments clearly, and is
reachable as ``--simulator mujoco``."""

from __future__ import annotations

from pathlib import Path

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from wormjax.cli import main
from wormjax.controllers.base import circuit_policy
from wormjax.envs.mujoco_engine import (
    HostSimulator,
    Physics,
    full_state,
    host_episodes,
    host_rollout,
    physics_from_state,
    state_slices,
)
from wormjax.rollout import Policy
from wormjax.tasks.base import EvalOptions, load_params_vector
from wormjax.tasks.cartpole import env as cp
from wormjax.tasks.cartpole.task import CartpoleTask, closed_loop, host_closed_loop

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "experiments" / "cartpole.toml"
RESULT = ROOT / "experiments" / "results" / "cartpole"
ANGLES = np.array([0.19, -0.12, 0.03], np.float32)
TICKS = 200
TOLERANCE = 1e-4
"""Largest |angle| (rad) and |x| (m) difference allowed between the C engine (float64) and MJX
(float32 on the CPU) over 200 ticks; measured: about 1.5e-6."""


@pytest.fixture(scope="module")
def task() -> CartpoleTask:
    return CartpoleTask.build(scenes=2, seed=0, ticks=30)


@pytest.fixture(scope="module")
def params(task):
    x = load_params_vector(RESULT)
    return task._params(task._vector(x))


def test_c_engine_follows_mjx(task, params):
    host = host_closed_loop(task.env, task.controller, params, ANGLES, TICKS, record=True)
    mjx_run = jax.jit(
        jax.vmap(
            lambda a: closed_loop(
                task.env, task.controller, params, cp.reset_angle(task.env, a), TICKS, record=True
            )
        )
    )(jnp.asarray(ANGLES))
    host_obs, mjx_obs = host.record["obs"], np.asarray(mjx_run.record["obs"])
    assert host_obs.shape == mjx_obs.shape == (len(ANGLES), TICKS, cp.OBS_SIZE)
    diff = np.abs(host_obs - mjx_obs)
    assert diff[..., cp.obs_index("angle_rad")].max() < TOLERANCE
    assert diff[..., cp.obs_index("x_m")].max() < TOLERANCE
    np.testing.assert_array_equal(host.state.ticks_balanced, mjx_run.state.ticks_balanced)
    np.testing.assert_allclose(host.score, mjx_run.score, atol=1e-5)
    assert host.record["v_mv"].shape == (len(ANGLES), TICKS, task.controller.structure.n_neurons)
    at = state_slices(cp.load_model())
    np.testing.assert_allclose(host.physics_state[:, at["time"]], TICKS * cp.CTRL_DT_S)


def test_a_failed_scene_is_frozen_as_in_mjx(task):
    """A constant push topples every pole; as MJX's step, the physics stops at the failing tick
    and ``ticks_balanced`` counts the ticks before it."""
    push = Policy(init=lambda: jnp.zeros(()), step=lambda c, obs: (c, jnp.full((1,), 2.0)))
    sim = cp.host_simulator(task.env)
    start = full_state(sim.model, *cp.start_physics(task.env, ANGLES))
    record = lambda s, c, obs, a: {"obs": s.obs, "failed": s.failed}  # noqa: E731
    host = host_rollout(sim, push, start, 150, record=record)
    failed = host.record["failed"]
    assert failed[:, -1].all()  # every pole fell
    for k in range(len(ANGLES)):
        first = int(np.argmax(failed[k]))
        obs = host.record["obs"][k]
        angle = np.abs(obs[:, cp.obs_index("angle_rad")])
        assert int(host.state.ticks_balanced[k]) == first and np.all(failed[k, first:])
        assert angle[first] >= cp.ANGLE_LIMIT_RAD > angle[first - 1]
        assert np.all(obs[first:] == obs[first])  # frozen once failed
    frozen = physics_from_state(sim.model, host.physics_state)
    np.testing.assert_allclose(frozen.qpos[:, 1], host.state.obs[:, 2], rtol=1e-6)


def test_engine_is_deterministic(task, params):
    a, b = (
        host_closed_loop(task.env, task.controller, params, ANGLES, 50, record=True)
        for _ in range(2)
    )
    np.testing.assert_array_equal(a.physics_state, b.physics_state)
    np.testing.assert_array_equal(a.record["obs"], b.record["obs"])
    c = host_closed_loop(task.env, task.controller, params, ANGLES, 50, record=True, nthread=2)
    np.testing.assert_array_equal(a.record["obs"], c.record["obs"])  # threads change nothing


def test_full_state_and_physics():
    model = cp.load_model()
    qpos = np.array([[0.5, 0.1], [-0.2, 0.0]])
    state = full_state(model, qpos, -qpos)
    assert state.shape == (2, mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS.value))
    physics = physics_from_state(model, state)
    assert isinstance(physics, Physics) and physics.time.shape == (2,)
    np.testing.assert_allclose(physics.qpos, qpos, rtol=1e-6)
    np.testing.assert_allclose(physics.qvel, -qpos, rtol=1e-6)


def test_bad_arguments_raise_clear_errors(task):
    sim = cp.host_simulator(task.env)
    model = sim.model
    with pytest.raises(ValueError, match="nstep must be >= 1"):
        HostSimulator(model, 0, sim.init, sim.control, sim.update)
    with pytest.raises(ValueError, match="nstep must be an int"):
        HostSimulator(model, 1.5, sim.init, sim.control, sim.update)
    with pytest.raises(TypeError, match="mujoco.MjModel"):
        HostSimulator(task.env.model, 2, sim.init, sim.control, sim.update)
    with pytest.raises(ValueError, match="disagree on the number of scenes: 2 and 3"):
        full_state(model, np.zeros((2, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"qpos must have shape \(scenes, nq=2\)"):
        full_state(model, np.zeros((2, 3)))
    policy = circuit_policy(task.controller, task.controller.params)
    start = full_state(model, np.zeros((2, 2)))
    with pytest.raises(ValueError, match="ticks must be an int >= 1"):
        host_rollout(sim, policy, start, 0)
    with pytest.raises(ValueError, match="nthread must be"):
        host_rollout(sim, policy, start, 1, nthread=-1)
    with pytest.raises(ValueError, match=r"start must have shape \(scenes >= 1, nstate="):
        host_rollout(sim, policy, start[:, :3], 1)
    v0 = jnp.zeros((3, task.controller.structure.n_neurons))
    with pytest.raises(ValueError, match="batched over the 2 scenes"):
        host_rollout(sim, policy, start, 1, policy_state=v0)
    no_metrics = HostSimulator(model, 1, sim.init, sim.control, sim.update)
    with pytest.raises(ValueError, match="needs a HostSimulator with metrics"):
        host_episodes(no_metrics, policy, np.zeros((2, 2)), 1)


def test_evaluate_and_render_on_the_c_engine(task, tmp_path):
    x = load_params_vector(RESULT)
    out = task.evaluate(x, 3, 5, EvalOptions(simulator="mujoco"))
    assert out["simulator"] == "mujoco" and out["success_rate"] == 1.0
    assert out["mean_ticks_balanced"] == cp.SUCCESS_TICKS and out["scenes"] == 3
    assert out["max_abs_x_m_success"] < cp.X_LIMIT_M / 2
    paths = task.render(x, 5, tmp_path, EvalOptions(simulator="mujoco"))
    assert [p.name for p in paths] == ["episode.png", "commands.png"]
    assert all(p.stat().st_size > 0 for p in paths)


def test_cli_rejects_an_unknown_simulator(capsys):
    argv = ["evaluate", str(CONFIG), "--params", str(RESULT), "--scenes", "1"]
    assert main([*argv, "--simulator", "bogus"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bogus" in err[0] and "mjx, mujoco" in err[0]
