"""The MJX arm (issue 6): model, inverse kinematics, the pick-and-place environment."""

from pathlib import Path

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from wormjax.tasks.arm import grip_env as arm
from wormjax.tasks.arm import kinematics


@pytest.fixture(scope="module")
def task():
    """The circuit's interface: grip-point velocity commands."""
    return arm.make_task(arm.ArmConfig(action_mode="grip"))


def _scripted_runner(task):
    ticks = arm.episode_ticks(task)

    @jax.jit
    def run(keys):
        def one(key):
            def tick(s, _):
                s = arm.step(task, s, arm.scripted_action(task, s))
                return s, s.obs

            s, obs = jax.lax.scan(tick, arm.reset(task, key), None, length=ticks)
            return arm.episode_metrics(task, s), obs

        return jax.vmap(one)(keys)

    return run


@pytest.fixture(scope="module")
def scripted(task):
    """One scene of the scripted manoeuvre (one compile), and a rerun of the same key."""
    run = _scripted_runner(task)
    keys = jax.random.split(jax.random.key(4), 1)
    metrics, obs = run(keys)
    again, obs_again = run(keys)
    return metrics, np.asarray(obs), again, np.asarray(obs_again)


def test_model_loads_in_mujoco_and_mjx():
    from mujoco import mjx

    m = arm.load_arm_model()
    assert m.nu == 8 and m.njnt == 10  # 7 joints, 2 fingers, the cube's free joint
    mjx.put_model(m)


def test_ik_puts_the_grip_point_there_pointing_down():
    m = arm.load_arm_model()
    d = mujoco.MjData(m)
    for target in ([0.3, 0.1, 0.015], [0.22, -0.2, 0.1], [0.2, 0.0, 0.2]):
        d.qpos[:7] = np.asarray(kinematics.grip_ik(jnp.asarray(target, jnp.float32)))
        mujoco.mj_kinematics(m, d)
        np.testing.assert_allclose(d.site("grip").xpos, target, atol=1e-4)
        z_axis = d.site("grip").xmat.reshape(3, 3)[:, 2]
        np.testing.assert_allclose(z_axis, [0, 0, -1], atol=1e-4)
        assert np.all((d.qpos[:7] >= m.jnt_range[:7, 0]) & (d.qpos[:7] <= m.jnt_range[:7, 1]))


@pytest.mark.slow  # 60 s of MJX compile and rollout on 2 cores (the arm issue moves it to the C engine)
def test_scripted_grasp_lifts_carries_and_places_the_cube(task, scripted):
    metrics, obs, _, _ = scripted
    assert bool(np.all(metrics["success"])), metrics
    carry = int(kinematics.TIMELINE[4][1] / task.config.ctrl_dt_s) - 50  # during the carry
    assert np.all(obs[:, carry, 13] > 0.05)  # the cube is off the table
    assert np.all(obs[:, carry, 20] == 1.0)  # held by both fingers
    assert np.all(np.linalg.norm(obs[:, carry, 11:14] - obs[:, carry, 8:11], axis=1) < 0.02)
    assert np.all(metrics["place_error_m"] < 0.02)


@pytest.mark.slow  # 40 s on 2 cores; the grip-point mode (the controller's) is tested by default
def test_joint_velocity_mode_places_the_cube_too():
    task = arm.make_task(arm.ArmConfig(action_mode="joint"))
    metrics, _ = _scripted_runner(task)(jax.random.split(jax.random.key(11), 1))
    assert bool(metrics["success"][0]), metrics


def test_bad_action_mode_is_named():
    with pytest.raises(ValueError, match="action_mode"):
        arm.ArmConfig(action_mode="torque")


@pytest.mark.slow  # shares the scripted episode above
def test_environment_is_deterministic_under_a_seed(scripted):
    metrics, obs, again, obs_again = scripted
    np.testing.assert_array_equal(obs, obs_again)
    jax.tree.map(np.testing.assert_array_equal, metrics, again)


def test_reset_draws_scenes_in_their_boxes(task):
    keys = jax.random.split(jax.random.key(0), 64)
    a, b = jax.vmap(lambda k: kinematics.draw_places(task.config, k))(keys)
    assert not np.allclose(a[0], a[1])  # scenes differ
    (ax, ay), (bx, by) = task.config.a_box, task.config.b_box
    assert np.all((a[:, 0] >= ax[0]) & (a[:, 0] <= ax[1]) & (a[:, 1] >= ay[0]) & (a[:, 1] <= ay[1]))
    assert np.all((b[:, 0] >= bx[0]) & (b[:, 0] <= bx[1]) & (b[:, 1] >= by[0]) & (b[:, 1] <= by[1]))


# ---- the controller and its training stages (kinematic surrogate: cheap) -----------------------
from wormjax.circuit.compiled import count_trainable  # noqa: E402
from wormjax.tasks.arm.task import MjxArmTask, command_order_ok, evaluate_arm  # noqa: E402


@pytest.fixture(scope="module")
def motor_task():
    return MjxArmTask.build("motor", scenes=2, seed=0)


def test_arm_circuit_layers_and_sizes(motor_task):
    from wormjax.circuit.circuit import Role

    c = motor_task.controller.circuit
    roles = c.summary()["roles"]
    assert roles["sensory"] == 14 and roles["command"] == 5 and roles["motor"] == 8
    # every command synapses onto every motor neuron (dense excitation)
    commands = c.neurons_with_role(Role.COMMAND)
    motors = c.neurons_with_role(Role.MOTOR)
    for p in commands:
        for m in motors:
            assert c.find_synapse(p, m, "excitatory") is not None
    # each position sensor couples to at least two upper interneurons or has its own pathway
    assert all(s.origin for s in c.synapses)


def test_stage_vectors_chain(motor_task):
    x = motor_task.initial_vector() + 0.1
    full = motor_task.full_vector(x)
    assert full.shape == (count_trainable(motor_task.controller.mask),) == (196,)
    np.testing.assert_allclose(motor_task.stage_vector(full), x, rtol=1e-6)
    other = MjxArmTask.build("triggers", scenes=1, base=full)
    # the triggers stage keeps the motor stage's entries
    np.testing.assert_allclose(other.full_vector(other.initial_vector()), full, rtol=1e-6)


def test_a_short_motor_stage_lowers_its_cost(motor_task):
    from wormjax.optim import memetic

    config = memetic.MemeticConfig(pop_size=16, local_steps=2, max_changed=5, step_size=0.3)
    state = memetic.init(jax.random.key(0), motor_task.initial_vector(), config)
    start = float(motor_task.cost(motor_task.initial_vector()))
    round_fn = jax.jit(lambda s: memetic.run_round(s, motor_task.population_cost, config))
    for _ in range(3):
        state = round_fn(state)
    assert float(state.best_cost) < start


def test_command_order_check():
    controller = MjxArmTask.build("motor", scenes=1).controller
    names = controller.structure.names
    v = np.full((50, len(names)), -70.0)
    for k, p in enumerate(("reach_a", "grasp", "lift", "carry", "release")):
        v[5 + 8 * k :, names.index(p)] = -20.0
    assert command_order_ok(controller, v)
    v[:, names.index("lift")] = -70.0
    assert not command_order_ok(controller, v)


def test_evaluate_arm_reports_the_interface_fields(motor_task):
    r = evaluate_arm(motor_task, motor_task.initial_vector(), 2, 5, simulator="surrogate")
    assert set(r) >= {"success_rate", "command_order_ok_rate", "mean_place_error_m"}
    assert 0.0 <= r["success_rate"] <= 1.0


def test_schedule_runs_stages_in_sequence_and_resumes(tmp_path):
    """A two-stage arm schedule at tiny settings: the second stage starts from the first's result;
    resuming a finished schedule runs nothing again."""
    from pathlib import Path

    from wormjax.experiments.schedule import run_schedule, stage_configs

    path = Path(__file__).resolve().parents[1] / "experiments" / "mjx_arm.toml"
    tiny = [
        "memetic.pop_size=4",
        "memetic.local_steps=1",
        "memetic.max_rounds=1",
        "task.scenes=1",
        "output.plots=false",
        "output.progress=false",
    ]
    stages = stage_configs(path, tiny)
    assert [name for name, _ in stages] == [
        "0-triggers",
        "1-commands",
        "2-motor",
        "3-kinematic",
        "4-mjx",
    ]
    # a two-stage file made from the shipped one's settings
    text = path.read_text().split("[[schedule]]")[0]
    two = tmp_path / "two.toml"
    two.write_text(
        text
        + '[[schedule]]\nname = "triggers"\nset = ["task.stage=triggers"]\n'
        + '[[schedule]]\nname = "motor"\nset = ["task.stage=motor"]\n'
    )
    out = tmp_path / "run"
    first = run_schedule(two, out, tiny)
    assert (out / "1-motor" / "summary.json").is_file()
    chained = (out / "1-motor" / "config.toml").read_text()
    assert "0-triggers" in chained  # init_params points at the first stage
    assert first[0].best_vector.shape == (196,)
    again = run_schedule(None, out, resume=True)
    assert again[-1].best_cost == first[-1].best_cost


def test_controller_names_a_neuron_without_encoding():
    from wormjax.circuit.circuit import Role
    from wormjax.tasks.arm.grip_controller import arm_circuit, make_arm_controller

    bad = arm_circuit().add_neuron("thermometer", Role.SENSORY)
    with pytest.raises(ValueError, match="no encoding for input neuron 'thermometer'"):
        make_arm_controller(bad)


def test_balanced_error_does_not_reward_staying_off():
    from wormjax.tasks.arm.task import balanced_error

    label = jnp.zeros((100, 2)).at[:10, 0].set(1.0)
    assert float(balanced_error(label, label)) == 0.0
    off = float(balanced_error(jnp.zeros((100, 2)), label))
    on = float(balanced_error(jnp.ones((100, 2)), label))
    assert off == pytest.approx(0.25) and on == pytest.approx(0.75)


def test_evaluate_cli_reads_the_arm_schedule(tmp_path, capsys):
    """`wormjax evaluate experiments/mjx_arm.toml --params DIR ... --json`: one compact JSON line
    with the interface's fields (the surrogate keeps it cheap)."""
    import json
    from pathlib import Path

    from wormjax.cli import main

    task = MjxArmTask.build("mjx", scenes=1)
    np.save(tmp_path / "best.npy", task.full_vector(task.initial_vector()))
    config = Path(__file__).resolve().parents[1] / "experiments" / "mjx_arm.toml"
    args = ["evaluate", str(config), "--params", str(tmp_path), "--scenes", "2", "--seed", "1"]
    assert main(args + ["--simulator", "surrogate", "--json"]) == 0
    row = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert {"success_rate", "command_order_ok_rate"} <= set(row) and row["scenes"] == 2


def test_a_wrong_length_init_vector_is_a_config_error_naming_the_key(tmp_path):
    from pathlib import Path

    from wormjax.experiments.config import ConfigError
    from wormjax.experiments.runner import build_task
    from wormjax.experiments.schedule import stage_configs

    np.save(tmp_path / "best.npy", np.zeros(5))
    path = Path(__file__).resolve().parents[1] / "experiments" / "mjx_arm.toml"
    sets = ["task.init=params", f"task.init_params={tmp_path}"]
    config = stage_configs(path, sets)[0][1]
    with pytest.raises(ConfigError, match=r"task.init_params .*need \(196,\)"):
        build_task(config)


SHIPPED = Path(__file__).resolve().parents[1] / "experiments" / "results" / "mjx_arm"


@pytest.fixture(scope="module")
def shipped_episodes():
    """The shipped controller (experiments/results/mjx_arm/best.npy) in scenes it was not trained on
    (seed 11): one MJX episode (35 s on a CPU core) run through Brax's EpisodeWrapper and VmapWrapper over BraxArmEnv (one
    compile serves the Brax interface test too), and 50 surrogate episodes."""
    from brax.envs.wrappers.training import EpisodeWrapper, VmapWrapper

    from wormjax.controllers.base import controller_init, controller_step
    from wormjax.tasks.arm.brax_env import BraxArmEnv
    from wormjax.tasks.arm.task import arm_closed_loop

    task = MjxArmTask.build("mjx", scenes=1)
    ctl = task.controller
    params = task._params(task.stage_vector(np.load(SHIPPED / "best.npy")))
    env = VmapWrapper(
        EpisodeWrapper(BraxArmEnv(action_mode="grip"), episode_length=task.ticks, action_repeat=1)
    )
    limits = kinematics.action_limits(task.config)

    @jax.jit
    def brax_episodes(keys):
        def tick(carry, _):
            s, v = carry
            v, a = jax.vmap(lambda vv, o: controller_step(ctl, params, vv, o))(v, s.obs)
            s = env.step(s, a / limits)  # Brax's actions are in [-1, 1]
            return (s, v), (v, s.reward)

        init = (env.reset(keys), jax.vmap(lambda _: controller_init(ctl, params))(keys))
        (s, _), (v, rewards) = jax.lax.scan(tick, init, None, length=task.ticks)
        return s, jnp.swapaxes(v, 0, 1), rewards.sum(axis=0)

    final, v, ret = brax_episodes(jax.random.split(jax.random.key(11), 1))
    out = {
        "brax": (final, np.asarray(ret)),
        "mjx": (
            np.asarray(final.metrics["success"]) > 0.5,
            np.array([command_order_ok(ctl, np.asarray(v[0]))]),
        ),
    }
    sim = task.simulator("surrogate")

    def one(k):
        final, rec = arm_closed_loop(ctl, params, sim, k, task.ticks, True)
        return sim.metrics(final)["success"], rec["v_mv"]

    success, v = jax.jit(jax.vmap(one))(jax.random.split(jax.random.key(11), 50))
    order = [command_order_ok(ctl, np.asarray(v[i])) for i in range(50)]
    out["surrogate"] = (np.asarray(success), np.array(order))
    return out


@pytest.mark.slow
def test_the_shipped_controller_places_the_cube_in_mjx(shipped_episodes):
    success, _ = shipped_episodes["mjx"]
    assert success.all()


@pytest.mark.slow
@pytest.mark.parametrize("simulator", ["mjx", "surrogate"])
def test_the_shipped_controllers_commands_activate_in_the_designed_order(
    shipped_episodes, simulator
):
    """In every successful episode reach_a, grasp, lift, carry and release first become active
    (above -40 mV) in that order."""
    success, order = shipped_episodes[simulator]
    assert success.sum() >= (1 if simulator == "mjx" else 40)
    assert order[success].all()


@pytest.mark.slow
def test_brax_arm_env_runs_under_brax_wrappers(shipped_episodes):
    """BraxArmEnv under Brax's EpisodeWrapper and VmapWrapper: the return is minus the task's cost,
    the episode ends at its length, the metrics carry the task's."""
    final, ret = shipped_episodes["brax"]
    cost = np.asarray(final.pipeline_state.cost)
    assert final.obs.shape == (1, arm.OBS_SIZE) and (cost > 0).all()
    np.testing.assert_allclose(-ret, cost, rtol=1e-4)
    assert np.asarray(final.done).all()
    assert {"place_error_m", "success"} <= set(final.metrics)
