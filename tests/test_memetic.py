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
