"""The legacy parking closed loop in one Pallas kernel (through Pallas' interpreter on the CPU)
against the XLA path (park_rollout), and the task's rollout switch."""

from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wormjax.circuit import compile_circuit
from wormjax.data import authors_file, robot_trace_path
from wormjax.dynamics import Solver
from wormjax.experiments.config import ConfigError, load_config
from wormjax.io import read_bnn
from wormjax.tasks.legacy_parking import bind_park, park_rollout, park_schedule, read_trace
from wormjax.tasks.legacy_parking.config import LegacyParkingConfig
from wormjax.tasks.legacy_parking.fused import (
    park_fused_costs,
    park_tables,
    resolve_rollout,
)
from wormjax.tasks.legacy_parking.task import LegacyParkingTask

CONFIG = Path(__file__).parent.parent / "experiments" / "legacy_parking.toml"
TICKS = 320  # past the sync at step 12, the pulse, the first commands and the points at 0, 100, 300
BATCH = 70  # not a multiple of the block: the padding is cut off
LIMIT = 1e-5  # issue 20: the same costs as the XLA path within 1e-5 relative


@pytest.fixture(scope="module")
def trace():
    return read_trace(robot_trace_path())


@pytest.fixture(scope="module")
def short(trace):
    return park_schedule(trace, TICKS)


def network(name):
    return compile_circuit(bind_park(read_bnn(authors_file(f"{name}.bnn"))))


def random_weights(structure, params, batch, seed=0):
    """``batch`` particles of the legacy search's start: every weight uniform in [0, 2]."""
    k_w, k_g = jax.random.split(jax.random.key(seed))
    w = jax.random.uniform(k_w, (structure.n_synapses, batch), maxval=2.0)
    g = jax.random.uniform(k_g, (structure.n_gap_junctions, batch), maxval=2.0)
    return w, g


_COMPILED = {}


def both_costs(structure, params, w, g, schedule, solver=Solver(), block=32):
    """(XLA costs, fused costs) of the weights ``w``, ``g`` (traced; the rest constants)."""
    key = (structure, id(schedule), solver, block, w.shape)
    if key not in _COMPILED:

        def q(w, g):
            return type(params)(**{**params.__dict__, "w": w, "gap_w": g})

        _COMPILED[key] = (
            jax.jit(lambda w, g: park_rollout(structure, q(w, g), schedule, solver=solver)[0]),
            jax.jit(
                lambda w, g: park_fused_costs(
                    structure, q(w, g), schedule, solver=solver, block=block, interpret=True
                )
            ),
        )
    xla, fused = _COMPILED[key]
    return np.asarray(xla(w, g), np.float64), np.asarray(fused(w, g), np.float64)


def rel_diff(a, b):
    return np.abs(a - b) / np.abs(b)


@pytest.mark.parametrize("name", ["opt_1", "npark"])
def test_fused_loop_gives_the_xla_costs(name, short):
    st, p = network(name)
    w, g = random_weights(st, p, BATCH, seed=1)
    w, g = w.at[:, 0].set(p.w), g.at[:, 0].set(p.gap_w)  # particle 0: the authors' own weights
    xla, fused = both_costs(st, p, w, g, short)
    assert fused.shape == xla.shape == (BATCH,)
    assert np.all(np.isfinite(xla)) and np.ptp(xla) > 1e-3  # the particles differ
    assert rel_diff(fused, xla).max() <= LIMIT


def test_fused_loop_unfolds_and_per_neuron_sigmoids(short):
    st, p = network("opt_1")
    w, g = random_weights(st, p, 16, seed=2)
    solver = Solver(unfolds=2, sigmoid="per_neuron")
    xla, fused = both_costs(st, p, w, g, park_schedule(read_trace(robot_trace_path()), 120), solver)
    assert rel_diff(fused, xla).max() <= LIMIT


def test_fused_loop_can_fail(short):
    """A wrong kernel input must show: 1 % other weights give other costs than the XLA path's."""
    st, p = network("opt_1")
    w, g = random_weights(st, p, BATCH, seed=1)
    w, g = w.at[:, 0].set(p.w), g.at[:, 0].set(p.gap_w)
    xla, _ = both_costs(st, p, w, g, short)  # the compiled functions of the test above, cached
    _, shifted = both_costs(st, p, w * 1.01, g, short)
    assert rel_diff(shifted, xla).max() > 1e-3


def test_tables_encode_the_schedule(short):
    t = park_tables(short)
    n = short.n_steps
    assert t.n_steps == n and t.code.shape[0] == 512 and t.pulse_mv.dtype == np.float32
    code = t.code[:n].astype(np.int64)
    sync_slot = (code & 7) - 1
    np.testing.assert_array_equal(sync_slot, np.where(short.sync, short.sync_slot, -1))
    np.testing.assert_array_equal(((code >> 3) & 7) - 1, short.apply_v_slot)
    np.testing.assert_array_equal(((code >> 6) & 7) - 1, short.apply_w_slot)
    np.testing.assert_array_equal((code >> 9) & 1, short.point >= 0)
    np.testing.assert_array_equal(t.pulse_mv[:n], short.pulse_mv)
    scored = np.flatnonzero(short.point >= 0)
    np.testing.assert_array_equal(t.point_x_m[scored], short.point_xy_m[:3, 0].astype(np.float32))


def test_fused_loop_refuses_what_it_cannot_compile(short):
    st, p = network("opt_1")
    with pytest.raises(ValueError, match="semi_implicit"):
        park_fused_costs(st, p, short, solver=Solver("euler"), interpret=True)
    with pytest.raises(ValueError, match="power of 2"):
        park_fused_costs(st, p, short, block=48, interpret=True)
    traced = jax.jit(lambda s: park_fused_costs(st, p, s, interpret=True))
    with pytest.raises(ValueError, match="schedule must be concrete"):
        traced(short)


def test_rollout_switch_on_the_cpu(trace):
    st, _ = network("opt_1")
    assert resolve_rollout("auto", st)[0] == "xla"  # the tests run on the CPU
    assert "cpu" in resolve_rollout("auto", st)[1]
    assert resolve_rollout("xla", st)[0] == "xla"
    assert resolve_rollout("pallas_fused", st)[0] == "pallas_fused"
    with pytest.raises(ValueError, match="'task.rollout' is 'triton'"):
        resolve_rollout("triton", st)
    bad = LegacyParkingConfig(rollout="triton").problems()
    assert bad == [("rollout", "is 'triton'; choose one of auto, xla, pallas_fused")]
    assert LegacyParkingConfig(ticks=-1).problems()[0][0] == "ticks"


def test_task_population_cost_through_the_kernel(trace):
    circuit = read_bnn(authors_file("opt_1.bnn"))
    xla = LegacyParkingTask.build(circuit, trace, rollout="xla", ticks=TICKS)
    fused = LegacyParkingTask.build(circuit, trace, rollout="pallas_fused", ticks=TICKS)
    assert (xla.rollout, fused.rollout) == ("xla", "pallas_fused")
    assert xla.schedule.n_steps == TICKS
    population = jax.random.uniform(jax.random.key(4), (12, xla.dim), maxval=2.0)
    population = population.at[0].set(xla.initial_vector())
    a = np.asarray(jax.jit(xla.population_cost)(population))
    b = np.asarray(jax.jit(fused.population_cost)(population))
    assert b.dtype == a.dtype and rel_diff(b, a).max() <= LIMIT


def test_config_rollout_key_is_validated():
    assert load_config(CONFIG).task.rollout == "auto"
    with pytest.raises(ConfigError, match=r"'task.rollout' is 'gpu'; choose one of auto, xla"):
        load_config(CONFIG, ["task.rollout=gpu"])


def test_pallas_fused_runs_on_one_device(trace):
    from wormjax.experiments.building import placed_rollout

    circuit = read_bnn(authors_file("opt_1.bnn"))
    task = LegacyParkingTask.build(circuit, trace, rollout="pallas_fused", ticks=20)
    asked = load_config(CONFIG, ["task.rollout=pallas_fused", "experiment.devices=2"])
    with pytest.raises(ConfigError, match="'pallas_fused', which runs on one device"):
        placed_rollout(task, asked)
    auto = load_config(CONFIG, ["experiment.devices=2"])
    assert placed_rollout(task, auto).rollout == "xla"
    assert placed_rollout(task, load_config(CONFIG)).rollout == "pallas_fused"


@pytest.mark.slow
def test_fused_loop_whole_trace_opt_1_npark_and_4096_random(trace):
    """Issue 20's cases over the whole 2,200 ticks: the authors' opt_1 and npark (their costs
    0.0844822377 and 0.087085478) and 4,096 random particles on the opt_1 topology."""
    schedule = park_schedule(trace)
    for name, authors in (("opt_1", 0.0844822377), ("npark", 0.087085478)):
        st, p = network(name)
        xla, fused = both_costs(st, p, p.w, p.gap_w, schedule)
        assert rel_diff(fused, xla).max() <= LIMIT
        np.testing.assert_allclose(fused, authors, rtol=1e-4)
    st, p = network("opt_1")
    w, g = random_weights(st, p, 4096)
    xla, fused = both_costs(st, p, w, g, schedule, block=128)
    assert rel_diff(fused, xla).max() <= LIMIT
    assert jnp.all(jnp.isfinite(jnp.asarray(fused)))


def test_wormjax_run_through_the_kernel_records_it(tmp_path, trace):
    """``wormjax run`` with ``task.rollout = "pallas_fused"`` (the interpreter, 120 ticks): the
    run folder says so, and its best cost is the XLA path's cost of its best vector."""
    import json
    import subprocess
    import sys

    out = tmp_path / "run"
    sets = [
        "optimizer.name=memetic",  # one stage (the default chains SNES, whose 120-tick cost reaches 0)
        "task.rollout=pallas_fused",
        "task.ticks=120",
        "memetic.pop_size=8",
        "memetic.local_steps=1",
        "memetic.max_rounds=1",
        "output.plots=false",
        "output.progress=false",
        "experiment.max_seconds=0",
        "experiment.target_cost=-1",
    ]
    args = [sys.executable, "-m", "wormjax", "run", str(CONFIG), "--out", str(out)]
    r = subprocess.run(
        args + [x for s in sets for x in ("--set", s)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    env = json.loads((out / "environment.json").read_text())
    assert (
        env["rollout"] == "pallas_fused"
        and env["rollout_reason"] == "task.rollout = 'pallas_fused'"
    )
    best = json.loads((out / "summary.json").read_text())["best_cost"]
    xla = LegacyParkingTask.build(read_bnn(authors_file("opt_1.bnn")), trace, "xla", ticks=120)
    again = float(xla.cost(jnp.asarray(np.load(out / "best.npy"), jnp.float32)))
    assert best > 0 and abs(best - again) <= LIMIT * again
