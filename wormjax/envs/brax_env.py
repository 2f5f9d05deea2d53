"""One adapter from a functional wormjax environment to Brax's interface (``brax.envs.base.Env``).

The environment is a :class:`wormjax.rollout.Simulator` (``reset``, ``step``, ``observe``,
``metrics``, the one every rollout uses), with the sizes of its observations and actions, the map from
Brax's actions (in [-1, 1]) to the simulator's, and its running cost (default ``state.cost``).
``State.pipeline_state`` is the whole environment state, so Brax's auto-reset restores all of it.
The reward of a step is minus the increase of the cost in that step (an episode's return is minus
its cost); ``done`` stays 0: episodes end by Brax's ``EpisodeWrapper`` (``episode_length``). Metric
keys that Brax's wrappers add (e.g. the evaluator's ``reward``) are kept.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
from brax.envs.base import Env, State

from wormjax.rollout import Simulator

__all__ = ["FunctionalBraxEnv"]


def _running_cost(state: Any) -> jax.Array:
    return state.cost


class FunctionalBraxEnv(Env):
    """Brax ``Env`` over a :class:`~wormjax.rollout.Simulator` (module docstring).

    Args:
        simulator: The environment; its ``metrics`` gives the final-state figures.
        observation_size, action_size: Lengths of the observation and of Brax's action.
        action: Brax's action (in [-1, 1]) -> the simulator's action (default: as it is).
        cost: The running cost of a state (default ``state.cost``); the reward is minus its increase.
        backend: What :attr:`backend` reports.
    """

    def __init__(
        self,
        simulator: Simulator,
        observation_size: int,
        action_size: int,
        action: Callable[[jax.Array], Any] = lambda a: a,
        cost: Callable[[Any], jax.Array] = _running_cost,
        backend: str = "mjx",
    ) -> None:
        self.simulator = simulator
        self._sizes = (int(observation_size), int(action_size))
        self._action = action
        self._cost = cost
        self._backend = backend

    def episode_metrics(self, pipeline_state) -> dict:
        """The environment's final-state figures of ``pipeline_state`` (as its own module's
        ``episode_metrics``: booleans stay booleans)."""
        return self.simulator.metrics(pipeline_state)

    def _float_metrics(self, state) -> dict:
        return {k: jnp.asarray(v, jnp.float32) for k, v in self.episode_metrics(state).items()}

    def reset(self, rng: jax.Array) -> State:
        s = self.simulator.reset(rng)
        zero = jnp.zeros((), jnp.float32)
        return State(s, self.simulator.observe(s), zero, zero, self._float_metrics(s), {})

    def step(self, state: State, action: jax.Array) -> State:
        s = self.simulator.step(state.pipeline_state, self._action(action))
        reward = (self._cost(state.pipeline_state) - self._cost(s)).astype(jnp.float32)
        metrics = {**state.metrics, **self._float_metrics(s)}
        return state.replace(
            pipeline_state=s, obs=self.simulator.observe(s), reward=reward, metrics=metrics
        )

    @property
    def observation_size(self) -> int:
        return self._sizes[0]

    @property
    def action_size(self) -> int:
        return self._sizes[1]

    @property
    def backend(self) -> str:
        return self._backend
