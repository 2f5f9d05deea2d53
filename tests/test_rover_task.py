"""The rover's parking controller and task (wormjax.tasks.rover.controller / task): the circuit's
structure, its sensors and reflexes, its behaviour on MuJoCo's C engine, the MJX training cost,
and the ``run`` / ``evaluate`` / ``render`` commands."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wormjax.circuit.circuit import Role
from wormjax.controllers.base import controller_init, controller_step
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.controller import (
    ARC_START_SLOPE,
    ARC_START_X_M,
    MOTORS,
    PRIMITIVES,
    PULL_FORWARD,
    SENSORS,
    controller_sizes,
    make_rover_controller,
    rover_sensors,
)
from wormjax.tasks.rover.episodes import run_episodes
from wormjax.tasks.rover.street import TRAIN_RANGES, draw_scenes, scene_key
from wormjax.tasks.rover.task import RoverParkingTask, episode_cost

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "experiments" / "mjx_parking.toml"
DEV_SEED = 123  # the seed the design weights were set on (train split)


@pytest.fixture(scope="module")
def controller():
    return make_rover_controller()


def obs(**values) -> jnp.ndarray:
    o = np.zeros(rv.OBS_SIZE, np.float32)
    o[rv.obs_index(("sonar_left_m", "sonar_right_m"))] = 3.0
    for k, v in values.items():
        o[rv.obs_index(k)] = v
    return jnp.asarray(o)


def settle(controller, o, ticks=200):
    v = controller_init(controller, controller.params)
    for _ in range(ticks):
        v, action = controller_step(controller, controller.params, v, o)
    return v, np.asarray(action)


def test_every_synapse_says_why_and_only_the_trajectory_trains(controller):
    c = controller.circuit
    sizes = controller_sizes(controller)
    assert sizes == {"neurons": 47, "synapses": c.n_synapses, "trainable": 100}
    names = [n.name for n in c.neurons]
    assert [names[i] for i in c.neurons_with_role(Role.MOTOR)] == list(MOTORS)
    assert set(PRIMITIVES) | {"search"} == {names[i] for i in c.neurons_with_role(Role.COMMAND)}
    for s in c.synapses:
        assert s.origin and s.rule in (1, 2, 3, 4, 5)
        if s.trainable:
            assert 0.0 <= s.w <= 2.0
    fixed = {(names[s.pre], names[s.post]) for s in c.synapses if not s.trainable}
    assert ("sonar_left", "backward") in fixed and ("spot_found", "search") in fixed
    assert len(fixed) == c.n_synapses - 100


def test_sensors_read_the_conditions_by_name():
    f = np.asarray(rover_sensors(obs(spot_found=1.0, x_m=0.1, y_m=1.0, theta_rad=0.0)))
    s = dict(zip(SENSORS, f))
    assert s["spot_found"] == 1.0
    # 0.1 m is 0.5 m short of the arc's start (ARC_START_X_M + slope y): pull_up drives forward
    assert s["q_off_start"] == 1.0 and s["short_of_start"] == 1.0
    ahead = dict(zip(SENSORS, np.asarray(rover_sensors(obs(spot_found=1.0, x_m=0.9, y_m=1.0)))))
    assert ahead["q_off_start"] > 0.5  # flagged past the start: pull_up backs up
    assert ahead["short_of_start"] == 0.0
    at = dict(zip(SENSORS, np.asarray(rover_sensors(obs(spot_found=1.0, x_m=0.59, y_m=1.0)))))
    assert at["q_off_start"] < 0.5 and at["short_of_start"] > 0.0  # within ARC_START_TOL_M
    assert s["q_turn_in"] == 1.0 and s["q_above"] == 1.0
    assert s["hold_left"] == s["hold_right"] == 0.0
    assert s["aim_left"] > 0.0 and s["aim_right"] == 0.0  # the rear aims further left
    assert s["sonar_left"] == s["sonar_right"] == 0.0
    near = dict(zip(SENSORS, np.asarray(rover_sensors(obs(sonar_left_m=0.05)))))
    assert near["sonar_left"] == 1.0 and near["sonar_right"] == 0.0


def test_search_drives_forward_and_a_close_sonar_stops_reversing(controller):
    _, action = settle(controller, obs())
    assert action[0] == pytest.approx(0.4, abs=0.02) and abs(action[1]) < 0.02
    # the design's back_in alone: potentials with only back_in on, then sonar ranges
    names = controller.structure.names
    params = controller.params
    speeds = []
    for r in (3.0, 0.3, 0.2, 0.05):
        o = obs(sonar_left_m=r, sonar_right_m=r, spot_found=1.0, x_m=0.3, y_m=0.5, theta_rad=0.9)
        v = controller_init(controller, params).at[names.index("back_in")].set(-22.0)
        for _ in range(100):
            v, a = controller_step(controller, params, v, o)
            v = v.at[names.index("back_in")].set(-22.0)
        speeds.append(float(a[0]))
    assert speeds[0] < -0.2 and speeds[0] < speeds[1] < speeds[2] < speeds[3] <= 0.0
    assert speeds[3] > -0.02  # stopped


def test_blocked_at_the_exit_line_back_in_turns_out_but_not_far_above_it(controller):
    # back_in held on; the sonars read the curb (0.12 m) or the avoidance obstacle (0.10 m)
    names = controller.structure.names
    params = controller.params

    def settled(y_m, sonar_m):
        o = obs(
            sonar_left_m=sonar_m, sonar_right_m=sonar_m, spot_found=1.0, x_m=-0.03, y_m=y_m,
            theta_rad=1.25,
        )  # fmt: skip
        v = controller_init(controller, params).at[names.index("back_in")].set(-22.0)
        for _ in range(150):
            v, _ = controller_step(controller, params, v, o)
            v = v.at[names.index("back_in")].set(-22.0)
        return float(v[names.index("t_deep")]), float(v[names.index("arc_out")])

    trigger, arc_out = settled(0.08, 0.12)  # 3 cm above the exit line, blocked by the curb
    assert trigger > -40.0 and arc_out > -40.0
    trigger, arc_out = settled(0.08, 3.0)  # the same, nothing behind: back_in goes on
    assert trigger < -40.0 and arc_out < -40.0
    trigger, arc_out = settled(0.85, 0.10)  # where the obstacle stops it: it waits
    assert trigger < -42.0 and arc_out < -40.0


def _held(controller, primitive, o, ticks=150):
    """Settle with ``primitive`` held on (its latch at -22 mV): the last potentials and action."""
    names = controller.structure.names
    v = controller_init(controller, controller.params).at[names.index(primitive)].set(-22.0)
    for _ in range(ticks):
        v, a = controller_step(controller, controller.params, v, o)
        v = v.at[names.index(primitive)].set(-22.0)
    return v, np.asarray(a)


def test_pull_up_backs_up_to_the_arc_start_and_then_hands_over(controller):
    names = controller.structure.names
    start = ARC_START_X_M + ARC_START_SLOPE * 1.0  # the arc's start at y = 1 m
    past = obs(spot_found=1.0, x_m=start + 0.15, y_m=1.0, theta_rad=0.0)
    v, a = _held(controller, "pull_up", past)
    assert a[0] == pytest.approx(-0.1, abs=0.02) and abs(a[1]) < 0.02  # reversing, straight
    assert float(v[names.index("t_pulled")]) < -42.0  # not at the start yet
    turned = obs(spot_found=1.0, x_m=start + 0.15, y_m=1.0, theta_rad=0.1)
    assert _held(controller, "pull_up", turned)[1][1] < -0.1  # the heading hold turns back
    there = obs(spot_found=1.0, x_m=start - 0.01, y_m=1.0, theta_rad=0.0)
    assert float(_held(controller, "pull_up", there)[0][names.index("t_pulled")]) > -40.0


def test_pull_up_flagged_short_of_the_arc_start_drives_forward_to_it(controller):
    names = controller.structure.names
    start = ARC_START_X_M + ARC_START_SLOPE * 1.0
    for short in (0.2, 0.06):
        v, a = _held(controller, "pull_up", obs(spot_found=1.0, x_m=start - short, y_m=1.0))
        assert a[0] == pytest.approx(0.09, abs=0.02) and abs(a[1]) < 0.02  # forward, straight
        assert float(v[names.index("t_pulled")]) < -42.0  # the arc waits
    # within ARC_START_TOL_M of the start the trigger fires (and the arc turns)
    v, a = _held(controller, "pull_up", obs(spot_found=1.0, x_m=start - 0.02, y_m=1.0))
    assert float(v[names.index("t_pulled")]) > -40.0 and a[1] > 0.5
    # any other command holds the forward servo off
    v, a = _held(controller, "back_in", obs(spot_found=1.0, x_m=start - 0.2, y_m=1.0))
    assert float(v[names.index(PULL_FORWARD)]) < -60.0


def test_a_blocked_sonar_stops_arc_in_turning_but_not_centre_s_heading_hold(controller):
    free = obs(spot_found=1.0, x_m=0.5, y_m=1.0, theta_rad=0.3)
    blocked = obs(spot_found=1.0, x_m=0.5, y_m=1.0, theta_rad=0.3, sonar_left_m=0.1,
                  sonar_right_m=0.1)  # fmt: skip
    a = _held(controller, "arc_in", free)[1]
    assert a[0] == pytest.approx(-0.15, abs=0.03) and a[1] == pytest.approx(0.8, abs=0.1)
    a = _held(controller, "arc_in", blocked)[1]
    assert abs(a[0]) < 0.01 and abs(a[1]) < 0.01  # no reversing and no pivot
    # centre, turned right (theta < 0) with the car behind close: the hold still turns left
    right = obs(spot_found=1.0, x_m=0.0, y_m=0.0, theta_rad=-0.08, sonar_left_m=0.1,
                sonar_right_m=0.1)  # fmt: skip
    assert _held(controller, "centre", right)[1][1] > 0.1


@pytest.fixture(scope="module")
def design_run(controller):
    """Three dev scenes of the design weights on the C engine, recorded."""
    scenes = draw_scenes(scene_key(DEV_SEED, "train"), 3, TRAIN_RANGES, rv.CTRL_DT_S)
    task = RoverParkingTask.build(scenes=1)
    return run_episodes(
        rv.make_env(TRAIN_RANGES),
        task.policy(task.initial_vector()),
        scenes,
        "mujoco",
        record=True,
    )


def test_the_design_parks_with_its_commands_in_sequence(design_run, controller):
    metrics, rec = design_run
    assert metrics["parked"].all() and not metrics["contact"].any()
    names = controller.structure.names
    idx = [names.index(p) for p in ("search", *PRIMITIVES)]
    for scene in range(3):
        v = rec["policy"][scene][:, idx]
        starts = [int(np.argmax(v[:, k] > -40)) for k in range(1, len(idx))]
        assert all(v[:, k].max() > -40 for k in range(len(idx)))
        assert starts == sorted(starts), starts
        leader = np.argmax(v[starts[-1] + 20 :], axis=1)
        assert (leader == len(idx) - 1).all()  # stop stays the active command


@pytest.fixture(scope="module")
def small_task():
    return RoverParkingTask.build(scenes=2, seed=0, ticks=60)


@pytest.mark.slow
def test_mjx_population_cost_is_the_mean_episode_cost(small_task):
    x0 = small_task.initial_vector()
    pop = jnp.stack([x0, jnp.clip(x0 + 0.3, 0.0, 2.0)])

    @jax.jit
    def both(pop):  # one compile: the population's costs and particle 0's episodes by hand
        final = jax.vmap(lambda s: small_task._episode(small_task.env, pop[0], s, 60).state)(
            small_task.scenes
        )
        return small_task.population_cost(pop), jnp.mean(jax.vmap(episode_cost)(final))

    costs, by_hand = (np.asarray(a) for a in both(pop))
    assert costs.shape == (2,) and np.isfinite(costs).all()
    assert costs[0] == pytest.approx(float(by_hand), rel=1e-6)
    assert small_task.dim == 100 and small_task.to_circuit(x0).n_neurons == 47


def test_the_config_is_the_gpu_profile():
    from wormjax.experiments.config import load_config

    config = load_config(CONFIG)
    assert config.task.kind == "mjx_parking" and config.task.scenes >= 8
    assert config.memetic.pop_size >= 4096 and config.memetic.upper == 2.0


def _cli(*args, cwd=ROOT):
    return subprocess.run(
        [sys.executable, "-m", "wormjax", *args], capture_output=True, text=True, cwd=cwd
    )


@pytest.fixture(scope="module")
def design_npy(tmp_path_factory):
    path = tmp_path_factory.mktemp("rover") / "design.npy"
    np.save(path, np.asarray(RoverParkingTask.build(scenes=1).initial_vector()))
    return path


def test_evaluate_on_the_c_engine_prints_one_json_line(design_npy, tmp_path):
    per_scene = tmp_path / "scenes.jsonl"
    args = ["evaluate", str(CONFIG), "--params", str(design_npy), "--scenes", "2", "--seed", "1",
            "--simulator", "mujoco", "--per-scene", str(per_scene), "--json"]  # fmt: skip
    out = _cli(*args)
    assert out.returncode == 0, out.stderr[-2000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["simulator"] == "mujoco" and result["split"] == "test"
    for key in ("success_rate", "success_ci95", "collision_rate", "mean_position_error_m",
                "mean_heading_error_deg", "scene_ranges", "neurons", "trainable"):  # fmt: skip
        assert key in result
    lines = per_scene.read_text().splitlines()
    assert len(lines) == 2 and {"scene", "parked", "position_error_m"} <= set(json.loads(lines[0]))


def test_evaluate_rejects_an_unknown_simulator_in_one_line(design_npy):
    out = _cli("evaluate", str(CONFIG), "--params", str(design_npy), "--simulator", "bullet")
    assert out.returncode != 0
    assert "this task has mjx, mujoco" in out.stderr and "Traceback" not in out.stderr


def test_evaluate_rejects_a_malformed_params_file_in_one_line(tmp_path):
    bad = tmp_path / "bad.npy"
    bad.write_text("not an array")
    out = _cli("evaluate", str(CONFIG), "--params", str(bad), "--simulator", "mujoco")
    assert out.returncode != 0
    assert f"{bad}: not a .npy parameter vector" in out.stderr and "Traceback" not in out.stderr


@pytest.mark.slow
def test_run_renders_and_evaluates_the_cpu_profile(tmp_path):
    out = tmp_path / "run"
    args = ["run", str(CONFIG), "--out", str(out), "--set", "memetic.pop_size=4",
            "--set", "task.avoidance_scenes=0", "--set", "memetic.local_steps=1",
            "--set", "task.scenes=1", "--set", "task.ticks=50",
            "--set", "memetic.max_rounds=1", "--set", "output.progress=false"]  # fmt: skip
    done = _cli(*args)
    assert done.returncode == 0, done.stderr[-2000:]
    best = np.load(out / "best.npy")
    assert best.shape == (100,) and (best >= 0).all() and (best <= 2).all()
    done = _cli("render", str(out), "--seed", "3", "--every", "100", "--simulator", "mujoco")
    assert done.returncode == 0, done.stderr[-2000:]
    for name in ("episode.png", "commands.png", "episode.gif"):
        assert (out / name).stat().st_size > 0


@pytest.mark.slow
def test_avoidance_scenes_join_the_training_cost():
    from wormjax.tasks.rover.task import avoidance_cost

    task = RoverParkingTask.build(scenes=1, seed=0, ticks=1000, avoidance_scenes=2)
    x = task.initial_vector()

    @jax.jit
    def parts(x):
        park = task._episode(task.env, x, jax.tree.map(lambda a: a[0], task.scenes), 1000).state
        ends = [
            task._episode(env, x, jax.tree.map(lambda a: a[0], scenes), 1500).state
            for env, scenes in zip(task._avoidance_envs, task.avoidance)
        ]
        return task.cost(x), episode_cost(park), ends

    total, park, (removed, stays) = parts(x)
    assert bool(stays.obstacle[0] < 100.0)  # the obstacle appeared and stayed
    assert bool(removed.obstacle[0] > 100.0)  # ... or was taken away
    by_hand = (park + avoidance_cost(removed, True) + avoidance_cost(stays, False)) / 3
    assert float(total) == pytest.approx(float(by_hand), rel=1e-5)
    with pytest.raises(ValueError, match="even"):
        RoverParkingTask.build(scenes=1, avoidance_scenes=3)
