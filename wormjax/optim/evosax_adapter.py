"""evosax's strategies (CMA-ES, OpenAI-ES, SNES, GAs, ...) behind the :class:`~wormjax.optim.base.
Optimizer` interface: a step is evosax's ``ask``, the population's costs, ``tell``.

evosax is a dependency of wormjax (the default legacy parking search uses SNES), imported only when a strategy
is built or listed. A strategy is named as evosax names it (``evosax.algorithms.algorithms``:
``CMA_ES``, ``Open_ES``, ``SNES``, ``SimpleGA``, ...). The asked solutions are clipped to
[``lower``, ``upper``] before they are evaluated (evosax is told the unclipped ones, so its update
is not distorted; a solution's cost is that of its clipped copy, which is what :attr:`best` holds).
NaN costs count as +inf (never the best) and are counted; evosax is told the worst finite cost of
the generation in place of a non-finite one, so its fitness shaping stays finite.
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp

from wormjax.optim.base import Optimizer, check_all, population_counts, population_metrics

__all__ = ["EvosaxConfig", "EvosaxHyper", "EvosaxState", "INSTALL", "strategies", "make"]

INSTALL = "pip install 'wormjax[evosax]' (or pip install evosax)"
"""How to get evosax, for error messages."""


@dataclass(frozen=True)
class EvosaxConfig:
    """Knobs of an evosax strategy (``[evosax]`` of an experiment config); defaults suit a search of
    some 50 weights in [0, 2].

    Attributes:
        pop_size: Solutions asked per generation (static).
        std_init: Initial search width (the strategy's ``std_init`` param, or its ``std_schedule``
            as a constant, where it has one).
        init_noise: Population-based strategies (GAs, PSO, DE): relative noise of the initial
            population around the start vector.
        lower, upper: Bounds the asked solutions are clipped to before they are evaluated.
    """

    pop_size: int = 64
    std_init: float = 0.3
    init_noise: float = 0.1
    lower: float = 0.0
    upper: float = 2.0

    def __post_init__(self) -> None:
        checks = [  # (condition, what it requires)
            (self.pop_size >= 2, "pop_size must be >= 2"),
            (self.std_init > 0, "std_init must be > 0"),
            (self.init_noise >= 0, "init_noise must be >= 0"),
            (self.lower < self.upper, "lower must be < upper"),
        ]
        check_all("EvosaxConfig", checks)


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class EvosaxHyper:
    """Hyper-parameters of an evosax optimiser (a pytree, traced under jit).

    Attributes:
        strategy: The strategy's own params (``strategy.default_params``, ``std_init`` set).
        init_noise: As in :class:`EvosaxConfig`.
        lower, upper: As in :class:`EvosaxConfig`.
    """

    strategy: Any
    init_noise: float | jax.Array
    lower: float | jax.Array
    upper: float | jax.Array

    def replace(self, **changes) -> EvosaxHyper:
        return dataclasses.replace(self, **changes)


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class EvosaxState:
    """State of an evosax search (a pytree; checkpoint it to resume).

    Attributes:
        strategy: The strategy's state (an evosax ``State``).
        best: Best (clipped) solution evaluated, shape (dim,).
        best_cost: Its cost.
        round: Generations completed.
        n_evaluations: Cost evaluations so far.
        n_nan: NaN costs seen so far.
    """

    strategy: Any
    best: jax.Array
    best_cost: jax.Array
    round: jax.Array
    n_evaluations: jax.Array
    n_nan: jax.Array


def _algorithms() -> dict[str, type]:
    try:
        from evosax.algorithms import algorithms
    except ImportError as exc:
        raise ImportError(f"the evosax optimisers need evosax: {INSTALL}") from exc
    return algorithms


def strategies() -> tuple[str, ...]:
    """The installed evosax's strategy names (``CMA_ES``, ...).

    Raises:
        ImportError: evosax is not installed (the message says how to install it).
    """
    return tuple(sorted(_algorithms()))


def _build(name: str, config: EvosaxConfig, dim: int, dtype: Any):
    """The evosax strategy ``name`` for vectors of ``dim`` entries, and its params."""
    algorithms = _algorithms()
    if name not in algorithms:
        raise ValueError(
            f"evosax has no strategy {name!r}; choose one of "
            + ", ".join(f"evosax.{n}" for n in sorted(algorithms))
        )
    cls = algorithms[name]
    kwargs = {}
    if "std_schedule" in inspect.signature(cls.__init__).parameters:
        import optax

        kwargs["std_schedule"] = optax.constant_schedule(config.std_init)
    try:
        strategy = cls(config.pop_size, jnp.zeros((dim,), dtype), **kwargs)
        params = strategy.default_params
    except (TypeError, AssertionError) as exc:
        raise ValueError(
            f"evosax.{name} cannot be built with pop_size {config.pop_size} and no other "
            f"arguments ({type(exc).__name__}: {exc})"
        ) from None
    if "std_init" in {f.name for f in dataclasses.fields(params)}:
        params = params.replace(std_init=jnp.asarray(config.std_init, dtype))
    return strategy, params


def _strong(tree: Any) -> Any:
    """``tree`` with no weakly typed leaf: evosax's states have some (from Python scalars) that
    change kind across a step, which would trace a jitted step again."""
    return jax.tree.map(lambda x: jnp.asarray(x, jnp.asarray(x).dtype), tree)


def make(name: str, config: EvosaxConfig, dim: int, dtype: Any) -> Optimizer:
    """The evosax strategy ``name`` (e.g. ``CMA_ES``) as an :class:`~wormjax.optim.base.Optimizer`
    over vectors of ``dim`` entries of ``dtype``.

    ``init(key, x0, hyper)``: a distribution centred on ``x0`` (distribution-based strategies), or
    a population of ``x0`` and copies with +-``init_noise`` relative noise, not yet evaluated
    (population-based ones; also ``init_population``). ``step``: one generation; metrics
    ``round``, ``best_cost``, ``mean_cost`` (of the generation), ``evaluations``, ``nan_costs``
    and, where the strategy has one, ``std`` (its mean search width).

    Raises:
        ImportError: evosax is not installed.
        ValueError: no such strategy, or it needs constructor arguments beyond the population
            size (the message lists the names).
    """
    from evosax.algorithms import population_based_algorithms

    strategy, strategy_params = _build(name, config, dim, dtype)
    population_based = name in population_based_algorithms
    pop = config.pop_size

    def wrap(strategy_state: Any) -> EvosaxState:
        zero = jnp.zeros((), jnp.int32)
        inf = jnp.asarray(jnp.inf, dtype)
        state = _strong(strategy_state)
        return EvosaxState(state, jnp.zeros((dim,), dtype), inf, zero, zero, zero)

    def start_population(key: jax.Array, population: jax.Array, hyper: EvosaxHyper):
        population = jnp.asarray(population, dtype)  # not weakly typed, as after a step
        unknown = jnp.full((pop,), jnp.inf, dtype)  # not yet evaluated
        return wrap(strategy.init(key, population, unknown, hyper.strategy))

    def start(key: jax.Array, x0: jax.Array, hyper: EvosaxHyper) -> EvosaxState:
        x0 = jnp.asarray(x0, dtype)
        if not population_based:
            return wrap(strategy.init(key, x0, hyper.strategy))
        key_noise, key_init = jax.random.split(key)
        noise = jax.random.uniform(
            key_noise, (pop, dim), dtype, -hyper.init_noise, hyper.init_noise
        )
        population = jnp.clip(x0[None] * (1.0 + noise), hyper.lower, hyper.upper).at[0].set(x0)
        return start_population(key_init, population, hyper)

    def ask(key: jax.Array, state: EvosaxState, hyper: EvosaxHyper):
        asked, strategy_state = strategy.ask(key, state.strategy, hyper.strategy)
        x = jnp.clip(asked, hyper.lower, hyper.upper).astype(dtype)
        return x, (asked, dataclasses.replace(state, strategy=strategy_state))

    def tell(key: jax.Array, x: jax.Array, raw: jax.Array, pending, hyper: EvosaxHyper):
        asked, state = pending
        nan = jnp.isnan(raw)
        cost = jnp.where(nan, jnp.inf, raw)
        finite = jnp.isfinite(cost)
        worst = jnp.where(jnp.any(finite), jnp.max(jnp.where(finite, cost, -jnp.inf)), 0.0)
        fitness = jnp.where(finite, cost, worst)
        strategy_state, _ = strategy.tell(key, asked, fitness, state.strategy, hyper.strategy)
        i = jnp.argmin(cost)
        improved = cost[i] < state.best_cost
        new = EvosaxState(
            strategy=_strong(strategy_state),
            best=jnp.where(improved, x[i], state.best),
            best_cost=jnp.where(improved, cost[i], state.best_cost),
            round=state.round + 1,
            n_evaluations=state.n_evaluations + pop,
            n_nan=state.n_nan + jnp.sum(nan).astype(jnp.int32),
        )
        metrics = population_metrics(new.round, new.best_cost, cost, new.n_evaluations, new.n_nan)
        if hasattr(strategy_state, "std"):
            metrics["std"] = jnp.mean(strategy_state.std)
        return new, metrics

    def step(key: jax.Array, state: EvosaxState, cost_fn: Callable, hyper: EvosaxHyper):
        key_ask, key_tell = jax.random.split(key)
        x, pending = ask(key_ask, state, hyper)
        return tell(key_tell, x, cost_fn(x), pending, hyper)

    def counts(state: EvosaxState) -> dict[str, jax.Array]:
        never = jnp.zeros((), bool)  # no stop of its own
        return population_counts(state.round, never, state.n_evaluations, state.n_nan)

    hyper = EvosaxHyper(strategy_params, config.init_noise, config.lower, config.upper)
    return Optimizer(
        name=f"evosax.{name}",
        unit="round",
        batched=True,
        pop_size=pop,
        default_hyper=hyper,
        init=start,
        init_population=start_population if population_based else None,
        step=step,
        best=lambda state: (state.best, state.best_cost),
        counts=counts,
        ask=ask,
        tell=tell,
    )
