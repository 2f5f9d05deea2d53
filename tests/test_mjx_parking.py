"""The MJX parking task (issue 5): reference manoeuvre, controller, closed loop, training, Brax, CLI."""

import dataclasses
import json
import math
from pathlib import Path

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from wormjax.circuit.circuit import Circuit, Role
from wormjax.design import compose
from wormjax.tasks.parking.controller import (
    controller_sizes,
    controller_step,
    make_controller,
    parking_circuit,
    settle,
)
from wormjax.tasks.parking.env import ParkingConfig, episode_metrics, make_task, reset, reset_scene
from wormjax.tasks.parking.p3at import load_street_model, wheel_speeds
from wormjax.tasks.parking.reference import (
    PRIMITIVES,
    load_reference,
    reference_path,
    scripted_action,
    scripted_init,
)
from wormjax.tasks.parking.task import MjxParkingTask, closed_loop, episode_ticks

ROOT = Path(__file__).parent.parent
RESULTS = ROOT / "experiments" / "results" / "mjx_parking"


def _steady_turn_rate(track_factor):
    """Mean yaw rate (rad/s) between 1 s and 3 s of a commanded 0.3 rad/s turn on the spot."""
    m = load_street_model()
    d = mujoco.MjData(m)
    d.ctrl[:] = wheel_speeds(0.0, 0.3, track_factor=track_factor)
    yaws = []
    for k in range(int(3.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
        if k + 1 in (int(1.0 / m.opt.timestep), int(3.0 / m.opt.timestep)):
            w, x, y, z = d.qpos[3:7]
            yaws.append(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))
    return (yaws[1] - yaws[0]) / 2.0


def test_effective_track_factor_gives_the_commanded_turn_rate():
    assert 0.6 * 0.3 < _steady_turn_rate(6.0) < 1.05 * 0.3
    assert _steady_turn_rate(1.0) < 0.3 * 0.3  # the geometric track: the wheels slip


def test_reference_manoeuvre_file():
    table = np.loadtxt(reference_path(), delimiter=",", skiprows=1)
    ref = load_reference()
    assert ref.shape == (table.shape[0], 3) and np.all(ref[0] == 0.0)
    phases = table[:, 4].astype(int)
    assert np.all(np.diff(phases) >= 0) and set(phases) == set(range(len(PRIMITIVES) + 1))
    # the manoeuvre ends at the target: 1 m to the right of the flag pose, back from the flag by the
    # flag distance less the target offset, heading back to 0
    cfg = ParkingConfig()
    np.testing.assert_allclose(
        ref[-1], [cfg.target_offset_m - cfg.flag_distance_m, -1.0, 0.0], atol=0.02
    )
    assert ref[:, 2].max() == pytest.approx(math.pi / 2, abs=0.02)


@pytest.fixture(scope="module")
def scripted_episodes():
    """The scripted controller, whole episodes in two random scenes and the default one."""
    env = make_task(ParkingConfig())

    def run(shift, gap):
        def tick(carry, _):
            s, sc = carry
            sc, a = scripted_action(sc, s.obs)
            return (step(env, s, a), sc), None

        from wormjax.tasks.parking.env import step

        s = reset_scene(env, shift, gap)
        (s, _), _ = jax.lax.scan(tick, (s, scripted_init()), None, length=episode_ticks(env))
        return episode_metrics(env, s)

    out = jax.jit(jax.vmap(run))(jnp.array([0.0, -0.27, 0.22]), jnp.array([0.0, 0.18, 0.05]))
    return env, {k: np.asarray(v) for k, v in out.items()}


def test_scripted_manoeuvre_parks_in_every_scene(scripted_episodes):
    _, m = scripted_episodes
    assert np.all(m["flagged"]) and not np.any(m["collided"])
    assert np.all(m["position_error_m"] < 0.05) and np.all(m["heading_error_deg"] < 3.0)
    # its cost against its own recording (default scene) is small; scenes differ only by the flag
    assert m["cost"][0] < 0.01 and np.all(m["cost"] < 0.5)


def test_controller_is_built_by_the_design_rules():
    c = parking_circuit()
    sizes = controller_sizes(make_controller(c))
    assert sizes == {
        "neurons": 31,
        "synapses": 60,
        "trainable": 49,
        "trajectory_neurons": 26,
        "trajectory_synapses": 49,
        "trajectory_trainable": 49,
    }
    assert all(s.operator and s.rule and s.origin for s in c.synapses)
    names = [n.name for n in c.neurons]
    assert [names[i] for i in c.neurons_with_role(Role.COMMAND)] == list(PRIMITIVES) + ["search"]
    # the avoidance circuit: each sonar inhibits the reverse motor; nothing trainable outside the
    # trajectory circuit
    for side in ("left", "right"):
        k = c.find_synapse(f"sonar_{side}", "backward", "inhibitory")
        assert k is not None and not c.synapses[k].trainable
    assert "waits" in c.why("search", "back_up", "inhibitory")


def test_compose_identifies_neurons_by_name_and_checks_roles():
    a = Circuit(name="a").add_neuron("s", Role.SENSORY).add_neuron("m", Role.MOTOR)
    a = a.add_synapse("s", "m", "excitatory", 1.0)
    b = Circuit(name="b").add_neuron("m", Role.MOTOR).add_neuron("q", Role.SENSORY)
    b = b.add_synapse("q", "m", "inhibitory", 1.0)
    c = compose(a, b)
    assert [n.name for n in c.neurons] == ["s", "m", "q"]
    assert (c.synapses[1].pre, c.synapses[1].post) == (2, 1)
    bad = Circuit(name="bad").add_neuron("m", Role.SENSORY)
    with pytest.raises(ValueError, match="'m' is motor in 'a' but sensory in 'bad'"):
        compose(a, bad)


def test_locator_drives_until_the_flag_then_hands_over():
    ctrl = make_controller()
    params = ctrl.params
    step = jax.jit(lambda v, o: controller_step(ctrl, params, v, o))
    obs = jnp.zeros((17,)).at[10:12].set(3.0)
    v = settle(ctrl, params)
    _, action = step(v, obs)
    assert float(action[0]) == pytest.approx(0.3, abs=0.01) and abs(float(action[1])) < 1e-3
    flagged = obs.at[13].set(1.0)
    for _ in range(50):
        v, action = step(v, flagged)
    names = ctrl.structure.names
    assert float(v[names.index("search")]) < -60.0  # the search is over
    assert float(v[names.index("forward")]) < -65.0


@pytest.fixture(scope="module")
def trained():
    if not (RESULTS / "best.npy").is_file():
        pytest.skip("no trained controller committed")
    return np.load(RESULTS / "best.npy")


def test_sonar_inhibits_reversing(trained):
    task = MjxParkingTask.build(stage="kinematic")
    params = task._params(jnp.asarray(trained))
    ctrl = task.controller
    step = jax.jit(lambda v, o: controller_step(ctrl, params, v, o))
    v = settle(ctrl, params)
    obs = jnp.zeros((17,)).at[10:12].set(3.0).at[13].set(1.0)  # just flagged: back_up
    clear, blocked = v, v
    for _ in range(30):
        clear, a_clear = step(clear, obs)
        blocked, a_blocked = step(blocked, obs.at[10:12].set(0.1))
    assert float(a_clear[0]) < -0.05  # reversing
    assert abs(float(a_blocked[0])) < 0.3 * abs(float(a_clear[0]))


def test_environment_is_deterministic_and_closed_loop_vmaps():
    env = make_task(ParkingConfig(start_at_spot=True))
    ctrl = make_controller()

    @jax.jit
    def run(keys):
        return jax.vmap(lambda k: closed_loop(env, ctrl, ctrl.params, reset(env, k), 30)[0].cost)(
            keys
        )

    keys = jax.random.split(jax.random.key(3), 2)
    a, b = run(keys), run(keys)
    np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    assert np.all(np.isfinite(np.asarray(a)))


def test_short_kinematic_training_lowers_the_cost():
    from wormjax.optim import memetic

    task = MjxParkingTask.build(stage="kinematic", ticks=600)
    mc = memetic.MemeticConfig(pop_size=16, local_steps=3, patience=100)
    pop = jax.random.uniform(jax.random.key(0), (16, task.dim), minval=0.0, maxval=2.0)
    state = memetic.init_from_population(jax.random.key(1), pop, mc)
    round_fn = jax.jit(lambda s: memetic.run_round(s, task.population_cost, mc))
    state = round_fn(state)
    first = float(state.best_cost)
    for _ in range(4):
        state = round_fn(state)
    assert float(state.best_cost) < first


def test_brax_interface_runs_under_brax_wrappers():
    from brax.envs.wrappers.training import EpisodeWrapper, VmapWrapper

    from wormjax.tasks.parking.brax_env import BraxParkingEnv

    env = VmapWrapper(EpisodeWrapper(BraxParkingEnv(), episode_length=20, action_repeat=1))
    state = jax.jit(env.reset)(jax.random.split(jax.random.key(0), 2))
    step = jax.jit(env.step)
    total = jnp.zeros(2)
    for _ in range(3):
        state = step(state, jnp.zeros((2, 2)))
        total = total + state.reward
    assert state.obs.shape == (2, 17)
    np.testing.assert_allclose(np.asarray(-total), np.asarray(state.pipeline_state.cost), rtol=1e-6)
    assert set(state.metrics) >= {"position_error_m", "collided"}


def test_evaluate_cli_prints_one_json_line(trained, capsys):
    from wormjax.cli import main

    assert (
        main(
            [
                "evaluate",
                str(ROOT / "experiments" / "mjx_parking.toml"),
                "--params",
                str(RESULTS),
                "--scenes",
                "2",
                "--seed",
                "11",
                "--json",
            ]
        )
        == 0
    )
    line = capsys.readouterr().out.strip().splitlines()[-1]
    result = json.loads(line)
    assert set(result) >= {
        "success_rate",
        "collision_rate",
        "mean_position_error_m",
        "mean_heading_error_deg",
    }
    assert 0.0 <= result["success_rate"] <= 1.0


def test_evaluate_cli_errors(tmp_path, capsys):
    from wormjax.cli import main

    cfg = ROOT / "experiments" / "mjx_parking.toml"
    assert main(["evaluate", str(cfg), "--params", str(tmp_path)]) == 2
    assert "no parameter vector" in capsys.readouterr().err
    np.save(tmp_path / "best.npy", np.zeros(3))
    assert main(["evaluate", str(cfg), "--params", str(tmp_path)]) == 2
    assert "49 parameters" in capsys.readouterr().err
    assert main(["evaluate", str(cfg), "--params", str(tmp_path), "--scenes", "0"]) == 2
    assert "--scenes must be >= 1" in capsys.readouterr().err
    legacy = ROOT / "experiments" / "legacy_parking.toml"
    assert main(["evaluate", str(legacy), "--params", str(tmp_path)]) == 2
    assert "mjx_parking" in capsys.readouterr().err


def test_config_rejects_bad_mjx_keys(tmp_path):
    from wormjax.experiments.config import ConfigError, load_config

    cfg = ROOT / "experiments" / "mjx_parking.toml"
    with pytest.raises(ConfigError, match="task.stage"):
        load_config(cfg, ["task.stage=legacy"])
    with pytest.raises(ConfigError, match="task.init_params"):
        load_config(cfg, ["task.init_params="])
    assert dataclasses.asdict(load_config(cfg))["memetic"]["pop_size"] >= 4096


def test_render_writes_gif_and_figures(trained, tmp_path, capsys):
    import shutil

    from wormjax.cli import main

    run = tmp_path / "run"
    run.mkdir()
    shutil.copy(ROOT / "experiments" / "mjx_parking.toml", run / "config.toml")
    np.save(run / "best.npy", trained)
    assert main(["render", str(run), "--every", "200"]) == 0
    for name in ("episode.gif", "episode.png", "commands.png"):
        assert (run / name).stat().st_size > 1000
    assert "position error" not in capsys.readouterr().err


@pytest.mark.slow  # 45 s: keeps the default suite under 10 minutes on 2 cores
def test_mjx_stage_runs_from_the_cli_cpu_profile(trained, tmp_path, capsys):
    """The MJX fine-tuning stage with the CPU profile (tiny population, one scene) through
    ``wormjax run``: it starts from the shipped vector and writes a vector of its own."""
    from wormjax.cli import main

    out = tmp_path / "mjx"
    args = ["run", str(ROOT / "experiments" / "mjx_parking.toml"), "--out", str(out)]
    for s in (
        f"task.init_params={RESULTS}",
        "memetic.pop_size=4",
        "memetic.local_steps=1",
        "memetic.max_rounds=1",
        "task.scenes=1",
        "output.plots=false",
        "output.progress=false",
    ):
        args += ["--set", s]
    assert main(args) == 0
    best = np.load(out / "best.npy")
    assert best.shape == trained.shape and np.all((best >= 0) & (best <= 2))
    rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert rows[-1]["round"] == 1 and np.isfinite(rows[-1]["best_cost"])
    assert rows[-1]["evaluations"] == 4 * 2  # the population, then one local step


@pytest.mark.slow
def test_brax_es_trains_on_the_environment():
    """Brax's own ES agent (default MLP policy) runs on the environment unchanged (tiny settings)."""
    from brax.training.agents.es import train as es

    from wormjax.tasks.parking.brax_env import BraxParkingEnv

    _, params, metrics = es.train(
        BraxParkingEnv(),
        num_timesteps=40,
        episode_length=5,
        population_size=2,
        num_eval_envs=2,
        num_evals=2,
        seed=0,
    )
    assert metrics["eval/avg_episode_length"] == 5.0
    assert np.isfinite(float(metrics["eval/episode_position_error_m"]))
