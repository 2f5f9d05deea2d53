"""A wormjax circuit as the policy of Brax's ES and ARS agents.

Brax's ES and ARS train stateless feed-forward policies (``apply(normalizer_params, params, obs) ->
action``). A circuit has state (its potentials, mV), so :class:`RecurrentPolicyWrapper` keeps that
state in the environment: the policy sees ``concat(obs, state)`` and returns ``concat(action, next
state)``, and the wrapper hands the next state back with the next observation. The state lives in
``pipeline_state``, so Brax's auto-reset restores it with the environment.

The wrapper can also run ``warmup_ticks`` policy ticks before the episode in which the environment
does not move and the policy sees ``warmup_obs``: the parking controller settles into its searching
state that way, exactly as :func:`wormjax.tasks.parking.controller.settle` does before an episode that
starts at the spot. Brax counts those ticks as environment steps.

:func:`parking_circuit_network` is the parking controller as such a policy (a
``brax.training.networks.FeedForwardNetwork`` whose parameters are the trainable weight vector);
:func:`ars_circuit_factory` and :func:`es_circuit_factory` are the ``network_factory`` arguments of
``brax.training.agents.ars.train`` and ``brax.training.agents.es.train``. ES samples its actions
from a distribution: :class:`DeterministicActions` makes that the identity (the circuit's own
output, as ES's ``deterministic_eval`` would), so the circuit's state is not perturbed.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
from brax.envs.base import Env, State, Wrapper

from wormjax.circuit.compiled import count_trainable, unravel_trainable
from wormjax.tasks.parking.brax_env import action_from_command
from wormjax.tasks.parking.controller import (
    SETTLE_TICKS,
    ParkingController,
    controller_init,
    controller_step,
    searching_obs,
)
from wormjax.tasks.parking.observations import OBS_SIZE

__all__ = [
    "RecurrentPolicyWrapper",
    "DeterministicActions",
    "parking_circuit_network",
    "wrap_for_parking_circuit",
    "ars_circuit_factory",
    "es_circuit_factory",
]


class RecurrentPolicyWrapper(Wrapper):
    """Keeps a stateless policy's recurrent state in the environment (module docstring).

    Args:
        env: A Brax environment (unbatched: wrap before Brax's training wrappers).
        initial_state: The policy state at reset, shape (state_size,).
        warmup_ticks: Policy ticks before the episode, the environment frozen.
        warmup_obs: What the policy sees during the warm-up, shape (env.observation_size,).
    """

    def __init__(
        self, env: Env, initial_state: jax.Array, warmup_ticks: int = 0, warmup_obs=None
    ) -> None:
        super().__init__(env)
        self.initial_state = jnp.asarray(initial_state, jnp.float32)
        self.warmup_ticks = int(warmup_ticks)
        if self.warmup_ticks and warmup_obs is None:
            raise ValueError("RecurrentPolicyWrapper: warmup_ticks > 0 needs warmup_obs")
        self.warmup_obs = (
            jnp.zeros((env.observation_size,), jnp.float32)
            if warmup_obs is None
            else jnp.asarray(warmup_obs, jnp.float32)
        )
        if self.warmup_obs.shape != (env.observation_size,):
            raise ValueError(
                f"warmup_obs has shape {self.warmup_obs.shape}, expected ({env.observation_size},)"
            )

    @property
    def state_size(self) -> int:
        return int(self.initial_state.shape[0])

    @property
    def observation_size(self) -> int:
        return self.env.observation_size + self.state_size

    @property
    def action_size(self) -> int:
        return self.env.action_size + self.state_size

    def _shown(self, warmup, env_obs, policy_state):
        seen = jnp.where(warmup > 0, self.warmup_obs, env_obs)
        return jnp.concatenate([seen, policy_state])

    def reset(self, rng: jax.Array) -> State:
        state = self.env.reset(rng)
        warmup = jnp.asarray(self.warmup_ticks, jnp.int32)
        pipeline = {
            "env": state.pipeline_state,
            "env_obs": state.obs,
            "policy_state": self.initial_state,
            "warmup": warmup,
        }
        obs = self._shown(warmup, state.obs, self.initial_state)
        return state.replace(pipeline_state=pipeline, obs=obs)

    def step(self, state: State, action: jax.Array) -> State:
        p = state.pipeline_state
        env_action = action[: self.env.action_size]
        policy_state = action[self.env.action_size :]
        warm = p["warmup"] > 0
        stepped = self.env.step(
            state.replace(pipeline_state=p["env"], obs=p["env_obs"]), env_action
        )
        keep = lambda old, new: jax.tree.map(lambda a, b: jnp.where(warm, a, b), old, new)  # noqa: E731
        env_state = keep(p["env"], stepped.pipeline_state)
        env_obs = keep(p["env_obs"], stepped.obs)
        warmup = jnp.maximum(p["warmup"] - 1, 0)
        pipeline = {
            "env": env_state,
            "env_obs": env_obs,
            "policy_state": policy_state,
            "warmup": warmup,
        }
        return stepped.replace(
            pipeline_state=pipeline,
            obs=self._shown(warmup, env_obs, policy_state),
            reward=jnp.where(warm, jnp.zeros_like(stepped.reward), stepped.reward),
            metrics=keep(state.metrics, stepped.metrics),
            done=jnp.where(warm, state.done, stepped.done),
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


def parking_circuit_network(
    controller: ParkingController,
    init_vector: jax.Array | None = None,
    lower: float = 0.0,
    upper: float = 2.0,
):
    """The parking controller as a Brax ``FeedForwardNetwork`` on :class:`RecurrentPolicyWrapper`'s
    observations (17 observations, then the potentials).

    ``params`` is the trainable weight vector (shape (dim,)), clipped to [``lower``, ``upper``] as
    the memetic search bounds it. ``init(key)``: ``init_vector``, or U(lower, upper) from ``key``.
    ``apply`` returns ``concat(action (2,) in [-1, 1], next potentials)`` for one observation or a
    batch of them.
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
        v, command = controller_step(controller, p, obs[OBS_SIZE:], obs[:OBS_SIZE])
        return jnp.concatenate([action_from_command(command), v])

    def apply(processor_params, params, obs):
        del processor_params  # the encoding is the circuit's own (no observation normaliser)
        if obs.ndim == 1:
            return one(params, obs)
        return jax.vmap(lambda o: one(params, o))(obs.reshape(-1, obs.shape[-1])).reshape(
            obs.shape[:-1] + (-1,)
        )

    return FeedForwardNetwork(init=init, apply=apply)


def wrap_for_parking_circuit(
    env: Env, controller: ParkingController, settle_ticks: int = SETTLE_TICKS
):
    """``env`` (a parking env starting at the flag) wrapped for :func:`parking_circuit_network`:
    the potentials at reset, then ``settle_ticks`` ticks of searching (as
    :func:`~wormjax.tasks.parking.controller.settle`)."""
    return RecurrentPolicyWrapper(
        env,
        controller_init(controller, controller.params),
        warmup_ticks=settle_ticks,
        warmup_obs=searching_obs(),
    )


def ars_circuit_factory(controller: ParkingController, init_vector=None):
    """``network_factory`` for ``brax.training.agents.ars.train``: the parking circuit."""

    def factory(observation_size, action_size, preprocess_observations_fn=None):
        return parking_circuit_network(controller, init_vector)

    return factory


def es_circuit_factory(controller: ParkingController, init_vector=None):
    """``network_factory`` for ``brax.training.agents.es.train``: the parking circuit, acting
    deterministically (:class:`DeterministicActions`)."""
    from brax.training.agents.es.networks import ESNetworks

    def factory(observation_size, action_size, preprocess_observations_fn=None):
        return ESNetworks(
            policy_network=parking_circuit_network(controller, init_vector),
            parametric_action_distribution=DeterministicActions(action_size),
        )

    return factory
