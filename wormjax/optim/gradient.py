"""Gradient fine-tuning with optax: back-propagation through the rollout.

The cost is differentiated with ``jax.value_and_grad`` through the whole closed loop (or with
truncated back-propagation, see :func:`wormjax.tasks.legacy_parking.park_rollout`), the gradient is
clipped by its global norm, and the parameters are kept inside [lower, upper] after each update. A
step whose cost or gradient is not finite is not applied: it is counted in ``GradientState.n_nan``
and reported.

:func:`make` gives the :class:`~wormjax.optim.base.Optimizer`; its hyper-parameters
(:class:`GradientParams`: learning rate, clipping norm, bounds) are traced arguments, fed to optax
through ``optax.inject_hyperparams``, so changing the learning rate between steps does not recompile.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import optax

from wormjax.optim.base import Optimizer, check_all

__all__ = ["GradientConfig", "GradientParams", "GradientState", "make"]

METHODS = ("adam", "sgd")


@dataclass(frozen=True)
class GradientConfig:
    """The gradient optimiser's knobs (``[gradient]`` of an experiment config holds them).

    Attributes:
        optimizer: ``adam`` or ``sgd`` (static).
        learning_rate: optax learning rate.
        clip_norm: Largest global norm of a gradient (larger ones are scaled down).
        lower, upper: Bounds the parameters are clipped to after each update.
    """

    optimizer: str = "adam"
    learning_rate: float = 0.003
    clip_norm: float = 1.0
    lower: float = 0.0
    upper: float = 2.0

    def __post_init__(self) -> None:
        checks = [  # (condition, what it requires)
            (self.optimizer in METHODS, f"optimizer is {self.optimizer!r}; choose adam or sgd"),
            (self.learning_rate > 0, "learning_rate must be > 0"),
            (self.clip_norm > 0, "clip_norm must be > 0"),
            (self.lower < self.upper, "lower must be < upper"),
        ]
        check_all("GradientConfig", checks)

    def params(self) -> GradientParams:
        """The dynamic part (:class:`GradientParams`, Python floats)."""
        return GradientParams(self.learning_rate, self.clip_norm, self.lower, self.upper)


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class GradientParams:
    """The gradient optimiser's hyper-parameters (a pytree of scalars, traced under jit)."""

    learning_rate: float | jax.Array
    clip_norm: float | jax.Array
    lower: float | jax.Array
    upper: float | jax.Array

    def replace(self, **changes) -> GradientParams:
        return dataclasses.replace(self, **changes)


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class GradientState:
    """Parameters, optax state and the best seen (a pytree; checkpoint it to resume).

    Attributes:
        x: Current parameters, shape (dim,).
        opt_state: The optax optimiser state (``inject_hyperparams``'s: it holds the
            hyper-parameters of the last step).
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


def _transform(learning_rate, clip_norm, method: str) -> optax.GradientTransformation:
    """Global-norm clipping then Adam (or SGD)."""
    base = optax.adam if method == "adam" else optax.sgd
    return optax.chain(optax.clip_by_global_norm(clip_norm), base(learning_rate))


def _with_hyper(opt_state, params: GradientParams):
    """``opt_state`` holding the learning rate and clipping norm of ``params`` (in its dtypes)."""
    new = {"learning_rate": params.learning_rate, "clip_norm": params.clip_norm}
    hyper = {k: jnp.asarray(new[k], v.dtype) for k, v in opt_state.hyperparams.items()}
    return opt_state._replace(hyperparams=hyper)


def make(config: GradientConfig) -> Optimizer:
    """Gradient descent as an :class:`~wormjax.optim.base.Optimizer` (``default_hyper``:
    ``config.params()``).

    ``cost_fn`` maps one vector (dim,) to a differentiable scalar. ``init(key, x0, params)`` starts
    at ``x0``; ``step(key, state, cost_fn, params)`` is one clipped optax update (the cost and
    gradient at ``state.x``; the keys are unused: the method is deterministic). Metrics: ``step``,
    ``cost`` (before the step), ``best_cost``, ``grad_norm`` (after zeroing a non-finite
    gradient), ``nan_grads`` (steps skipped so far).
    """
    tx = optax.inject_hyperparams(_transform, static_args=("method",))(
        learning_rate=config.learning_rate, clip_norm=config.clip_norm, method=config.optimizer
    )

    def init(key: jax.Array, x0: jax.Array, params: GradientParams) -> GradientState:
        del key  # deterministic
        x0 = jnp.asarray(x0, x0.dtype)  # not weakly typed: the state keeps its types across steps
        return GradientState(
            x=x0,
            opt_state=_with_hyper(tx.init(x0), params),
            best=x0,
            best_cost=jnp.asarray(jnp.inf, x0.dtype),
            step=jnp.zeros((), jnp.int32),
            n_nan=jnp.zeros((), jnp.int32),
        )

    def step(
        key: jax.Array,
        state: GradientState,
        cost_fn: Callable[[jax.Array], jax.Array],
        params: GradientParams,
    ) -> tuple[GradientState, dict[str, jax.Array]]:
        del key  # deterministic
        cost, grad = jax.value_and_grad(cost_fn)(state.x)
        finite = jnp.isfinite(cost) & jnp.all(jnp.isfinite(grad))
        grad = jnp.where(finite, grad, 0.0)
        opt_state = _with_hyper(state.opt_state, params)
        updates, opt_state = tx.update(grad, opt_state, state.x)
        x = jnp.clip(optax.apply_updates(state.x, updates), params.lower, params.upper)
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
        metrics = {
            "step": new.step,
            "cost": cost,
            "best_cost": new.best_cost,
            "grad_norm": jnp.linalg.norm(grad),
            "nan_grads": new.n_nan,
        }
        return new, metrics

    def counts(state: GradientState) -> dict[str, jax.Array]:
        return {
            "steps": state.step,
            "done": jnp.zeros((), bool),
            "gradient_steps": state.step,
            "nan_gradients": state.n_nan,
        }

    return Optimizer(
        name="gradient",
        unit="step",
        batched=False,
        pop_size=0,
        default_hyper=config.params(),
        init=init,
        init_population=None,
        step=step,
        best=lambda state: (state.best, state.best_cost),
        counts=counts,
    )
