"""The RNN baselines (Table I) and the noise pipeline (Fig. 3F-K) on the legacy parking loop."""

from __future__ import annotations

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wormjax.tasks.legacy_parking import (
    LTCParkPolicy,
    park_closed_loop,
    park_open_loop,
    park_rollout,
)
from wormjax.tasks.rnn_baselines import (
    PAPER_LAYOUT,
    PAPER_MODELS,
    PAPER_PARAMS,
    Baseline,
    BaselineParkPolicy,
    BaselineSpec,
    count_params,
    paper_layout_params,
)
from wormjax.tasks.rnn_baselines.dataset import record_imitation_data
from wormjax.tasks.rnn_baselines.noise import (
    closed_loop_costs,
    layer_deviation_variance,
    output_error_variance,
)
from wormjax.tasks.rnn_baselines.store import load_baseline, save_baseline
from wormjax.tasks.rnn_baselines.train import TrainConfig, train_baseline

OPT_1_COST = 0.0844822377  # the authors' simulator (reference README)


def _expected_params(name: str, n_in: int, n_out: int) -> int:
    """Counted by hand from the architecture (independent of the flax modules)."""
    s = BaselineSpec.parse(name)
    if s.kind == "LSTM":
        total, prev = 0, n_in
        for w in (*s.hidden, n_out):
            total += 4 * (w * (prev + w) + w)
            prev = w
        return total
    prev = n_in * s.delays if s.kind == "TDNN" else n_in + n_out * s.delays
    total = 0
    for w in (*s.hidden, n_out):
        total += (prev + 1) * w
        prev = w
    return total


@pytest.mark.parametrize("name", PAPER_MODELS)
def test_parameter_counts(name):
    # With the paper's layout (9 inputs, 3 outputs) every TDNN and LSTM count is Table I's.
    assert paper_layout_params(name) == _expected_params(name, *PAPER_LAYOUT)
    if not name.startswith("NARX"):
        assert paper_layout_params(name) == PAPER_PARAMS[name]
    else:  # 50 fed-back outputs x 3 + 9 inputs: 100 more than the paper's (docs/table1.md)
        assert paper_layout_params(name) == PAPER_PARAMS[name] + 100
    # The layout of the legacy parking task: x, y, theta, pulse in; speed, turn out.
    assert paper_layout_params(name, (4, 2)) == _expected_params(name, 4, 2)


def test_spec_names_round_trip_and_errors():
    for name in PAPER_MODELS:
        assert BaselineSpec.parse(name).name == name
    spec = BaselineSpec.parse("NARX-50D-50-50-50-3")
    assert (spec.kind, spec.hidden, spec.delays) == ("NARX", (50, 50, 50), 50)
    for bad in ("GRU-10-3", "TDNN-10-3", "LSTM-3", "TDNN-0D-10-3"):
        with pytest.raises(ValueError, match="baseline"):
            BaselineSpec.parse(bad)


@pytest.fixture(scope="module")
def data(legacy_task):
    task = legacy_task
    d = record_imitation_data(
        task.structure, task.params, task.schedule, jax.random.key(3), 3, noise_std_mv=0.5
    )
    return d


@pytest.fixture(scope="module")
def legacy_task():
    from wormjax.data import resolve_network, robot_trace_path
    from wormjax.io import load_circuit
    from wormjax.tasks.legacy_parking import read_trace
    from wormjax.tasks.legacy_parking.task import LegacyParkingTask

    return LegacyParkingTask.build(
        load_circuit(resolve_network("opt_1")), read_trace(robot_trace_path())
    )


def test_imitation_data_is_the_do_networks_own_io(legacy_task, data):
    task = legacy_task
    assert data.inputs_mv.shape == (3, task.schedule.n_steps, 4)
    assert data.outputs.shape == (3, task.schedule.n_steps, 2)
    assert len({tuple(p) for p in data.start_pose}) == 3  # jittered starts
    # Replaying the recorded (noisy) inputs open loop gives back the recorded outputs.
    policy = LTCParkPolicy(task.structure, task.params)
    replay = jax.jit(lambda u: park_open_loop(policy, u)[0])
    np.testing.assert_allclose(replay(jnp.asarray(data.inputs_mv[1])), data.outputs[1], atol=1e-6)
    # Episodes differ from each other (noise and start), and from the noiseless authors' run.
    assert not np.allclose(data.inputs_mv[0], data.inputs_mv[1])
    clean = record_imitation_data(
        task.structure, task.params, task.schedule, jax.random.key(3), 1, 0.0, 0.0, 0.0
    )
    assert clean.cost[0] == pytest.approx(OPT_1_COST, rel=1e-6)


def test_noise_of_std_0_reproduces_the_noiseless_loop_exactly(legacy_task, data):
    task = legacy_task
    key = jax.random.key(5)
    plain = park_rollout(task.structure, task.params, task.schedule)[0]
    zero = park_rollout(task.structure, task.params, task.schedule, noise_key=key, noise_std_mv=0.0)
    assert float(plain) == float(zero[0])
    assert float(plain) == pytest.approx(OPT_1_COST, rel=1e-6)
    noisy = park_rollout(
        task.structure, task.params, task.schedule, noise_key=key, noise_std_mv=5.0
    )
    assert float(noisy[0]) != float(plain)
    policy = LTCParkPolicy(task.structure, task.params)
    u = jnp.asarray(data.inputs_mv[0])
    clean = jax.jit(lambda u: park_open_loop(policy, u)[0])(u)
    zero = jax.jit(lambda u: park_open_loop(policy, u, key, 0.0)[0])(u)
    np.testing.assert_array_equal(np.asarray(clean), np.asarray(zero))


@pytest.fixture(scope="module")
def trained(data):
    return train_baseline(
        "LSTM-6-3", data, jax.random.key(0), TrainConfig(40, 3, 0.02, log_every=10), False
    )


def test_training_lowers_the_loss_and_the_model_saves_and_loads(data, trained, tmp_path):
    from wormjax.tasks.rnn_baselines.train import normalized_mse

    b = trained.baseline
    u, y = jnp.asarray(data.inputs_mv), jnp.asarray(data.outputs)
    untrained = normalized_mse(b, b.init_params(jax.random.key(9)), u, y, False)
    assert float(normalized_mse(b, trained.params, u, y, False)) < 0.5 * float(untrained)
    save_baseline(trained, tmp_path, seed=0)
    baseline, params, meta = load_baseline(tmp_path / "LSTM-6-3.json")
    assert baseline == trained.baseline and meta["params"] == count_params(params)
    for a, b in zip(jax.tree.leaves(params), jax.tree.leaves(trained.params), strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    (tmp_path / "LSTM-6-3.msgpack").write_bytes(b"garbage")
    with pytest.raises(ValueError, match="LSTM-6-3.msgpack"):
        load_baseline(tmp_path / "LSTM-6-3.json")


def test_narx_teacher_forcing_feeds_back_the_targets(data):
    from wormjax.tasks.rnn_baselines import Normalizer

    norm = Normalizer.fit(data.inputs_mv, data.outputs)
    b = Baseline(BaselineSpec.parse("NARX-3D-4-3"), 4, 2, norm)
    p = b.init_params(jax.random.key(1))
    u, y = jnp.asarray(data.inputs_mv[0, :50]), jnp.asarray(data.outputs[0, :50])
    free, forced = b.run(p, u), b.run(p, u, y)
    np.testing.assert_array_equal(free[0], forced[0])  # same until a fed-back value differs
    assert not np.allclose(free[5:], forced[5:])


def test_noise_pipeline_is_deterministic_under_a_seed(legacy_task, data, trained):
    base = data.inputs_mv[:2]
    stds = (0.0, 2.0, 8.0)
    policies = {
        "DO": LTCParkPolicy(legacy_task.structure, legacy_task.params),
        "LSTM": BaselineParkPolicy(trained.baseline, trained.params),
    }
    for policy in policies.values():
        a = output_error_variance(policy, base, stds, jax.random.key(1), seeds=3)
        b = output_error_variance(policy, base, stds, jax.random.key(1), seeds=3)
        c = output_error_variance(policy, base, stds, jax.random.key(2), seeds=3)
        np.testing.assert_array_equal(a, b)
        assert a.shape == (3, 2) and np.all(a[0] == 0.0)  # std 0: no deviation at all
        assert np.all(a[2] > a[1]) and not np.array_equal(a[1:], c[1:])
    layers = layer_deviation_variance(policies["DO"], base, stds, jax.random.key(1), seeds=3)
    sensors = [1, 9, 10]  # forced: the deviation is the noise itself
    assert np.all(layers[0] == 0.0)
    np.testing.assert_allclose(layers[2, sensors], 64.0, rtol=0.1)
    costs = closed_loop_costs(
        policies["DO"], legacy_task.schedule, (0.0, 5.0), jax.random.key(1), seeds=2
    )
    assert costs.shape == (2, 2)
    assert costs[0, 0] == costs[0, 1] == pytest.approx(OPT_1_COST, rel=1e-6)
    assert np.all(costs[1] != costs[0])


def test_a_baseline_drives_the_closed_loop(legacy_task, trained):
    policy = BaselineParkPolicy(trained.baseline, trained.params)
    cost, traj = jax.jit(lambda: park_closed_loop(policy, legacy_task.schedule, record=True))()
    assert np.isfinite(float(cost)) and traj["motor_v"].shape == (legacy_task.schedule.n_steps,)
    with pytest.raises(ValueError, match="vmap"):
        policy.init((4,), jnp.float32)


def test_table1_experiment_and_reports(tmp_path, capsys):
    from wormjax.cli import main

    config = tmp_path / "t.toml"
    config.write_text(
        "[task]\nkind = 'rnn_baselines'\n[baselines]\n"
        "models = ['NARX-4D-6-3', 'LSTM-5-3']\n"  # TDNN: test_parameter_counts, the notebook
        "train_episodes = 3\ntest_episodes = 2\nsteps = 12\nbatch = 2\n"
        "noise_stds_mv = [0.0, 4.0]\nnoise_seeds = 2\nnoise_episodes = 1\n"
        "[output]\nplots = false\nprogress = false\n"
    )
    run = tmp_path / "run"
    assert main(["run", str(config), "--out", str(run)]) == 0
    assert sorted(p.name for p in (run / "models").glob("*.json")) == [
        "LSTM-5-3.json",
        "NARX-4D-6-3.json",
    ]
    capsys.readouterr()
    assert main(["report", "table1", str(run), "--json"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["model"] for r in rows] == ["NARX-4D-6-3", "LSTM-5-3", "DO"]
    for r in rows[:2]:
        assert set(r) >= {"model", "layers", "params", "rmsd_v", "rmsd_w", "rmsd_e"}
        assert r["rmsd_v"] > 0 and r["rmsd_w"] > 0 and r["rmsd_e"] is None
    assert rows[2]["params"] == 50 and rows[2]["rmsd_v"] is None
    saved = [json.loads(line) for line in (run / "table1.json").read_text().splitlines()]
    assert saved == rows  # recomputed from the saved models: the same numbers
    assert main(["report", "noise", str(run), "--json"]) == 0
    noise = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert {r["model"] for r in noise} == {"DO", "NARX-4D-6-3", "LSTM-5-3"}
    assert all(r["err_var_v"] == 0.0 for r in noise if r["noise_std_mV"] == 0.0)
    assert all(r["err_var_v"] > 0.0 for r in noise if r["noise_std_mV"] > 0.0)
    # Resume: nothing is retrained (the saved models stay as they are).
    before = (run / "models" / "LSTM-5-3.msgpack").read_bytes()
    (run / "models" / "NARX-4D-6-3.json").unlink()
    assert main(["run", "--resume", str(run)]) == 0
    assert (run / "models" / "LSTM-5-3.msgpack").read_bytes() == before
    assert (run / "models" / "NARX-4D-6-3.json").is_file()
    # Errors name the file or key.
    assert main(["report", "table1", str(tmp_path)]) == 2
    assert "config.toml" in capsys.readouterr().err
    (run / "data.npz").write_bytes(b"garbage")
    assert main(["report", "table1", str(run)]) == 2
    assert "data.npz: not an imitation data file" in capsys.readouterr().err
    config.write_text("[task]\nkind = 'rnn_baselines'\n[baselines]\nmodels = ['GRU-3']\n")
    assert main(["run", str(config), "--out", str(tmp_path / "bad")]) == 2
    assert "baselines.models" in capsys.readouterr().err
