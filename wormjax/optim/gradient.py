"""Gradient fine-tuning with optax: back-propagation through the rollout.

The cost is differentiated with ``jax.value_and_grad`` through the whole closed loop (or with
truncated back-propagation, see :func:`wormjax.tasks.legacy_parking.park_rollout`), the gradient is clipped by its
global norm, and the parameters are kept inside [lower, upper] after each update. A step whose cost or
gradient is not finite is not applied: it is counted in ``GradientState.n_nan`` and reported.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import optax

__all__ = ["GradientState", "make_optimizer", "init", "step"]


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class GradientState:
    """Parameters, optax state and the best seen (a pytree; checkpoint it to resume).

    Attributes:
        x: Current parameters, shape (dim,).
        opt_state: The optax optimiser state.
        best: Parameters with the lowest cost evaluated, shape (dim,).
        best_cost: That cost.
        step: Steps taken (applied or skipped).
        n_nan: Steps skipped because the cost or a gradient entry was not finite.
    """

    x: jax.Array
    opt_state: Any
    best: jax.Array
    best_cost: jax.Array
    step: jax.Array
    n_nan: jax.Array


def make_optimizer(config) -> optax.GradientTransformation:
    """Global-norm clipping then Adam (or SGD) at ``config.learning_rate``."""
    base = optax.adam if config.optimizer == "adam" else optax.sgd
    return optax.chain(optax.clip_by_global_norm(config.clip_norm), base(config.learning_rate))


def init(x: jax.Array, optimizer: optax.GradientTransformation) -> GradientState:
    return GradientState(
        x=x,
        opt_state=optimizer.init(x),
        best=x,
        best_cost=jnp.asarray(jnp.inf, x.dtype),
        step=jnp.zeros((), jnp.int32),
        n_nan=jnp.zeros((), jnp.int32),
    )


def step(
    state: GradientState,
    cost_fn: Callable[[jax.Array], jax.Array],
    optimizer: optax.GradientTransformation,
    config,
) -> tuple[GradientState, dict[str, jax.Array]]:
    """One optimiser step on ``cost_fn`` (a scalar function of the parameters); jit the caller.

    Returns the new state and ``{"cost", "grad_norm", "finite"}`` of the step (cost before it).
    """
    cost, grad = jax.value_and_grad(cost_fn)(state.x)
    finite = jnp.isfinite(cost) & jnp.all(jnp.isfinite(grad))
    grad = jnp.where(finite, grad, 0.0)
    updates, opt_state = optimizer.update(grad, state.opt_state, state.x)
    x = jnp.clip(optax.apply_updates(state.x, updates), config.lower, config.upper)
    keep = lambda new, old: jnp.where(finite, new, old)  # noqa: E731
    improved = finite & (cost < state.best_cost)
    new = dataclasses.replace(
        state,
        x=keep(x, state.x),
        opt_state=jax.tree_util.tree_map(keep, opt_state, state.opt_state),
        best=jnp.where(improved, state.x, state.best),
        best_cost=jnp.where(improved, cost, state.best_cost),
        step=state.step + 1,
        n_nan=state.n_nan + (~finite).astype(jnp.int32),
    )
    return new, {"cost": cost, "grad_norm": optax.global_norm(grad), "finite": finite}
