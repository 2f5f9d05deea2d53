"""The rover's street behind Brax's Env (wormjax.tasks.rover.brax_env) and the circuit as a Brax
policy (wormjax.controllers.brax_policy): the same episode as wormjax's own rollout, and Brax's ES
and ARS accepting the circuit (both MJX: marked slow)."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wormjax.controllers.brax_policy import (
    ars_circuit_factory,
    circuit_network,
    es_circuit_factory,
    wrap_for_circuit,
)
from wormjax.rollout import Simulator, rollout
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.brax_env import BraxRoverEnv, action_from_command
from wormjax.tasks.rover.street import TRAIN_RANGES, draw_scene
from wormjax.tasks.rover.task import RoverParkingTask, episode_cost

TICKS = 40


@pytest.fixture(scope="module")
def task():
    return RoverParkingTask.build(scenes=1)


@pytest.mark.slow
def test_the_circuit_through_brax_equals_the_wormjax_rollout(task):
    env = wrap_for_circuit(BraxRoverEnv(), task.controller)
    policy = circuit_network(task.controller, rv.OBS_SIZE, action_from_command)
    x = task.initial_vector()
    key = jax.random.key(5)
    assert env.observation_size == rv.OBS_SIZE + 44 and env.action_size == 2 + 44

    @jax.jit
    def both():
        def tick(s, _):
            s = env.step(s, policy.apply(None, x, s.obs))
            return s, s.reward

        start = env.reset(key)
        final, rewards = jax.lax.scan(tick, start, None, length=TICKS)
        sim = Simulator(reset=None, step=functools.partial(rv.step, task.env))
        scene = draw_scene(key, TRAIN_RANGES, rv.CTRL_DT_S)
        own = rollout(sim, task.policy(x), rv.reset(task.env, scene), TICKS).state
        return start.pipeline_state["env"], final.pipeline_state["env"], rewards, own

    start, final, rewards, own = both()
    np.testing.assert_allclose(np.asarray(final.pose), np.asarray(own.pose), atol=1e-5)
    moved = float(jnp.linalg.norm(final.pose[:2] - start.pose[:2]))
    assert moved > 0.05  # the search drove forward
    returned = float(episode_cost(start) - episode_cost(final))
    np.testing.assert_allclose(float(rewards.sum()), returned, rtol=1e-4, atol=1e-5)


@pytest.mark.slow
@pytest.mark.parametrize("agent", ["es", "ars"])
def test_brax_agents_train_the_circuit(task, agent):
    from brax.training.agents.ars import train as ars
    from brax.training.agents.es import train as es

    env = wrap_for_circuit(BraxRoverEnv(), task.controller)
    args = (task.controller, rv.OBS_SIZE, action_from_command)
    common = dict(num_timesteps=40, episode_length=10, num_eval_envs=2, num_evals=2, seed=0)
    if agent == "es":
        _, params, metrics = es.train(
            env, population_size=2, network_factory=es_circuit_factory(*args), **common
        )
    else:
        _, params, metrics = ars.train(
            env, number_of_directions=2, network_factory=ars_circuit_factory(*args), **common
        )
    assert params[1].shape == (task.dim,)
    assert np.isfinite(float(metrics["eval/episode_reward"]))
