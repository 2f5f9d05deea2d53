"""The parking circuit as a Brax policy (wormjax.tasks.parking.brax_policy) on the kinematic surrogate env."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wormjax.tasks.parking.brax_env import BraxSurrogateParkingEnv
from wormjax.tasks.parking.brax_policy import parking_circuit_network, wrap_for_parking_circuit
from wormjax.tasks.parking.controller import make_controller
from wormjax.tasks.parking.reference import load_reference
from wormjax.tasks.parking.task import kinematic_rollout

TICKS = 300


@pytest.fixture(scope="module")
def controller():
    return make_controller()


def test_circuit_policy_through_the_wrapper_equals_the_surrogate_rollout(controller):
    """Settle ticks in the wrapper, then the circuit as a stateless policy: the same cost as
    kinematic_rollout (which settles, then runs the controller) for random weights."""
    x = jax.random.uniform(jax.random.key(3), (49,), maxval=2.0)
    env = wrap_for_parking_circuit(BraxSurrogateParkingEnv(), controller)
    policy = parking_circuit_network(controller)
    assert env.observation_size == 17 + 31 and env.action_size == 2 + 31

    @jax.jit
    def run():
        def tick(s, _):
            s = env.step(s, policy.apply(None, x, s.obs))
            return s, s.reward

        s, rewards = jax.lax.scan(tick, env.reset(jax.random.key(0)), None, length=100 + TICKS)
        return s, rewards

    final, rewards = run()
    from wormjax.circuit.compiled import unravel_trainable

    params = unravel_trainable(x, controller.params, controller.mask)
    reference = jnp.asarray(load_reference()[::10], jnp.float32)
    expected = kinematic_rollout(controller, params, reference, 10, TICKS)
    cost = final.pipeline_state["env"]["cost"]
    assert float(expected) > 0.0
    np.testing.assert_allclose(float(cost), float(expected), rtol=1e-5)
    np.testing.assert_allclose(float(-rewards.sum()), float(expected), rtol=1e-4)
    assert int(final.pipeline_state["env"]["tick"]) == TICKS  # the warm-up froze the env


def test_batched_apply_matches_single(controller):
    policy = parking_circuit_network(controller)
    x = policy.init(jax.random.key(1))
    obs = jnp.concatenate([jnp.zeros((4, 17)), jnp.full((4, 31), -60.0)], axis=1)
    batched = policy.apply(None, x, obs)
    assert batched.shape == (4, 33)
    np.testing.assert_allclose(batched[2], policy.apply(None, x, obs[2]), rtol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("agent", ["es", "ars"])
def test_brax_agents_train_the_circuit(controller, agent):
    """Brax's ES and ARS accept the circuit as the policy (tiny settings); their result is a weight
    vector of the circuit's size within its bounds."""
    from brax.training.agents.ars import train as ars
    from brax.training.agents.es import train as es

    from wormjax.tasks.parking.brax_policy import ars_circuit_factory, es_circuit_factory

    env = wrap_for_parking_circuit(BraxSurrogateParkingEnv(), controller, settle_ticks=5)
    common = dict(num_timesteps=200, episode_length=25, num_eval_envs=2, num_evals=2, seed=0)
    if agent == "es":
        _, params, metrics = es.train(
            env, population_size=2, network_factory=es_circuit_factory(controller), **common
        )
    else:
        _, params, metrics = ars.train(
            env, number_of_directions=2, network_factory=ars_circuit_factory(controller), **common
        )
    assert params[1].shape == (49,)
    assert np.isfinite(float(metrics["eval/episode_reward"]))
