"""The authors' simulator, reproduced: open loop, sensor ramp and the legacy closed loop."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wormjax.circuit import compile_circuit
from wormjax.data import PARK_NETWORKS, authors_file, robot_trace_path
from wormjax.dynamics import reset_potentials, simulate
from wormjax.io import read_bnn
from wormjax.tasks.legacy_parking import (
    DT_S,
    TRAJECTORY_COLUMNS,
    bind_park,
    park_rollout,
    park_schedule,
    park_table,
    read_trace,
)

AUTHORS_COST = {"opt_1": 0.0844822377, "npark": 0.087085478}


@pytest.fixture(scope="module")
def schedule():
    return park_schedule(read_trace(robot_trace_path()))


@pytest.fixture(scope="module")
def schedule_30s():
    return park_schedule(read_trace(robot_trace_path()), n_steps=3000)


def compiled(net, park=False, lenient=False):
    c = read_bnn(authors_file(f"{net}.bnn"), lenient=lenient)
    return compile_circuit(bind_park(c) if park else c)


@pytest.mark.parametrize("net", ["opt_1", "npark", "noopt"])
def test_open_loop_matches_oracle(net, oracle):
    _, ref = oracle(f"openloop_{net}.csv")
    st, p = compiled(net)
    v = np.asarray(simulate(st, p, reset_potentials(st, p), None, DT_S, n_steps=2000))
    assert v.shape == ref[:, 1:].shape == (2001, st.n_neurons)
    assert np.abs(v - ref[:, 1:]).max() < 1e-3


def test_sensor_ramp_matches_oracle(oracle):
    header, ref = oracle("ramp_opt_1_all.csv")
    st, p = compiled("opt_1", park=True)
    assert st.inputs == (1, 9, 10, 7)  # sensory x, y, theta, then the pulse
    k = np.arange(2000)
    u = (-70.0 + 70.0 * np.minimum(k, 1000) / 1000).astype(np.float32)
    pulse = np.where((k >= 10) & (k <= 30), -20.0, -70.0).astype(np.float32)
    inputs = np.stack([u, u, u, pulse], axis=1)
    np.testing.assert_allclose(inputs[:, [3, 0, 1, 2]], ref[1:, 1:5], atol=1e-5)
    v = np.asarray(simulate(st, p, reset_potentials(st, p), inputs, DT_S))
    assert np.abs(v - ref[:, 5:]).max() < 1e-3


def test_schedule_timing(schedule, schedule_30s, oracle):
    assert schedule.n_steps == 2200  # the last trace point (t = 22 s) is scored at step 2200
    pulse_steps = np.flatnonzero(np.asarray(schedule.pulse_mv) == -20.0) + 1
    np.testing.assert_array_equal(pulse_steps, np.arange(12, 32))
    header, ref = oracle("closed_opt_1_eval.csv")
    np.testing.assert_array_equal(np.asarray(schedule_30s.sync), ref[1:, header.index("sync")] == 1)
    np.testing.assert_allclose(np.asarray(schedule_30s.t_after_s), ref[1:, 1], rtol=1e-8)
    scored = np.flatnonzero(np.asarray(schedule.point) >= 0) + 1
    np.testing.assert_array_equal(scored, [1, 101, 301, 600, 900, 1100, 1300, 1600, 1800, 2200])


@pytest.mark.parametrize("net", ["opt_1", "npark"])
def test_closed_loop_matches_oracle(net, schedule, schedule_30s, oracle):
    header, ref = oracle(f"closed_{net}_eval.csv")
    st, p = compiled(net, park=True)
    cost, traj = park_rollout(st, p, schedule_30s, record=True)
    out_header, rows = park_table(st, p, traj)
    assert list(out_header) == header
    for col in ("x", "y"):
        assert np.abs(rows[:, header.index(col)] - ref[:, header.index(col)]).max() < 1e-3  # 1 mm
    assert np.abs(rows[:, header.index("theta")] - ref[:, header.index("theta")]).max() < 1e-3
    np.testing.assert_array_equal(rows[:, header.index("sync")], ref[:, header.index("sync")])
    cost_2200, none = park_rollout(st, p, schedule)
    assert none is None
    assert float(cost_2200) == pytest.approx(AUTHORS_COST[net], rel=5e-3)
    # Without FMA the float32 arithmetic is the authors' own: agreement is at print precision.
    assert float(cost_2200) == pytest.approx(AUTHORS_COST[net], rel=1e-6)
    assert np.abs(rows[:, 2:4] - ref[:, 2:4]).max() < 1e-6


def test_1024_perturbed_copies_batched_equal_unbatched_runs(schedule):
    st, p = compiled("opt_1", park=True)
    n = 1024
    noise = jax.random.uniform(jax.random.key(7), (n,) + p.w.shape, minval=0.9, maxval=1.1)
    gap_noise = jax.random.uniform(jax.random.key(8), (n,) + p.gap_w.shape, minval=0.9, maxval=1.1)
    batch = jax.tree_util.tree_map(lambda x: jnp.broadcast_to(x, (n,) + x.shape), p)
    batch = type(p)(**{**batch.__dict__, "w": batch.w * noise, "gap_w": batch.gap_w * gap_noise})

    def run(q):
        return park_rollout(st, q, schedule)[0]

    batched = np.asarray(jax.jit(jax.vmap(run))(batch))
    one_by_one = np.asarray(jax.jit(lambda b: jax.lax.map(run, b))(batch))
    assert np.unique(batched).size > n // 2  # the copies really differ
    np.testing.assert_array_equal(batched, one_by_one)
    # the same population laid out on trailing axes (the fast layout)
    trailing = type(p)(**{**p.__dict__, "w": batch.w.T, "gap_w": batch.gap_w.T})
    np.testing.assert_array_equal(np.asarray(park_rollout(st, trailing, schedule)[0]), batched)
    # and the first copies against plain single calls
    for i in range(3):
        q = jax.tree_util.tree_map(lambda x: x[i], batch)
        assert float(run(q)) == batched[i]


@pytest.mark.parametrize("net", [n for n in PARK_NETWORKS if n not in AUTHORS_COST])
def test_other_park_networks_load_simulate_and_park(net, schedule):
    st, p = compiled(net, park=True)
    v = simulate(st, p, reset_potentials(st, p), None, DT_S, n_steps=100)
    assert np.all(np.isfinite(np.asarray(v)))
    cost, _ = park_rollout(st, p, schedule)
    assert np.isfinite(float(cost))
    if net == "npark_opt":  # drives on instead of parking (reference README: cost 3.11)
        assert float(cost) == pytest.approx(3.11, abs=0.01)
    else:
        assert float(cost) < 7.42  # better than a rover that never moves


def test_arm_network_loads_leniently_and_simulates():
    with pytest.warns(UserWarning, match="narm_release_8.bnn:134"):
        c = read_bnn(authors_file("narm_release_8.bnn"), lenient=True)
    assert c.n_neurons == 55
    w = [s.w for s in c.synapses if (s.pre, s.post) == (37, 52)]
    assert w == [0.659272]  # the first duplicate is kept
    st, p = compile_circuit(c)
    v = simulate(st, p, reset_potentials(st, p), None, DT_S, n_steps=200)
    assert np.all(np.isfinite(np.asarray(v)))


def test_trajectory_columns_are_the_oracle_columns(oracle):
    header, _ = oracle("closed_opt_1_eval.csv")
    assert tuple(header[: len(TRAJECTORY_COLUMNS)]) == TRAJECTORY_COLUMNS


def test_eq2_cost_is_a_plain_function_of_the_rollout(schedule):
    from wormjax.tasks.legacy_parking import read_trace, trajectory_cost

    st, p = compiled("opt_1", park=True)
    cost, traj = park_rollout(st, p, schedule, record=True)
    steps = np.flatnonzero(np.asarray(schedule.point) >= 0)
    poses = jnp.stack(
        [jnp.stack([traj["sense_x"][k], traj["sense_y"][k], traj["sense_theta"][k]]) for k in steps]
    )
    assert float(trajectory_cost(poses, read_trace(robot_trace_path()))) == float(cost)
