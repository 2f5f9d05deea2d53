"""One closed-loop rollout for every task: a policy driving a simulator for a number of ticks.

A :class:`Simulator` is three pure functions over an explicit state (``reset(key)``,
``step(state, action)``, ``observe(state)``); a :class:`Policy` is two (``init()``,
``step(policy_state, obs)``). :func:`rollout` runs them in one ``lax.scan``: each tick the policy
sees the simulator's observations and acts, then the simulator steps. What a rollout returns
beyond the final states is chosen by the caller:

* ``score(state, tick)``: a scalar added up over the ticks, after each step (``tick`` counts from
  0), kept in the carry, so memory does not grow with the horizon;
* ``record(state, policy_state, obs, action)``: a pytree stacked over the ticks (memory grows with
  the horizon only then).

The policy and simulator may carry a population on trailing axes, or be ``jax.vmap``-ed; the rollout
itself acts on one episode. :func:`replay` runs a policy alone on recorded observations (open
loop). :func:`wormjax.controllers.base.circuit_policy` makes a policy of a circuit controller.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

__all__ = ["Simulator", "Policy", "Rollout", "rollout", "replay"]


def _own_obs(state: Any) -> Any:
    return state.obs


class Simulator(NamedTuple):
    """A simulator as pure functions.

    Attributes:
        reset: ``key -> state``: the start of the episode of a scene key.
        step: ``(state, action) -> state``: one control tick.
        observe: ``state -> obs``: what the policy sees (default ``state.obs``).
        metrics: ``state -> dict`` of episode metrics of a final state, or None.
    """

    reset: Callable[[jax.Array], Any]
    step: Callable[[Any, Any], Any]
    observe: Callable[[Any], Any] = _own_obs
    metrics: Callable[[Any], dict[str, jax.Array]] | None = None


class Policy(NamedTuple):
    """A policy as pure functions: ``init() -> policy_state`` and ``step(policy_state, obs) ->
    (policy_state, action)``."""

    init: Callable[[], Any]
    step: Callable[[Any, Any], tuple[Any, Any]]


class Rollout(NamedTuple):
    """What :func:`rollout` returns: the final simulator and policy states, the summed ``score``
    (0 without one) and the stacked ``record`` (None without one)."""

    state: Any
    policy_state: Any
    score: jax.Array
    record: Any


def rollout(
    simulator: Simulator,
    policy: Policy,
    state: Any,
    ticks: int,
    *,
    score: Callable[[Any, jax.Array], jax.Array] | None = None,
    record: Callable[[Any, Any, Any, Any], Any] | None = None,
    policy_state: Any = None,
    score_dtype: Any = jnp.float32,
) -> Rollout:
    """Run ``policy`` on ``simulator`` for ``ticks`` control ticks from ``state`` (one scan).

    Args:
        simulator: The simulator.
        policy: The policy.
        state: The simulator's start (``simulator.reset(key)``).
        ticks: Control ticks (static).
        score: ``(state after the tick, tick index) -> scalar``, summed over the ticks.
        record: ``(state after the tick, policy state, obs seen, action) -> pytree``, stacked over
            the ticks (leading axis: time).
        policy_state: The policy's start (default ``policy.init()``).
        score_dtype: dtype of the summed score.

    Returns:
        A :class:`Rollout`.
    """

    def tick(carry, t):
        s, c, total = carry
        obs = simulator.observe(s)
        c, action = policy.step(c, obs)
        s = simulator.step(s, action)
        if score is not None:
            total = total + score(s, t)
        out = record(s, c, obs, action) if record is not None else None
        return (s, c, total), out

    c0 = policy.init() if policy_state is None else policy_state
    init = (state, c0, jnp.zeros((), score_dtype))
    (s, c, total), out = jax.lax.scan(tick, init, jnp.arange(ticks, dtype=jnp.int32))
    return Rollout(s, c, total, out)


def replay(
    policy: Policy,
    observations: Any,
    *,
    record: Callable[[Any, Any, Any], Any] | None = None,
    policy_state: Any = None,
) -> tuple[Any, Any]:
    """Run ``policy`` alone on recorded observations (open loop, one scan).

    Args:
        policy: The policy.
        observations: A pytree whose leaves have a leading time axis: tick ``t`` sees the leaves'
            row ``t``.
        record: ``(policy state, obs, action) -> pytree`` stacked over the ticks (default: the
            actions).
        policy_state: The policy's start (default ``policy.init()``).

    Returns:
        ``(final policy state, record)``.
    """

    def tick(c, obs):
        c, action = policy.step(c, obs)
        return c, (record(c, obs, action) if record is not None else action)

    c0 = policy.init() if policy_state is None else policy_state
    return jax.lax.scan(tick, c0, observations)
