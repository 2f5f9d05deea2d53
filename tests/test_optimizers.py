"""The optimiser interface (wormjax.optim.base.Optimizer): memetic, gradient and evosax strategies
lower a quadratic through init/step/best, have the documented shapes, take hyper-parameters as
traced arguments (no recompile when they change), and run from a config with checkpoints and a
SIGKILL-safe resume."""

import dataclasses
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from test_experiments import CONFIG, assert_same_result, run_killed_after_checkpoint

from wormjax.experiments.config import ConfigError, load_config
from wormjax.optim import GradientConfig, MemeticConfig, memetic
from wormjax.optim.evosax_adapter import EvosaxConfig
from wormjax.optim.registry import make_optimizer, stage_names

DIM = 6
TARGET = 0.7


def population_cost(pop):
    return jnp.sum((pop - TARGET) ** 2, axis=-1)


def vector_cost(x):
    return jnp.sum((x - TARGET) ** 2)


CONFIGS = {
    "memetic": MemeticConfig(pop_size=8, local_steps=2, patience=1000),
    "gradient": GradientConfig(learning_rate=0.05),
    "evosax.CMA_ES": EvosaxConfig(pop_size=8, std_init=0.3),
    "evosax.SimpleGA": EvosaxConfig(pop_size=8, std_init=0.1),
}


def build(name):
    if name.startswith("evosax."):
        pytest.importorskip("evosax")
    opt = make_optimizer(name, CONFIGS[name], DIM, jnp.float32)
    return opt, population_cost if opt.batched else vector_cost


@pytest.mark.parametrize("name", list(CONFIGS))
def test_each_optimizer_lowers_a_quadratic(name):
    opt, cost_fn = build(name)
    x0 = jnp.full((DIM,), 1.6)
    key_init, key = jax.random.split(jax.random.key(0))
    state = opt.init(key_init, x0, opt.default_hyper)
    step = jax.jit(lambda k, s, h: opt.step(k, s, cost_fn, h))
    costs = []
    for key_step in jax.random.split(key, 25):
        state, metrics = step(key_step, state, opt.default_hyper)
        costs.append(float(metrics["best_cost"]))
    x, cost = opt.best(state)
    assert all(b <= a for a, b in zip(costs, costs[1:]))  # the best never gets worse
    assert float(cost) == costs[-1] < 0.3 * float(vector_cost(x0))
    assert float(vector_cost(x)) == pytest.approx(float(cost), rel=1e-6)
    counts = opt.counts(state)
    assert int(counts["steps"]) == 25 and not bool(counts["done"])


@pytest.mark.parametrize("name", list(CONFIGS))
def test_shapes_of_init_and_step(name):
    opt, cost_fn = build(name)
    key, x0 = jax.random.key(0), jnp.ones((DIM,))
    state = jax.eval_shape(opt.init, key, x0, opt.default_hyper)
    new, metrics = jax.eval_shape(
        lambda k, s, h: opt.step(k, s, cost_fn, h), key, state, opt.default_hyper
    )
    assert jax.tree.structure(new) == jax.tree.structure(state)
    assert all(a.shape == b.shape for a, b in zip(jax.tree.leaves(new), jax.tree.leaves(state)))
    assert {"best_cost", opt.unit} <= set(metrics)
    assert all(m.shape == () for m in metrics.values())
    x, cost = jax.eval_shape(opt.best, state)
    assert x.shape == (DIM,) and cost.shape == ()


@pytest.mark.parametrize("name", ["memetic", "evosax.CMA_ES"])
def test_same_key_same_step_other_key_differs(name):
    opt, cost_fn = build(name)
    state = opt.init(jax.random.key(1), jnp.ones((DIM,)), opt.default_hyper)
    step = jax.jit(lambda k, s, h: opt.step(k, s, cost_fn, h))
    a, b, c = (step(jax.random.key(k), state, opt.default_hyper)[0] for k in (5, 5, 6))
    assert jax.tree.all(jax.tree.map(lambda u, v: bool(jnp.array_equal(u, v)), a, b))
    assert not np.array_equal(opt.best(a)[0], opt.best(c)[0])


def _traced_step(opt, cost_fn):
    """A jitted step and a list that grows by one each time it is traced."""
    traces = []

    def step(key, state, hyper):
        traces.append(1)  # runs only while tracing
        return opt.step(key, state, cost_fn, hyper)

    return jax.jit(step), traces


def test_memetic_step_size_changes_without_recompiling():
    opt, cost_fn = build("memetic")
    step, traces = _traced_step(opt, cost_fn)
    state = opt.init(jax.random.key(0), jnp.ones((DIM,)), opt.default_hyper)
    for k, step_size in enumerate([0.2, 0.05, 0.01]):
        hyper = opt.default_hyper.replace(step_size=step_size)
        state, metrics = step(jax.random.key(k), state, hyper)
        assert float(metrics["step_size"]) == pytest.approx(step_size)
    assert len(traces) == 1
    # proposals at the new step size move no entry by more than it
    moved = memetic.ask(jax.random.key(9), state, CONFIGS["memetic"].structure(), hyper)
    assert 0 < float(jnp.max(jnp.abs(moved - state.population))) <= 0.01 + 1e-6


def test_gradient_learning_rate_changes_without_recompiling():
    opt, cost_fn = build("gradient")
    step, traces = _traced_step(opt, cost_fn)
    x0 = jnp.full((DIM,), 1.6)
    moves = []
    state = opt.init(jax.random.key(0), x0, opt.default_hyper)
    for lr in (0.1, 0.01, 0.001):
        before = state.x
        state, _ = step(jax.random.key(0), state, opt.default_hyper.replace(learning_rate=lr))
        moves.append(float(jnp.max(jnp.abs(state.x - before))))
        assert float(state.opt_state.hyperparams["learning_rate"]) == pytest.approx(lr)
    assert len(traces) == 1
    assert moves[0] > moves[1] > moves[2]  # Adam moves each entry by about the learning rate


def test_names_and_stages():
    assert stage_names("memetic+gradient") == ("memetic", "gradient")
    with pytest.raises(ValueError, match=r"unknown optimizer 'annealing'; choose one of memetic"):
        stage_names("annealing")
    with pytest.raises(ValueError, match=r"unknown optimizer 'evosax.NoSuch'"):
        stage_names("memetic+evosax.NoSuch")


def test_config_optimizer_name_and_the_old_mode_key():
    paper = CONFIG.with_name("legacy_parking_paper.toml")  # names no optimizer.name
    c = load_config(paper, ["experiment.mode=memetic+gradient"])
    assert c.optimizer.name == "memetic+gradient"
    with pytest.raises(ConfigError, match=r"'experiment.mode' is 'gradient' but 'optimizer.name'"):
        load_config(CONFIG, ["experiment.mode=gradient", "optimizer.name=memetic"])
    with pytest.raises(ConfigError, match=r"'evosax.pop_sise'. Did you mean 'evosax.pop_size'"):
        load_config(CONFIG, ["evosax.pop_sise=8"])
    with pytest.raises(ConfigError, match=r"'experiment.max_rounds' must be >= 0"):
        load_config(CONFIG, ["experiment.max_rounds=-1"])


EVOSAX_RUN = [
    "optimizer.name=evosax.CMA_ES",
    "experiment.max_rounds=3",
    "evosax.pop_size=16",
    "checkpoint.every_rounds=1",
    "output.plots=false",
    "output.progress=false",
]


def _run(sets, out):
    from wormjax.experiments.runner import make_run_dir, run_experiment

    config = load_config(CONFIG, sets)
    return run_experiment(config, make_run_dir(config, out))


def test_evosax_run_checkpoints_and_resumes_after_sigkill(tmp_path):
    pytest.importorskip("evosax")
    from wormjax.experiments.runner import resume_experiment

    full = tmp_path / "full"
    result = _run(EVOSAX_RUN, full)
    rows = [json.loads(x) for x in (full / "metrics.jsonl").read_text().splitlines()]
    assert [r["round"] for r in rows] == [1, 2, 3] and rows[0]["phase"] == "evosax.CMA_ES"
    assert {"best_cost", "mean_cost", "evaluations", "evals_per_s", "nan_costs"} <= set(rows[0])
    assert sorted(p.name for p in (full / "checkpoints").iterdir()) == ["1", "2", "3"]
    summary = json.loads((full / "summary.json").read_text())
    assert summary["optimizer"] == "evosax.CMA_ES" and summary["rounds"] == 3
    assert summary["evaluations"] == 48 and result.best_cost == rows[-1]["best_cost"]
    killed = tmp_path / "killed"
    run_killed_after_checkpoint(killed, EVOSAX_RUN, 1)
    with pytest.warns(UserWarning, match="incomplete checkpoint set aside"):
        resume_experiment(killed)
    assert_same_result(killed, full)


def test_memetic_then_gradient_is_two_stages_with_max_rounds(tmp_path):
    out = tmp_path / "two"
    sets = [
        "optimizer.name=memetic+gradient",
        "experiment.max_rounds=2",
        "memetic.pop_size=8",
        "memetic.local_steps=1",
        "gradient.truncate_steps=500",
        "output.plots=false",
        "output.progress=false",
    ]
    _run(sets, out)
    rows = [json.loads(x) for x in (out / "metrics.jsonl").read_text().splitlines()]
    assert [(r["phase"], r.get("round", r.get("step"))) for r in rows] == [
        ("memetic", 1),
        ("memetic", 2),
        ("gradient", 1),
        ("gradient", 2),
    ]
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["rounds"], summary["gradient_steps"]) == (2, 2)
    assert summary["evaluations"] == 2 * 8 * 2
    assert dataclasses.is_dataclass(load_config(out / "config.toml").optimizer)


@pytest.mark.parametrize("name", list(CONFIGS))
def test_a_second_step_does_not_recompile(name):
    opt, cost_fn = build(name)
    step, traces = _traced_step(opt, cost_fn)
    state = opt.init(jax.random.key(0), jnp.full((DIM,), 1.6), opt.default_hyper)  # weak input
    for k in range(3):
        state, _ = step(jax.random.key(k), state, opt.default_hyper)
    assert len(traces) == 1


def test_a_missing_evosax_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "evosax.algorithms", None)  # import fails
    with pytest.raises(ValueError, match=r"needs evosax: pip install 'wormjax\[evosax\]'"):
        stage_names("evosax.CMA_ES")
    with pytest.raises(ValueError, match=r"evosax.<Strategy> \(needs pip install"):
        stage_names("annealing")
    assert stage_names("memetic") == ("memetic",)
