import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wormjax.optim import memetic as M

CFG = M.MemeticConfig(pop_size=16, local_steps=5, patience=100)


def sphere(pop):
    return jnp.sum((pop - 0.7) ** 2, axis=-1)


def test_shapes_and_ask_changes_at_most_max_changed():
    s = M.init(jax.random.key(0), jnp.full((10,), 1.0), CFG)
    assert s.population.shape == (16, 10) and s.cost.shape == (16,)
    assert float(jnp.max(jnp.abs(s.population / 1.0 - 1.0))) <= CFG.init_noise + 1e-6
    cand = M.ask(jax.random.key(1), s, CFG)
    changed = np.sum(np.asarray(cand != s.population), axis=1)
    assert changed.min() >= 1 and changed.max() <= CFG.max_changed
    assert float(jnp.max(jnp.abs(cand - s.population))) <= CFG.step_size + 1e-6
    assert float(cand.min()) >= CFG.lower and float(cand.max()) <= CFG.upper


def test_best_never_gets_worse_and_search_converges():
    rnd = jax.jit(lambda s: M.run_round(s, sphere, CFG))
    s = M.init(jax.random.key(0), jnp.full((10,), 1.8), CFG)
    costs = []
    for _ in range(30):
        s = rnd(s)
        costs.append(float(s.best_cost))
    assert all(b <= a for a, b in zip(costs, costs[1:]))
    assert costs[-1] < 0.05 * costs[0]
    assert float(sphere(s.best[None])[0]) == pytest.approx(costs[-1])
    assert int(s.round) == 30 and int(s.n_evaluations) == 30 * 16 * 6


def test_nan_costs_are_counted_and_never_best():
    def nan_for_large(pop):
        c = sphere(pop)
        return jnp.where(pop[:, 0] > 1.0, jnp.nan, c)

    s = M.init(jax.random.key(2), jnp.full((10,), 1.0), CFG)
    s = jax.jit(lambda s: M.run_round(s, nan_for_large, CFG))(s)
    assert int(s.n_nan) > 0
    assert np.isfinite(float(s.best_cost)) and float(s.best[0]) <= 1.0
    assert not np.any(np.isnan(np.asarray(s.cost)))


def test_same_key_same_result_other_key_differs():
    rnd = jax.jit(lambda s: M.run_round(s, sphere, CFG))
    a = rnd(M.init(jax.random.key(5), jnp.ones(10), CFG))
    b = rnd(M.init(jax.random.key(5), jnp.ones(10), CFG))
    c = rnd(M.init(jax.random.key(6), jnp.ones(10), CFG))
    np.testing.assert_array_equal(a.population, b.population)
    assert not np.array_equal(a.population, c.population)


def test_config_validation():
    with pytest.raises(ValueError, match="elite_fraction"):
        M.MemeticConfig(elite_fraction=0)
    with pytest.raises(ValueError, match="lower must be < upper"):
        M.MemeticConfig(lower=2, upper=1)


def test_structure_and_params_are_the_config_split():
    s = M.init(jax.random.key(3), jnp.ones(10), CFG)
    structure, params = CFG.structure(), CFG.params()
    a = jax.jit(lambda s: M.run_round(s, sphere, CFG))(s)
    b = jax.jit(lambda s, p: M.run_round(s, sphere, structure, p))(s, params)
    for name in ("population", "cost", "best", "best_cost", "step_size", "n_evaluations"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert structure.n_elite == CFG.n_elite == 3
    with pytest.raises(TypeError, match="needs its MemeticParams"):
        M.run_round(s, sphere, structure)


def test_run_round_is_local_search_then_finish_round():
    s = M.init(jax.random.key(4), jnp.ones(10), CFG)
    whole = jax.jit(lambda s: M.run_round(s, sphere, CFG))(s)
    parts = jax.jit(lambda s: M.finish_round(s, M.local_search(s, sphere, CFG), CFG))(s)
    whole, parts = (x.replace(key=jax.random.key_data(x.key)) for x in (whole, parts))
    jax.tree.map(np.testing.assert_array_equal, whole, parts)


def test_adapted_step_stays_within_params_bounds():
    cfg = M.MemeticConfig(pop_size=16, local_steps=3, adapt_step=True, min_step_size=0.01)
    s = M.init(jax.random.key(0), jnp.full((10,), 1.0), cfg)
    rnd = jax.jit(lambda s, p: M.run_round(s, sphere, cfg.structure(), p))
    params = cfg.params()
    for k in range(4):
        s = rnd(s, params.replace(step_size=0.05) if k >= 2 else params)
        assert cfg.min_step_size <= float(s.step_size) <= (0.05 if k >= 2 else 0.2) + 1e-7


_ROUND = jax.jit(lambda s, p: M.run_round(s, sphere, CFG.structure(), p))
"""A round of CFG's structure, its params traced (crossover_rate among them: no recompile)."""


def _four_rounds(params):
    """Four rounds of CFG's structure with ``params`` on the sphere from a fixed start (the golden
    run below)."""
    s = M.init(jax.random.key(11), jnp.linspace(0.2, 1.8, 10), CFG.structure(), params)
    for _ in range(4):
        s = _ROUND(s, params)
    return s


def test_paper_defaults_are_bit_for_bit_the_search_before_the_new_knobs():
    """Algorithm 2 as the paper has it: the new knobs' defaults (crossover_rate=0) leave the search
    the one recorded before they existed (at 4f5f4f8, jax 0.10.2 on the CPU: the population's
    SHA-256 and the best cost, exactly)."""
    import hashlib

    s = _four_rounds(CFG.params())
    digest = hashlib.sha256(np.asarray(s.population).tobytes()).hexdigest()[:16]
    assert float(s.best_cost).hex() == "0x1.7b8bf60000000p-1"
    assert digest == "55d17a6f5bcc8ac4"


def test_crossover_mixes_two_elites_entry_by_entry():
    cfg = M.MemeticConfig(pop_size=64, local_steps=1, elite_fraction=0.25, resample_noise=0.0)
    pop = jnp.tile(jnp.arange(64.0)[:, None] / 64.0, (1, 10))  # particle i: every entry i/64
    s = M.init_from_population(jax.random.key(0), pop, cfg).replace(cost=jnp.arange(64.0))
    elite_values = set(np.round(np.arange(16) / 64.0, 6))
    plain = M.resample(jax.random.key(1), s, cfg)
    rows = np.asarray(plain.population)[16:]
    assert all(len(set(r)) == 1 for r in rows)  # a copy of one elite
    mixed = M.resample(jax.random.key(1), s, cfg, cfg.params().replace(crossover_rate=0.5))
    rows = np.asarray(mixed.population)[16:]
    assert set(np.round(rows.ravel(), 6)) <= elite_values  # every entry from an elite
    assert sum(len(set(r)) > 1 for r in rows) > 40  # most copies have two parents
    np.testing.assert_array_equal(mixed.population[:16], s.population[:16])  # elites kept
    # the crossover's draws have a key of their own: rate 0 is the plain resampling, bit for bit
    zero = M.resample(jax.random.key(1), s, cfg, cfg.params().replace(crossover_rate=0.0))
    np.testing.assert_array_equal(zero.population, plain.population)


def test_crossover_search_converges_and_validates():
    s = _four_rounds(CFG.params().replace(crossover_rate=0.5))
    assert float(s.best_cost) < 0.5 * float(sphere(jnp.linspace(0.2, 1.8, 10)[None])[0])
    assert np.isfinite(np.asarray(s.population)).all()
    with pytest.raises(ValueError, match=r"crossover_rate must be in \[0, 1\]"):
        M.MemeticConfig(crossover_rate=1.5)


def test_paper_config_is_algorithm_2_with_the_authors_constants():
    """experiments/legacy_parking_paper.toml: every knob beyond the paper's at its default (off),
    the authors' constants, the memetic search alone, and the same task as legacy_parking.toml."""
    from pathlib import Path

    from wormjax.experiments.config import load_config

    root = Path(__file__).parent.parent / "experiments"
    paper = load_config(root / "legacy_parking_paper.toml")
    tuned = load_config(root / "legacy_parking.toml")
    assert paper.memetic.optimizer_config() == M.MemeticConfig(
        pop_size=256, local_steps=30, patience=200
    )
    assert paper.task == tuned.task and paper.optimizer.name == "memetic"
    assert paper.experiment.target_cost == tuned.experiment.target_cost == 0.0845
