"""The cart-pole task (wormjax.tasks.cartpole): registry entry, MJX env, controller, cost, the
committed result and the config. One module-scoped task, so each rollout compiles once."""

from __future__ import annotations

import functools
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wormjax import registry
from wormjax.experiments.config import ConfigError, load_config
from wormjax.tasks.base import EvalOptions, Evaluates, Task, load_params_vector
from wormjax.tasks.cartpole import env as cp
from wormjax.tasks.cartpole.controller import SENSORS, cartpole_sensors
from wormjax.tasks.cartpole.report import weight_noise
from wormjax.tasks.cartpole.spec import CartpoleConfig
from wormjax.tasks.cartpole.task import CartpoleTask, training_angles, wilson_interval

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "experiments" / "cartpole.toml"
RESULT = ROOT / "experiments" / "results" / "cartpole"
DEV_SEED = 5
"""Seed of the few start states tried here (not the held-out evaluation's)."""


@pytest.fixture(scope="module")
def task() -> CartpoleTask:
    return CartpoleTask.build(scenes=2, seed=0, ticks=30)


@pytest.fixture(scope="module")
def free_fall(task):
    """A jitted ``(start angle, force N) -> per-tick (obs, failed), final state`` of 200 ticks of
    constant force."""

    @jax.jit
    def run(angle, force):
        def tick(s, _):
            s = cp.step(task.env, s, jnp.full((1,), force))
            return s, (s.obs, s.failed)

        return jax.lax.scan(tick, cp.reset_angle(task.env, angle), None, 200)

    return run


def test_registry_lists_cartpole():
    assert "cartpole" in registry.names()
    spec = registry.get("cartpole")
    assert spec.config is CartpoleConfig and spec.default_config().kind == "cartpole"
    built = registry.load("cartpole")
    assert isinstance(built, Task) and isinstance(built, Evaluates)


def test_reset_and_step_shapes(task):
    key = jax.random.key(0)
    state = jax.eval_shape(functools.partial(cp.reset, task.env), key)
    assert state.obs.shape == (cp.OBS_SIZE,) and state.obs.dtype == jnp.float32
    assert state.failed.shape == () and state.failed.dtype == jnp.bool_
    after = jax.eval_shape(
        functools.partial(cp.step, task.env), state, jax.ShapeDtypeStruct((1,), jnp.float32)
    )
    assert jax.tree.map(lambda a: (a.shape, a.dtype), after) == jax.tree.map(
        lambda a: (a.shape, a.dtype), state
    )


def test_observations_by_name():
    assert cp.obs_index("angle_rad") == 2 and cp.obs_index(("x_m", "x_dot_mps")) == slice(0, 2)
    with pytest.raises(KeyError, match="observations: x_m"):
        cp.obs_index("theta")
    obs = jnp.array([0.5, -1.0, 0.1, 0.0])
    parts = dict(zip(SENSORS, np.asarray(cartpole_sensors(obs)), strict=True))
    assert parts["x+"] == 0.5 and parts["x-"] == 0 and parts["x_dot-"] == 1.0
    assert parts["angle+"] == pytest.approx(0.1) and parts["angle_dot+"] == 0


def test_reset_is_deterministic_for_a_key(task):
    reset = jax.jit(functools.partial(cp.reset, task.env))
    a, b = reset(jax.random.key(3)), reset(jax.random.key(3))
    assert jax.tree.all(jax.tree.map(lambda u, v: bool(jnp.array_equal(u, v)), a, b))
    c = reset(jax.random.key(4))
    angles = [float(s.obs[cp.obs_index("angle_rad")]) for s in (a, c)]
    assert angles[0] != angles[1] and all(abs(v) <= cp.START_ANGLE_RAD for v in angles)
    assert not bool(a.failed) and int(a.t) == 0


def test_step_is_deterministic(free_fall):
    first, second = free_fall(0.05, 1.0), free_fall(0.05, 1.0)
    np.testing.assert_array_equal(np.asarray(first[1][0]), np.asarray(second[1][0]))
    assert bool(jnp.array_equal(first[0].data.qpos, second[0].data.qpos))


def test_a_pole_left_alone_falls(free_fall):
    final, (obs, failed) = free_fall(0.05, 0.0)
    angle = np.asarray(obs[:, cp.obs_index("angle_rad")])
    failed = np.asarray(failed)
    assert bool(final.failed) and failed[-1] and 0 < int(final.ticks_balanced) < 200
    first = int(np.argmax(failed))
    assert int(final.ticks_balanced) == first  # ticks before the failing one
    assert abs(angle[first]) >= cp.ANGLE_LIMIT_RAD > abs(angle[first - 1])
    assert np.all(failed[first:]) and np.all(angle[first:] == angle[first])  # frozen once failed
    assert int(final.t) == 200


def test_pushing_moves_the_cart_right_and_tips_the_pole_back(free_fall):
    _, (obs, _) = free_fall(0.0, 5.0)
    assert float(obs[10, cp.obs_index("x_dot_mps")]) > 0
    assert float(obs[10, cp.obs_index("angle_rad")]) < 0  # the tip lags behind the cart


def test_training_angles_are_mirrored_and_cover_the_extremes():
    a = np.asarray(training_angles(8, 0, 0.2))
    assert a.shape == (8,) and np.allclose(a[0::2], -a[1::2])
    assert a[0] == pytest.approx(0.2) and np.all(np.abs(a) <= 0.2 + 1e-7)
    assert not np.array_equal(a, np.asarray(training_angles(8, 1, 0.2)))
    assert training_angles(3, 0, 0.2).shape == (3,)


def test_population_cost(task):
    x0 = task.initial_vector()
    assert task.dim == 16 and x0.shape == (16,) and task.dtype == jnp.float32
    pop = jnp.stack([x0, 0.5 * x0, x0.at[0].set(jnp.nan)])
    cost = np.asarray(jax.jit(task.population_cost)(pop))
    assert cost.shape == (3,) and np.all(np.isfinite(cost[:2])) and cost[2] == np.inf
    assert np.all(cost[:2] >= 0) and cost[0] != cost[1]


def test_to_circuit_writes_the_weights(task):
    x = np.linspace(0.1, 1.6, task.dim).astype(np.float32)
    circuit = task.to_circuit(x)
    assert circuit.n_neurons == 14 and circuit.n_synapses == 16
    assert sorted(s.w for s in circuit.synapses) == pytest.approx(sorted(x.tolist()))


def test_wilson_interval():
    lo, hi = wilson_interval(100, 100)
    assert hi == 1.0 and lo == pytest.approx(0.963, abs=1e-3)
    lo, hi = wilson_interval(95, 100)
    assert lo == pytest.approx(0.888, abs=1e-3) and hi == pytest.approx(0.978, abs=1e-3)
    with pytest.raises(ValueError, match="n must be"):
        wilson_interval(0, 0)


def test_committed_result_balances(task):
    """On MuJoCo's C engine (CPU tests use it; tests/test_mujoco_engine.py checks it follows MJX)."""
    x = load_params_vector(RESULT)
    assert x.shape == (task.dim,) and x.dtype == np.float32
    result = task.evaluate(x, 4, DEV_SEED, EvalOptions(simulator="mujoco"))
    assert result["success_rate"] == 1.0 and result["mean_ticks_balanced"] == cp.SUCCESS_TICKS
    assert result["scenes"] == 4 and result["seed"] == DEV_SEED and len(result["success_ci95"]) == 2
    assert result["max_abs_x_m_success"] < cp.X_LIMIT_M / 2
    for angle in (cp.START_ANGLE_RAD, -cp.START_ANGLE_RAD):  # the hardest starts
        traj, metrics = task.episode(x, angle, "mujoco")
        assert not metrics["failed"] and metrics["ticks_balanced"] == cp.SUCCESS_TICKS
        after_catch = np.abs(traj["obs"][200:, cp.obs_index("angle_rad")])
        assert after_catch.max() < cp.ANGLE_LIMIT_RAD / 2  # far from the edge once caught


def test_weight_noise_and_figures(task, tmp_path):
    x = load_params_vector(RESULT)
    out = weight_noise(task, x, 0.001, draws=2, scenes=4, seed=DEV_SEED, simulator="mujoco")
    assert out["success_rate"] == 1.0 and out["noisy_success_min"] == 1.0
    assert len(out["noisy_success_rates"]) == 2 and out["noisy_lost_scenes"] == 0
    paths = task.render(x, DEV_SEED, tmp_path, EvalOptions(simulator="mujoco"))
    assert [p.name for p in paths] == ["episode.png", "commands.png"]
    assert all(p.stat().st_size > 0 for p in paths)
    with pytest.raises(ValueError, match="mjx"):
        task.evaluate(x, 1, 0, EvalOptions(simulator="brax"))


def test_config_loads():
    config = load_config(CONFIG)
    assert isinstance(config.task, CartpoleConfig)
    assert config.task.kind == "cartpole" and config.task.scenes >= 1
    built = registry.load(config.task, config.experiment.seed)
    assert built.ticks == config.task.ticks and built.start_angles.shape == (config.task.scenes,)


def test_config_errors_name_the_key():
    with pytest.raises(ConfigError, match=r"unknown config key 'task.scnes'.*'task.scenes'"):
        load_config(CONFIG, ["task.scnes=3"])
    with pytest.raises(ConfigError, match="task.start_angle_rad"):
        load_config(CONFIG, ["task.start_angle_rad=0.3"])
    with pytest.raises(ConfigError, match="task.scenes"):
        load_config(CONFIG, ["task.scenes=0"])
    with pytest.raises(ValueError, match="start_angle_rad"):
        cp.make_env(0.25)
