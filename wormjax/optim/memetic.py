"""The random-search memetic algorithm of the paper (Sec. VI, Algorithm 2), as pure JAX functions.

The population is a set of parameter vectors ("particles"). A round is

1. local random search (Algorithm 2, line 5): ``local_steps`` hill-climbing steps; in each, every
   particle proposes a copy of itself with 1 to ``max_changed`` randomly chosen entries moved by
   U(-``step_size``, +``step_size``) and clipped to [``lower``, ``upper``], and keeps it if its cost is
   lower. All particles' proposals of a step are evaluated in one vmapped call;
2. the best particle seen so far is kept (lines 6-7);
3. resampling (lines 8-11): the best ``elite_fraction`` of the population is kept, every other particle
   is replaced by a copy of a random elite with multiplicative noise of +-``resample_noise``
   (optionally, with ``crossover_rate`` > 0, a uniform crossover of two random elites: each entry of
   the copy from a second elite with that probability; 0, the default, is the paper's copy).

The population starts from one parameter vector with +-``init_noise`` multiplicative noise (the authors'
optimiser), or from a given population. NaN costs count as +inf: such a candidate is never accepted
and never becomes the best; they are counted in ``MemeticState.n_nan``.

The knobs come in two parts: :class:`MemeticStructure` (static: sizes, loop lengths and switches,
part of the compile key) and :class:`MemeticParams` (a pytree of the floats, passed as a traced
argument, so changing the step size between rounds does not recompile). :class:`MemeticConfig` is
the flat set of both that ``[memetic]`` in an experiment config holds; every function here also
takes one in place of a structure (then ``params`` defaults to its own).

The functions: :func:`init`, :func:`ask` (proposals of one local step), :func:`resample` (end of a
round), and :func:`run_round`, which composes them with a cost function into one jit-able round;
:func:`make` wraps the search as an :class:`~wormjax.optim.base.Optimizer`. All state is explicit
(:class:`MemeticState`); a round's randomness comes from its key.

A round is itself two pure functions: :func:`local_search` (steps 1, per particle: nothing in it
depends on other particles, and a slice of the population gives the whole population's rows) and
:func:`finish_round` (steps 2-3, over the whole population).
:class:`wormjax.optim.sharding.SplitRound` runs the first on each device's own particles
with no collective and the second on one device.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import jax
import jax.numpy as jnp

from wormjax.optim.base import Optimizer, check_all, population_counts, population_metrics

__all__ = [
    "MemeticConfig",
    "MemeticStructure",
    "MemeticParams",
    "MemeticState",
    "init",
    "init_from_population",
    "ask",
    "resample",
    "LocalSearch",
    "local_search",
    "finish_round",
    "run_round",
    "round_metrics",
    "make",
]


@dataclass(frozen=True)
class MemeticStructure:
    """The static part of the search: what fixes shapes, loop lengths and Python branches.

    Attributes:
        pop_size: Particles.
        local_steps: Hill-climbing steps per particle per round.
        max_changed: A proposal changes 1..max_changed entries.
        n_elite: Particles kept at resampling.
        patience: Rounds without a new best after which the search stops.
        adapt_step: Adapt the step size each round by the 1/5 success rule (x1.5 if more than a
            fifth of the round's proposals were accepted, else x0.82), within
            [``min_step_size``, ``step_size``] of :class:`MemeticParams`. Off reproduces the
            authors' fixed step.
        log_uniform_step: Draw each proposal's step size log-uniformly from
            [``min_step_size``, current step size] (a multi-scale search: coarse moves early, fine
            moves near an optimum) instead of using the step size itself.
    """

    pop_size: int
    local_steps: int
    max_changed: int
    n_elite: int
    patience: int
    adapt_step: bool = False
    log_uniform_step: bool = False


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class MemeticParams:
    """The dynamic part of the search (a pytree of scalars, traced under jit).

    Attributes:
        step_size: Largest change of one entry (the authors: 0.2); with ``adapt_step``, the largest
            adapted step.
        min_step_size: Smallest adapted (or log-uniformly drawn) step size.
        init_noise: Relative noise of the initial population (the authors: 0.1).
        resample_noise: Relative noise of the copies made at resampling.
        lower, upper: Bounds of every entry (the authors: [0, 2]).
        crossover_rate: Probability, per entry, that a copy made at resampling takes the entry from
            a second random elite instead of its parent (uniform crossover; 0: the paper's copy of
            one elite, bit for bit; 0.5: each entry from either parent alike).
    """

    step_size: float | jax.Array = 0.2
    min_step_size: float | jax.Array = 0.005
    init_noise: float | jax.Array = 0.1
    resample_noise: float | jax.Array = 0.1
    lower: float | jax.Array = 0.0
    upper: float | jax.Array = 2.0
    crossover_rate: float | jax.Array = 0.0

    def replace(self, **changes) -> MemeticParams:
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class MemeticConfig:
    """Every knob of the memetic search, flat (``[memetic]`` of an experiment config):
    :meth:`structure` and :meth:`params` split them into the static and the dynamic part.

    Attributes:
        pop_size, local_steps, max_changed, patience, adapt_step, log_uniform_step: As in
            :class:`MemeticStructure`.
        elite_fraction: Share of the population kept at resampling (the authors: 0.2).
        step_size, init_noise, resample_noise, lower, upper, min_step_size, crossover_rate: As
            in :class:`MemeticParams`.
    """

    pop_size: int = 256
    local_steps: int = 20
    max_changed: int = 5
    step_size: float = 0.2
    elite_fraction: float = 0.2
    init_noise: float = 0.1
    resample_noise: float = 0.1
    lower: float = 0.0
    upper: float = 2.0
    patience: int = 50
    adapt_step: bool = False
    min_step_size: float = 0.005
    log_uniform_step: bool = False
    crossover_rate: float = 0.0

    def __post_init__(self) -> None:
        checks = [  # (condition, what it requires)
            (self.pop_size >= 2, "pop_size must be >= 2"),
            (self.local_steps >= 1, "local_steps must be >= 1"),
            (self.max_changed >= 1, "max_changed must be >= 1"),
            (self.step_size > 0, "step_size must be > 0"),
            (self.min_step_size > 0, "min_step_size must be > 0"),
            (0 < self.elite_fraction <= 1, "elite_fraction must be in (0, 1]"),
            (self.init_noise >= 0 and self.resample_noise >= 0, "noise must be >= 0"),
            (self.lower < self.upper, "lower must be < upper"),
            (self.patience >= 1, "patience must be >= 1"),
            (0 <= self.crossover_rate <= 1, "crossover_rate must be in [0, 1]"),
        ]
        check_all("MemeticConfig", checks)

    @property
    def n_elite(self) -> int:
        return max(1, int(round(self.elite_fraction * self.pop_size)))

    def structure(self) -> MemeticStructure:
        """The static part (:class:`MemeticStructure`)."""
        return MemeticStructure(
            pop_size=self.pop_size,
            local_steps=self.local_steps,
            max_changed=self.max_changed,
            n_elite=self.n_elite,
            patience=self.patience,
            adapt_step=self.adapt_step,
            log_uniform_step=self.log_uniform_step,
        )

    def params(self) -> MemeticParams:
        """The dynamic part (:class:`MemeticParams`, Python floats)."""
        return MemeticParams(
            step_size=self.step_size,
            min_step_size=self.min_step_size,
            init_noise=self.init_noise,
            resample_noise=self.resample_noise,
            lower=self.lower,
            upper=self.upper,
            crossover_rate=self.crossover_rate,
        )


Structure = MemeticStructure | MemeticConfig
"""What the functions take as the static part: a structure, or a config standing for its own."""


def _split(
    structure: Structure, params: MemeticParams | None
) -> tuple[MemeticStructure, MemeticParams]:
    """``(structure, params)``: a :class:`MemeticConfig` split (``params`` defaulting to its own).

    Raises:
        TypeError: a :class:`MemeticStructure` without ``params``.
    """
    if isinstance(structure, MemeticConfig):
        return structure.structure(), structure.params() if params is None else params
    if params is None:
        raise TypeError(
            "a MemeticStructure needs its MemeticParams; pass params (or a MemeticConfig, which "
            "holds both)"
        )
    return structure, params


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class MemeticState:
    """State of the search (a pytree; checkpoint it to resume).

    Attributes:
        population: Particles, shape (pop, dim).
        cost: Their costs, shape (pop,) (+inf until evaluated).
        best: Best particle seen, shape (dim,).
        best_cost: Its cost.
        round: Rounds completed.
        stale_rounds: Rounds since the best last improved.
        n_evaluations: Cost evaluations so far.
        n_nan: NaN costs seen so far.
        step_size: The step size of the last round (adapted, or ``MemeticParams.step_size``).
        accepted: Proposals accepted in the last round.
        key: PRNG key of the next round (:func:`run_round` draws from it and leaves the next).
    """

    population: jax.Array
    cost: jax.Array
    best: jax.Array
    best_cost: jax.Array
    round: jax.Array
    stale_rounds: jax.Array
    n_evaluations: jax.Array
    n_nan: jax.Array
    step_size: jax.Array
    accepted: jax.Array
    key: jax.Array

    def replace(self, **changes) -> MemeticState:
        return dataclasses.replace(self, **changes)


def _clip(x, params: MemeticParams):
    return jnp.clip(x, params.lower, params.upper)


def init_from_population(
    key: jax.Array,
    population: jax.Array,
    structure: Structure,
    params: MemeticParams | None = None,
) -> MemeticState:
    """A state whose population is ``population`` (shape (pop, dim)), not yet evaluated."""
    structure, params = _split(structure, params)
    if population.shape[0] != structure.pop_size:
        raise ValueError(
            f"population has {population.shape[0]} particles; pop_size is {structure.pop_size}."
        )
    dtype = population.dtype
    population = jnp.asarray(population, dtype)  # not weakly typed: a round keeps the types
    inf = jnp.asarray(jnp.inf, dtype)
    return MemeticState(
        population=_clip(population, params),
        cost=jnp.full((structure.pop_size,), inf),
        best=population[0],
        best_cost=inf,
        round=jnp.zeros((), jnp.int32),
        stale_rounds=jnp.zeros((), jnp.int32),
        n_evaluations=jnp.zeros((), jnp.int32),
        n_nan=jnp.zeros((), jnp.int32),
        step_size=jnp.asarray(params.step_size, dtype),
        accepted=jnp.zeros((), jnp.int32),
        key=key,
    )


def init(
    key: jax.Array, start: jax.Array, structure: Structure, params: MemeticParams | None = None
) -> MemeticState:
    """A population of ``start`` (shape (dim,)) copies with +-``init_noise`` relative noise."""
    structure, params = _split(structure, params)
    key_noise, key_state = jax.random.split(key)
    noise = jax.random.uniform(
        key_noise,
        (structure.pop_size,) + start.shape,
        start.dtype,
        -params.init_noise,
        params.init_noise,
    )
    return init_from_population(key_state, start[None] * (1.0 + noise), structure, params)


def _step_size(state: MemeticState, structure: MemeticStructure, params: MemeticParams):
    """The round's step size: the adapted one (at most ``params.step_size``) or the fixed one."""
    if structure.adapt_step:
        return jnp.minimum(state.step_size, params.step_size).astype(state.step_size.dtype)
    return jnp.asarray(params.step_size, state.step_size.dtype)


def ask(
    key: jax.Array,
    state: MemeticState,
    structure: Structure,
    params: MemeticParams | None = None,
    offset: int | jax.Array = 0,
) -> jax.Array:
    """Proposals of one hill-climbing step: each particle with 1..max_changed entries moved by up to
    +-step_size, clipped to the bounds; shape (pop, dim).

    ``state.population`` may be the rows ``offset .. offset + n`` of a population of
    ``pop_size`` (one device's share): the random draws are made for the whole population and
    those rows kept, so the proposals equal the whole population's rows."""
    structure, params = _split(structure, params)
    n, dim = state.population.shape
    pop = structure.pop_size
    key_n, key_which, key_delta, key_scale = jax.random.split(key, 4)

    def rows(x):  # the share's rows of a whole-population draw
        return x if n == pop else jax.lax.dynamic_slice_in_dim(x, offset, n, axis=0)

    n_changed = rows(jax.random.randint(key_n, (pop, 1), 1, min(structure.max_changed, dim) + 1))
    # a random permutation rank per entry: change the entries whose rank is below n_changed
    rank = jnp.argsort(rows(jax.random.uniform(key_which, (pop, dim))), axis=1).argsort(axis=1)
    step = scale = _step_size(state, structure, params)
    dtype = state.population.dtype
    if structure.log_uniform_step:
        lo = jnp.log(jnp.minimum(params.min_step_size, step))
        u = rows(jax.random.uniform(key_scale, (pop, 1), dtype))
        scale = jnp.exp(lo + u * (jnp.log(step) - lo))
    delta = scale * rows(jax.random.uniform(key_delta, (pop, dim), dtype, -1.0, 1.0))
    return _clip(state.population + jnp.where(rank < n_changed, delta, 0.0), params)


def _accept(candidates, cost, population, current):
    """``(population, cost, better, nan)``: each candidate that lowers its particle's cost replaces
    it (NaN costs count as +inf); ``better`` and ``nan`` are per particle."""
    nan = jnp.isnan(cost)
    cost = jnp.where(nan, jnp.inf, cost)
    better = cost < current
    return (
        jnp.where(better[:, None], candidates, population),
        jnp.where(better, cost, current),
        better,
        nan,
    )


def resample(
    key: jax.Array, state: MemeticState, structure: Structure, params: MemeticParams | None = None
) -> MemeticState:
    """Keep the elites; replace the others by noisy copies of random elites (cost unknown: +inf),
    each entry of a copy taken from a second random elite with probability
    ``params.crossover_rate`` (0: from its one parent; the crossover's draws come from a key of
    their own, so the other draws are those of the paper's resampling)."""
    structure, params = _split(structure, params)
    pop, n_elite = structure.pop_size, structure.n_elite
    order = jnp.argsort(state.cost)
    elite = order[:n_elite]
    key_parent, key_noise = jax.random.split(key)
    parents = elite[jax.random.randint(key_parent, (pop,), 0, n_elite)]
    noise = jax.random.uniform(
        key_noise,
        state.population.shape,
        state.population.dtype,
        -params.resample_noise,
        params.resample_noise,
    )
    key_mate, key_take = jax.random.split(jax.random.fold_in(key, 1))
    mates = elite[jax.random.randint(key_mate, (pop,), 0, n_elite)]
    take = jax.random.uniform(key_take, state.population.shape) < params.crossover_rate
    mixed = jnp.where(take, state.population[mates], state.population[parents])
    copies = _clip(mixed * (1.0 + noise), params)
    keep = jnp.zeros((pop,), bool).at[elite].set(True)
    population = jnp.where(keep[:, None], state.population, copies)
    cost = jnp.where(keep, state.cost, jnp.inf)
    return state.replace(population=population, cost=cost)


def _round_keys(key: jax.Array, structure: MemeticStructure):
    """``(next state key, the local steps' keys (local_steps,), the resampling key)`` of a round."""
    key, key_round = jax.random.split(key)
    keys = jax.random.split(key_round, structure.local_steps + 1)
    return key, keys[:-1], keys[-1]


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class LocalSearch:
    """What a round's local search leaves, per particle (leading axis: the particles searched).

    Attributes:
        population: The particles after the local steps, shape (n, dim).
        cost: Their costs (finite or +inf), shape (n,).
        reached: When each particle reached its cost, shape (n,) int32: 0 when scored at the start
            of the round, k after local step k, -1 if it already had it before the round.
        nan: NaN costs met, shape (n,) int32.
        accepted: Local-step proposals accepted, shape (n,) int32.
    """

    population: jax.Array
    cost: jax.Array
    reached: jax.Array
    nan: jax.Array
    accepted: jax.Array


def local_search(
    state: MemeticState,
    cost_fn: Callable[[jax.Array], jax.Array],
    structure: Structure,
    params: MemeticParams | None = None,
    offset: int | jax.Array = 0,
) -> LocalSearch:
    """Step 1 of a round: score the particles whose cost is unknown (the first round, and copies
    made by resampling), then ``local_steps`` hill-climbing steps (:func:`ask`, keep what lowers
    the cost). ``cost_fn`` maps particles (n, dim) to costs (n,).

    Per particle throughout: ``state.population`` and ``state.cost`` may be rows ``offset ..
    offset + n`` of the population (one device's share, see :func:`ask`), and the result is then
    those rows of the whole population's."""
    structure, params = _split(structure, params)
    _, step_keys, _ = _round_keys(state.key, structure)
    n = state.population.shape[0]
    unknown = jnp.isinf(state.cost)
    population, cost, better, nan = _accept(
        state.population,
        jnp.where(unknown, cost_fn(state.population), state.cost),
        state.population,
        state.cost,
    )
    found = LocalSearch(
        population=population,
        cost=cost,
        reached=jnp.where(better, 0, -1).astype(jnp.int32),
        nan=nan.astype(jnp.int32),
        accepted=jnp.zeros((n,), jnp.int32),
    )

    def step(f, k_and_index):
        k, index = k_and_index
        candidates = ask(k, state.replace(population=f.population), structure, params, offset)
        population, cost, better, nan = _accept(
            candidates, cost_fn(candidates), f.population, f.cost
        )
        return LocalSearch(
            population=population,
            cost=cost,
            reached=jnp.where(better, index, f.reached),
            nan=f.nan + nan,
            accepted=f.accepted + better,
        ), None

    indices = jnp.arange(1, structure.local_steps + 1, dtype=jnp.int32)
    found, _ = jax.lax.scan(step, found, (step_keys, indices))
    return found


def finish_round(
    state: MemeticState,
    found: LocalSearch,
    structure: Structure,
    params: MemeticParams | None = None,
) -> MemeticState:
    """Steps 2-3 of a round, over the whole population: keep the best particle seen (the first
    to reach the lowest cost, as accepting step by step keeps it), set the step size (adapted, or
    ``params.step_size``), :func:`resample`, count. ``found`` is :func:`local_search` of ``state``
    (all particles)."""
    structure, params = _split(structure, params)
    pop, local_steps = structure.pop_size, structure.local_steps
    next_key, _, resample_key = _round_keys(state.key, structure)
    lowest = jnp.min(found.cost)
    at_lowest = found.cost == lowest
    first = jnp.min(jnp.where(at_lowest, found.reached, local_steps + 1))
    i = jnp.argmax(at_lowest & (found.reached == first))
    improved = lowest < state.best_cost
    accepted = jnp.sum(found.accepted).astype(jnp.int32)
    step_size = _step_size(state, structure, params)
    if structure.adapt_step:
        rate = accepted / (local_steps * pop)
        step_size = jnp.clip(
            step_size * jnp.where(rate > 0.2, 1.5, 0.82), params.min_step_size, params.step_size
        ).astype(step_size.dtype)
    state = state.replace(
        population=found.population,
        cost=found.cost,
        best=jnp.where(improved, found.population[i], state.best),
        best_cost=jnp.where(improved, lowest, state.best_cost),
        n_evaluations=state.n_evaluations + pop * (local_steps + 1),
        n_nan=state.n_nan + jnp.sum(found.nan).astype(jnp.int32),
        step_size=step_size,
        accepted=accepted,
    )
    state = resample(resample_key, state, structure, params)
    return state.replace(
        round=state.round + 1,
        stale_rounds=jnp.where(improved, 0, state.stale_rounds + 1),
        key=next_key,
    )


def run_round(
    state: MemeticState,
    cost_fn: Callable[[jax.Array], jax.Array],
    structure: Structure,
    params: MemeticParams | None = None,
) -> MemeticState:
    """One round (module docstring), drawn from ``state.key``: :func:`local_search`, then
    :func:`finish_round`. ``cost_fn`` maps a population (pop, dim) to costs (pop,); it is called
    once to score particles not yet evaluated and once per local step. Jit the caller."""
    structure, params = _split(structure, params)
    return finish_round(state, local_search(state, cost_fn, structure, params), structure, params)


def round_metrics(state: MemeticState) -> dict[str, jax.Array]:
    """The metrics of the round that left ``state``: ``round``, ``best_cost``, ``mean_cost`` (of
    the particles with a known cost), ``evaluations``, ``nan_costs`` and ``step_size``."""
    metrics = population_metrics(
        state.round, state.best_cost, state.cost, state.n_evaluations, state.n_nan
    )
    return metrics | {"step_size": state.step_size}


def make(config: MemeticConfig) -> Optimizer:
    """The memetic search as an :class:`~wormjax.optim.base.Optimizer` (structure from ``config``;
    ``default_hyper``: its :class:`MemeticParams`).

    ``init(key, x0, params)``: :func:`init` around ``x0``, with ``x0`` itself (clipped) as the first
    particle, so a search never loses the vector it starts from. ``step(key, state, cost_fn,
    params)``: one :func:`run_round` drawn from ``key`` (it replaces the state's own key for the
    round) with :func:`round_metrics`. ``counts``: ``done`` after ``patience`` rounds without a new
    best.
    """
    structure = config.structure()

    def start(key: jax.Array, x0: jax.Array, params: MemeticParams) -> MemeticState:
        state = init(key, x0, structure, params)
        return state.replace(population=state.population.at[0].set(_clip(x0, params)))

    def step(key, state: MemeticState, cost_fn, params: MemeticParams):
        state = run_round(state.replace(key=key), cost_fn, structure, params)
        return state, round_metrics(state)

    def counts(state: MemeticState) -> dict[str, jax.Array]:
        done = state.stale_rounds >= structure.patience
        return population_counts(state.round, done, state.n_evaluations, state.n_nan)

    return Optimizer(
        name="memetic",
        unit="round",
        batched=True,
        pop_size=structure.pop_size,
        default_hyper=config.params(),
        init=start,
        init_population=lambda key, pop, params: init_from_population(key, pop, structure, params),
        step=step,
        best=lambda state: (state.best, state.best_cost),
        counts=counts,
    )
