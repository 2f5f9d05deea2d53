"""The interface every optimiser implements: an :class:`Optimizer`, a named tuple of pure functions.

Structure (population size, local steps, the strategy) is fixed when an optimiser is built; the
numeric knobs travel as a pytree of hyper-parameters (``hyper``: a step size, a learning rate, an
evosax strategy's params) passed to :attr:`Optimizer.init` and :attr:`Optimizer.step` as traced
arguments, so changing one between steps does not recompile a jitted step. All state is an explicit
pytree (checkpoint it to resume) and every step takes its own PRNG key, in the style of evosax's
``init`` / ``ask`` / ``tell``::

    opt = wormjax.optim.registry.make_optimizer("memetic", MemeticConfig(), dim, dtype)
    state = opt.init(key_init, x0, opt.default_hyper)
    step = jax.jit(lambda key, state, hyper: opt.step(key, state, cost_fn, hyper))
    for key_step in jax.random.split(key_run, rounds):
        state, metrics = step(key_step, state, opt.default_hyper)
    x, cost = opt.best(state)

Optimisers see flat parameter vectors and costs only (never circuits or simulators). Lower cost is
better (the paper's Eq. 2); NaN costs count as +inf and are counted.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

__all__ = [
    "Optimizer",
    "SUMMARY_COUNTS",
    "finite_mean",
    "population_metrics",
    "population_counts",
    "check_all",
]

Key = jax.Array
"""A typed PRNG key (``jax.random.key``)."""
Hyper = Any
"""An optimiser's pytree of dynamic hyper-parameters (its :attr:`Optimizer.default_hyper` type)."""
State = Any
"""An optimiser's state: a pytree of arrays."""
CostFn = Callable[[jax.Array], jax.Array]
"""A population's costs, (pop, dim) -> (pop,) (:attr:`Optimizer.batched`), or one vector's cost,
(dim,) -> () (differentiable, for the gradient optimiser)."""
Metrics = dict[str, jax.Array]
"""Scalars describing one step, by name (the run's ``metrics.jsonl`` columns)."""

SUMMARY_COUNTS = ("rounds", "evaluations", "nan_costs", "gradient_steps", "nan_gradients")
"""The counts of :attr:`Optimizer.counts` a run's summary adds up over its stages."""


class Optimizer(NamedTuple):
    """An optimiser as pure functions (build one with :func:`wormjax.optim.registry.make_optimizer`).

    Attributes:
        name: The registered name (``memetic``, ``gradient``, ``evosax.CMA_ES``, ...).
        unit: What one step is called (``round`` or ``step``): the metrics key of the step count.
        batched: Whether ``cost_fn`` maps a population (pop, dim) to costs (pop,); otherwise it
            maps one vector (dim,) to a differentiable scalar cost.
        pop_size: Vectors a step proposes at once (0: one vector, no population).
        default_hyper: The hyper-parameters the optimiser was configured with (a pytree; its
            leaves' kinds, Python floats or arrays, must stay the same between calls of a jitted
            step, or it traces again).
        init: ``(key, x0 (dim,), hyper) -> state``: a search starting from ``x0``.
        init_population: ``(key, population (pop_size, dim), hyper) -> state``: a search starting
            from a given population (``None`` for optimisers without one).
        step: ``(key, state, cost_fn, hyper) -> (state, metrics)``: one round or step. Pure and
            jit-able with ``cost_fn`` closed over; ``metrics`` is a flat dict of scalars.
        best: ``state -> (x (dim,), cost ())``: the best vector evaluated and its cost.
        counts: ``state -> dict`` of scalar counters, read on the host every step (cheap: field
            reads): ``steps`` (steps completed), ``done`` (the optimiser's own stop, e.g. the
            memetic search's patience) and the :data:`SUMMARY_COUNTS` that apply.
        ask: ``(key, state, hyper) -> (x (pop_size, dim), pending)``: the population a step
            evaluates, and what :attr:`tell` needs (``None`` for optimisers whose step is not a
            single evaluation of one population).
        tell: ``(key, x, cost (pop_size,), pending, hyper) -> (state, metrics)``: the step's end
            from the costs of ``x``. ``step(key, ...)`` is exactly ``ask`` with the first and
            ``tell`` with the second key of ``jax.random.split(key)`` around ``cost_fn(x)``, so
            the evaluation may run elsewhere (:class:`wormjax.optim.sharding.SplitStep`).
    """

    name: str
    unit: str
    batched: bool
    pop_size: int
    default_hyper: Hyper
    init: Callable[[Key, jax.Array, Hyper], State]
    init_population: Callable[[Key, jax.Array, Hyper], State] | None
    step: Callable[[Key, State, CostFn, Hyper], tuple[State, Metrics]]
    best: Callable[[State], tuple[jax.Array, jax.Array]]
    counts: Callable[[State], dict[str, jax.Array]]
    ask: Callable[[Key, State, Hyper], tuple[jax.Array, Any]] | None = None
    tell: Callable[[Key, jax.Array, jax.Array, Any, Hyper], tuple[State, Metrics]] | None = None


def finite_mean(cost: jax.Array) -> jax.Array:
    """Mean of the finite entries of ``cost`` (shape (pop,)); NaN when there is none."""
    finite = jnp.isfinite(cost)
    total = jnp.sum(jnp.where(finite, cost, 0.0))
    return total / jnp.sum(finite).astype(cost.dtype)


def population_metrics(
    round_: jax.Array,
    best_cost: jax.Array,
    cost: jax.Array,
    evaluations: jax.Array,
    nan_costs: jax.Array,
) -> Metrics:
    """The metrics of a population method's round: ``round`` (rounds completed), ``best_cost``,
    ``mean_cost`` (mean finite cost of ``cost``, shape (pop,)), ``evaluations`` and ``nan_costs``
    (totals so far)."""
    return {
        "round": round_,
        "best_cost": best_cost,
        "mean_cost": finite_mean(cost),
        "evaluations": evaluations,
        "nan_costs": nan_costs,
    }


def population_counts(
    round_: jax.Array, done: jax.Array, evaluations: jax.Array, nan_costs: jax.Array
) -> dict[str, jax.Array]:
    """:attr:`Optimizer.counts` of a population method: ``steps`` and ``rounds`` (rounds
    completed), ``done``, ``evaluations`` and ``nan_costs``."""
    return {
        "steps": round_,
        "done": done,
        "rounds": round_,
        "evaluations": evaluations,
        "nan_costs": nan_costs,
    }


def check_all(owner: str, checks: list[tuple[bool, str]]) -> None:
    """Validate a config at build time: ``checks`` are ``(condition, message)`` pairs.

    Raises:
        ValueError: ``"<owner>: <message>."`` of the first condition that fails.
    """
    for ok, message in checks:
        if not ok:
            raise ValueError(f"{owner}: {message}.")
