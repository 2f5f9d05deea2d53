"""A compiled circuit controller as the policy of Brax's ES and ARS agents.

Brax's ES and ARS train stateless feed-forward policies (``apply(normalizer_params, params, obs) ->
action``). A circuit has state (its potentials, mV), so :class:`RecurrentPolicyWrapper` keeps that
state in the environment: the policy sees ``concat(obs, state)`` and returns ``concat(action, next
state)``, and the wrapper hands the next state back with the next observation. The state lives in
``pipeline_state``, so Brax's auto-reset restores it with the environment.

:func:`circuit_network` is a :class:`~wormjax.controllers.base.CircuitController` as such a policy
(a ``brax.training.networks.FeedForwardNetwork`` whose parameters are the trainable weight vector);
:func:`ars_circuit_factory` and :func:`es_circuit_factory` are the ``network_factory`` arguments of
``brax.training.agents.ars.train`` and ``brax.training.agents.es.train``. ES samples its actions
from a distribution: :class:`DeterministicActions` makes that the identity (the circuit's own
output, as ES's ``deterministic_eval`` would), so the circuit's state is not perturbed.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
from brax.envs.base import Env, State, Wrapper

from wormjax.circuit.compiled import count_trainable, unravel_trainable
from wormjax.controllers.base import CircuitController, controller_init, controller_step

__all__ = [
    "RecurrentPolicyWrapper",
    "DeterministicActions",
    "circuit_network",
    "wrap_for_circuit",
    "ars_circuit_factory",
    "es_circuit_factory",
]


class RecurrentPolicyWrapper(Wrapper):
    """Keeps a stateless policy's recurrent state in the environment (module docstring).

    Args:
        env: A Brax environment (unbatched: wrap before Brax's training wrappers).
        initial_state: The policy state at reset, shape (state_size,).
    """

    def __init__(self, env: Env, initial_state: jax.Array) -> None:
        super().__init__(env)
        self.initial_state = jnp.asarray(initial_state, jnp.float32)

    @property
    def state_size(self) -> int:
        return int(self.initial_state.shape[0])

    @property
    def observation_size(self) -> int:
        return self.env.observation_size + self.state_size

    @property
    def action_size(self) -> int:
        return self.env.action_size + self.state_size

    def reset(self, rng: jax.Array) -> State:
        state = self.env.reset(rng)
        pipeline = {"env": state.pipeline_state, "env_obs": state.obs,
                    "policy_state": self.initial_state}  # fmt: skip
        return state.replace(
            pipeline_state=pipeline, obs=jnp.concatenate([state.obs, self.initial_state])
        )

    def step(self, state: State, action: jax.Array) -> State:
        p = state.pipeline_state
        policy_state = action[self.env.action_size :]
        stepped = self.env.step(
            state.replace(pipeline_state=p["env"], obs=p["env_obs"]),
            action[: self.env.action_size],
        )
        pipeline = {"env": stepped.pipeline_state, "env_obs": stepped.obs,
                    "policy_state": policy_state}  # fmt: skip
        return stepped.replace(
            pipeline_state=pipeline, obs=jnp.concatenate([stepped.obs, policy_state])
        )


class DeterministicActions:
    """ES's action distribution made the identity: ``sample`` and ``mode`` return the logits.

    Duck-types the parts of ``brax.training.distribution.ParametricDistribution`` that ES uses."""

    def __init__(self, size: int) -> None:
        self.param_size = int(size)

    def sample(self, parameters: jax.Array, seed: Any = None) -> jax.Array:
        return parameters

    def mode(self, parameters: jax.Array) -> jax.Array:
        return parameters


def circuit_network(
    controller: CircuitController,
    obs_size: int,
    to_action: Callable[[jax.Array], jax.Array],
    init_vector: jax.Array | None = None,
    lower: float = 0.0,
    upper: float = 2.0,
):
    """``controller`` as a Brax ``FeedForwardNetwork`` on :class:`RecurrentPolicyWrapper`'s
    observations (``obs_size`` observations, then the potentials).

    ``params`` is the trainable weight vector (shape (dim,)), clipped to [``lower``, ``upper``] as
    the memetic search bounds it. ``init(key)``: ``init_vector``, or U(lower, upper) from ``key``.
    ``apply`` returns ``concat(to_action(controller's action), next potentials)`` for one
    observation or a batch of them (``to_action``: the controller's action -> Brax's, in [-1, 1]).
    """
    from brax.training.networks import FeedForwardNetwork

    template, mask = controller.params, controller.mask
    dim = count_trainable(mask)

    def init(key):
        if init_vector is not None:
            return jnp.asarray(init_vector, template.w.dtype)
        return jax.random.uniform(key, (dim,), template.w.dtype, lower, upper)

    def one(params, obs):
        p = unravel_trainable(jnp.clip(params, lower, upper), template, mask)
        v, action = controller_step(controller, p, obs[obs_size:], obs[:obs_size])
        return jnp.concatenate([to_action(action), v])

    def apply(processor_params, params, obs):
        del processor_params  # the encoding is the circuit's own (no observation normaliser)
        if obs.ndim == 1:
            return one(params, obs)
        flat = obs.reshape(-1, obs.shape[-1])
        return jax.vmap(lambda o: one(params, o))(flat).reshape(obs.shape[:-1] + (-1,))

    return FeedForwardNetwork(init=init, apply=apply)


def wrap_for_circuit(env: Env, controller: CircuitController) -> RecurrentPolicyWrapper:
    """``env`` wrapped for :func:`circuit_network`: the potentials start at the controller's
    reset state."""
    return RecurrentPolicyWrapper(env, controller_init(controller, controller.params))


def ars_circuit_factory(controller: CircuitController, obs_size: int, to_action, init_vector=None):
    """``network_factory`` for ``brax.training.agents.ars.train``: the circuit."""

    def factory(observation_size, action_size, preprocess_observations_fn=None):
        return circuit_network(controller, obs_size, to_action, init_vector)

    return factory


def es_circuit_factory(controller: CircuitController, obs_size: int, to_action, init_vector=None):
    """``network_factory`` for ``brax.training.agents.es.train``: the circuit, acting
    deterministically (:class:`DeterministicActions`)."""
    from brax.training.agents.es.networks import ESNetworks

    def factory(observation_size, action_size, preprocess_observations_fn=None):
        return ESNetworks(
            policy_network=circuit_network(controller, obs_size, to_action, init_vector),
            parametric_action_distribution=DeterministicActions(action_size),
        )

    return factory
