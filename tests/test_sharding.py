"""A memetic population split over 4 (forced host) CPU devices gives the one-device run's result
(`wormjax run`, which uses the collective-free SplitRound there, and SplitRound itself field by
field); so does a population evaluated by split_population."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent(
    """
    import json, sys
    import jax
    import numpy as np
    from wormjax.cli import main
    from wormjax.experiments.config import config_from_dict
    from wormjax.experiments.runner import _initial_state, build_task
    from wormjax.optim.sharding import population_mesh, shard_state

    out = sys.argv[1]
    assert len(jax.devices()) == 4, jax.devices()
    config = f"{out}/c.toml"
    open(config, "w").write(
        "[experiment]\\nseed = 3\\n[task]\\nnetwork = 'opt_1'\\n"
        "[memetic]\\npop_size = 16\\nmax_rounds = 3\\nlocal_steps = 2\\n"
        "[output]\\nplots = false\\nprogress = false\\n"
    )
    results = {}
    for d in (1, 4, 0):
        run = f"{out}/run{d}"
        assert main(["run", config, "--set", f"experiment.devices={d}", "--out", run]) == 0
        costs = [json.loads(line)["best_cost"] for line in open(f"{run}/metrics.jsonl")]
        results[d] = (np.load(f"{run}/best.npy").tolist(), costs)
    c = config_from_dict({"memetic": {"pop_size": 16}})
    state = shard_state(_initial_state(build_task(c), c), population_mesh(4))
    shards = [s.data.shape for s in state.population.addressable_shards]
    # split_population: a population's costs over 4 devices, 2 particles at a time on each
    from wormjax.optim.sharding import split_population
    task = build_task(c)
    pop = state.population
    whole = jax.jit(task.population_cost)(np.asarray(pop))
    cost_t = lambda p_t: task.population_cost(p_t.T)  # particles on the trailing axis
    split = jax.jit(split_population(cost_t, population_mesh(4), chunk=2))(np.asarray(pop).T)
    split_shards = [s.data.shape for s in split.addressable_shards]
    # SplitRound (the CPU's collective-free round) against run_round on one device, with the
    # adaptive, log-uniform step: every field of the state after each round, bit for bit
    from wormjax.optim import memetic
    from wormjax.optim.sharding import SplitRound
    c2 = config_from_dict({"experiment": {"seed": 4}, "memetic": {
        "pop_size": 16, "local_steps": 2, "adapt_step": True, "log_uniform_step": True}})
    mc = c2.memetic.optimizer_config()
    params = mc.params()
    one = _initial_state(task, c2)
    mesh = population_mesh(4)
    many = shard_state(one, mesh)
    split_round = SplitRound(task.population_cost, mc.structure(), mesh)
    split_round = split_round.compile(many.key, many, params)
    whole_round = jax.jit(lambda s: memetic.run_round(s, task.population_cost, mc))
    round_equal = []
    for _ in range(3):  # the round drawn from the state's own key, as run_round draws it
        one, (many, metrics) = whole_round(one), split_round(many.key, many, params)
        fields = [(getattr(one, f), getattr(many, f)) for f in one.__dataclass_fields__]
        round_equal.append(all(
            np.array_equal(np.asarray(jax.random.key_data(a) if f == "key" else a),
                           np.asarray(jax.random.key_data(b) if f == "key" else b))
            for f, (a, b) in zip(one.__dataclass_fields__, fields)))
    many_shards = [s.data.shape for s in many.population.addressable_shards]
    # the round XLA partitions itself (what GPUs and several hosts run), two rounds
    from wormjax.optim.sharding import memetic_shardings
    shardings = memetic_shardings(mesh)
    partitioned = jax.jit(lambda s: memetic.run_round(s, task.population_cost, mc),
                          in_shardings=(shardings,), out_shardings=shardings)
    ref, part = _initial_state(task, c2), shard_state(_initial_state(task, c2), mesh)
    for _ in range(2):
        ref, part = whole_round(ref), partitioned(part)
    partitioned_equal = bool(np.array_equal(np.asarray(ref.best), np.asarray(part.best))
                             and float(ref.best_cost) == float(part.best_cost))
    print(json.dumps({"results": {str(k): v for k, v in results.items()}, "shards": shards,
                      "split_equal": bool(np.array_equal(whole, split)),
                      "split_shards": split_shards, "round_equal": round_equal,
                      "accepted": int(one.accepted), "many_shards": many_shards,
                      "partitioned_equal": partitioned_equal,
                      "metrics_round": int(metrics["round"])}))
    """
)


def _on_host_devices(script: str, count: int, tmp_path) -> dict:
    """``script`` run in a fresh Python with ``count`` forced host (CPU) devices and ``tmp_path``
    as its argument: its last stdout line, parsed as JSON."""
    env = dict(os.environ, XLA_FLAGS=f"--xla_force_host_platform_device_count={count}")
    done = subprocess.run(
        [sys.executable, "-c", script, str(tmp_path)],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_population_split_over_four_devices_equals_one_device(tmp_path):
    out = _on_host_devices(SCRIPT, 4, tmp_path)
    assert out["shards"] == [[4, 50]] * 4  # 16 particles of 50 weights, 4 on each device
    one, four, every = (out["results"][k] for k in ("1", "4", "0"))
    assert one == four == every  # best vector and every round's best cost, bit for bit
    assert out["split_equal"] and out["split_shards"] == [[4]] * 4  # costs stay split
    # the collective-free round (what `wormjax run` uses on CPU devices) equals one device's
    assert out["round_equal"] == [True] * 3 and out["accepted"] > 0
    assert out["many_shards"] == [[4, 50]] * 4  # and leaves the population split
    assert out["partitioned_equal"]  # so does the XLA-partitioned round
    assert out["metrics_round"] == 3


def test_devices_must_split_the_population(tmp_path):
    import pytest

    from wormjax.experiments.config import ConfigError, config_from_dict

    with pytest.raises(ConfigError, match="experiment.devices"):
        config_from_dict({"experiment": {"devices": 3}, "memetic": {"pop_size": 16}})
    with pytest.raises(ConfigError, match="experiment.devices"):
        config_from_dict({"experiment": {"devices": -1}})


def test_split_population_in_chunks_on_one_device():
    import jax
    import jax.numpy as jnp
    import numpy as np
    import pytest

    from wormjax.optim.sharding import split_population

    def fn(w, v):  # particles on the last axis; pytree output
        return {"sum": jnp.sum(w * v[None], axis=0), "w2": w * 2.0}

    w = jnp.arange(24.0).reshape(3, 8)
    v = jnp.linspace(0.0, 1.0, 8)
    whole = fn(w, v)
    chunked = jax.jit(split_population(fn, None, chunk=2))(w, v)
    for k in whole:
        np.testing.assert_array_equal(np.asarray(whole[k]), np.asarray(chunked[k]))
    with pytest.raises(ValueError, match="chunks of 3"):
        split_population(fn, None, chunk=3)(w, v)


def test_wormjax_run_makes_the_host_devices_a_config_asks_for(tmp_path):
    """`experiment.devices = 2` on a CPU with no device count in XLA_FLAGS: the CLI asks XLA for
    2 host devices before JAX starts, and the run equals the one-device run (in this process)."""
    from wormjax.cli import main

    config = tmp_path / "c.toml"
    config.write_text(
        "[experiment]\nseed = 1\n[task]\nnetwork = 'opt_1'\n"
        "[memetic]\npop_size = 8\nmax_rounds = 2\nlocal_steps = 2\n"
        "[output]\nplots = false\nprogress = false\n"
    )
    flags = " ".join(f for f in os.environ.get("XLA_FLAGS", "").split() if "device_count" not in f)
    two, one = tmp_path / "two", tmp_path / "one"
    done = subprocess.run(
        [sys.executable, "-m", "wormjax", "run", str(config), "--out", str(two)]
        + ["--set", "experiment.devices=2"],
        env=dict(os.environ, XLA_FLAGS=flags),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert main(["run", str(config), "--out", str(one)]) == 0

    def read(run):
        costs = [json.loads(line)["best_cost"] for line in open(run / "metrics.jsonl")]
        env = json.loads((run / "environment.json").read_text())
        return env["device_count"], (run / "best.npy").read_bytes(), costs

    (n_two, *result_two), (_, *result_one) = read(two), read(one)
    assert n_two == 2 and result_two == result_one


EVOSAX_CONFIG = """[experiment]
seed = 5
[optimizer]
name = 'memetic+evosax.SNES'
[task]
network = 'opt_1'
init = 'random'
[memetic]
pop_size = 8
max_rounds = 1
local_steps = 2
[evosax]
pop_size = 8
max_rounds = 4
[output]
plots = false
progress = false
"""
EVOSAX_SCRIPT = textwrap.dedent(
    """
    import json, sys
    import jax
    import numpy as np
    from wormjax.cli import main

    out = sys.argv[1]
    assert len(jax.devices()) == 2, jax.devices()
    config = f"{out}/c.toml"  # EVOSAX_CONFIG, written by the test
    results = {}
    for d in (1, 2):
        run = f"{out}/run{d}"
        assert main(["run", config, "--set", f"experiment.devices={d}", "--out", run]) == 0
        rows = [json.loads(line) for line in open(f"{run}/metrics.jsonl")]
        results[d] = (np.load(f"{run}/best.npy").tolist(),
                      [(r.get("stage"), r["best_cost"], r.get("mean_cost")) for r in rows])
    print(json.dumps({str(k): v for k, v in results.items()}))
    """
)


def test_an_evosax_stage_split_over_two_devices_equals_one_device(tmp_path):
    """`memetic+evosax.SNES` with `experiment.devices = 2` (forced host devices; the SNES stage
    through SplitStep: ask and tell on one device, the population's costs on both) gives the
    one-device run: the best vector and every step's best and mean cost, bit for bit."""
    import pytest

    pytest.importorskip("evosax")
    (tmp_path / "c.toml").write_text(EVOSAX_CONFIG)
    out = _on_host_devices(EVOSAX_SCRIPT, 2, tmp_path)
    one, two = out["1"], out["2"]
    stages = [s for s, _, _ in one[1]]
    assert stages.count(1) == 4 and stages.count(0) >= 1  # the SNES stage ran its 4 steps
    assert one == two


def test_an_evosax_population_must_split_over_the_devices():
    import pytest

    from wormjax.experiments.config import ConfigError, config_from_dict

    with pytest.raises(ConfigError, match="'evosax.pop_size' 10 does not split"):
        config_from_dict(
            {
                "experiment": {"devices": 4},
                "optimizer": {"name": "memetic+evosax.SNES"},
                "memetic": {"pop_size": 16},
                "evosax": {"pop_size": 10},
            }
        )
