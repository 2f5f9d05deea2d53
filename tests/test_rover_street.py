"""The parking street (wormjax.tasks.rover): geometry, scenes, sensors, locator, latency, and the
scripted controller's behaviour on MuJoCo's C engine (one small MJX agreement test)."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wormjax.envs.mujoco_engine import full_state, physics_from_state
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover import robot
from wormjax.tasks.rover.episodes import run_episodes
from wormjax.tasks.rover.geometry import corners, ray_box, separation
from wormjax.tasks.rover.locator import locator_start, locator_step
from wormjax.tasks.rover.scripted import scripted_policy
from wormjax.tasks.rover.street import (
    BAND_M,
    ROBOT_LENGTH_M,
    TEST_RANGES,
    TRAIN_RANGES,
    SceneRanges,
    draw_scenes,
    scene_key,
)

DEV_SEED = 123  # the seed the scripted controller's set points were developed on (train split)


@pytest.fixture(scope="module")
def env():
    return rv.make_env(TRAIN_RANGES)


def box(cx, cy, th, hl, hw):
    return jnp.asarray([cx, cy, th, hl, hw], jnp.float32)


def test_separation_of_boxes():
    a = box(0, 0, 0, 1, 0.5)
    assert float(separation(a, box(3, 0, 0, 1, 0.5))) == pytest.approx(1.0, abs=1e-6)
    assert float(separation(a, box(0, 1.2, 0, 1, 0.5))) == pytest.approx(0.2, abs=1e-6)
    assert float(separation(a, box(1.5, 0, 0, 1, 0.5))) < 0  # overlapping
    # a rotated box whose corner reaches into the other
    assert float(separation(a, box(2.0, 0, np.pi / 4, 1, 0.5))) < 0
    c = np.asarray(corners(box(1, 2, np.pi / 2, 0.5, 0.25)))
    assert np.allclose(sorted(c[:, 0]), [0.75, 0.75, 1.25, 1.25], atol=1e-6)


def test_ray_against_a_box():
    b = box(0, -1, 0, 1, 0.5)  # y from -1.5 to -0.5
    down = jnp.asarray([0.0, -1.0])
    assert float(ray_box(jnp.zeros(2), down, b, 4.0)) == pytest.approx(0.5, abs=1e-6)
    assert float(ray_box(jnp.asarray([2.0, 0.0]), down, b, 4.0)) == 4.0  # misses
    assert float(ray_box(jnp.zeros(2), -down, b, 4.0)) == 4.0  # behind the ray


def test_the_rear_sonars_see_a_narrow_obstacle_straight_behind():
    """A 0.3 m box 0.45 m behind the rear, on the centre line, is in both rear sonar pairs' view
    (the P3-AT's 10 and 30 deg transducers sit 27 and 79 mm off the centre line), and an
    empty street reads the sonars' maximum range."""
    from wormjax.tasks.rover.sensors import SONAR_MAX_M, read_ranges
    from wormjax.tasks.rover.street import ROBOT_HALF_LENGTH_M

    quiet = dataclasses.replace(TRAIN_RANGES, range_noise_m=0.0, range_noise_frac=0.0, dropout=0.0)
    pose = jnp.asarray([0.0, 0.0, 0.3])
    d = ROBOT_HALF_LENGTH_M + 0.45 + 0.15
    behind = box(-d * np.cos(0.3), -d * np.sin(0.3), 0.3, 0.15, 0.15)[None]
    _, left, right = np.asarray(read_ranges(pose, behind, jax.random.key(0), quiet))
    assert 0.45 < left < 0.5 and 0.45 < right < 0.5
    far = box(1e3, 1e3, 0.0, 0.15, 0.15)[None]
    assert np.allclose(read_ranges(pose, far, jax.random.key(0), quiet)[1:], SONAR_MAX_M)


def test_scenes_stay_in_their_ranges_and_splits_differ():
    n = 256
    s = draw_scenes(scene_key(5, "train"), n, TRAIN_RANGES, rv.CTRL_DT_S)
    spot_len = np.asarray(s.spot[:, 1] - s.spot[:, 0]) / ROBOT_LENGTH_M
    assert spot_len.min() >= 1.8 - 1e-5 and spot_len.max() <= 2.3 + 1e-5
    assert np.ptp(spot_len) > 0.4  # the spot length really varies
    heading = np.rad2deg(np.asarray(s.start[:, 2]))
    assert np.abs(heading).max() <= 5.0 + 1e-4 and np.ptp(heading) > 8
    lat = np.asarray(s.latency_ticks)
    assert lat.min() >= 0 and lat.max() <= 15 and len(set(lat.tolist())) > 10
    assert np.allclose(np.asarray(s.target[:, 1]), -BAND_M / 2)
    t = draw_scenes(scene_key(5, "test"), n, TEST_RANGES, rv.CTRL_DT_S)
    assert not np.allclose(np.asarray(s.spot), np.asarray(t.spot))
    assert TEST_RANGES.covers(TRAIN_RANGES)
    assert not SceneRanges(heading_deg=(-1.0, 1.0)).covers(TRAIN_RANGES)
    with pytest.raises(ValueError, match="split"):
        scene_key(5, "validation")
    with pytest.raises(ValueError, match="heading_deg"):
        SceneRanges(heading_deg=(5.0, -5.0))
    with pytest.raises(ValueError, match="dropout"):
        SceneRanges(dropout=1.5)
    with pytest.raises(ValueError, match="range_noise_m"):
        SceneRanges(range_noise_m=float("nan"))


def test_the_locator_flags_a_long_gap_not_a_short_one():
    """A synthetic drive along a row at 0.4 m from it: a 0.3 m gap, then a 1.0 m one."""
    edges = [(0.0, 1.0), (1.3, 2.3), (3.3, 5.0)]  # cars' x spans; gaps 0.3 and 1.0 m

    def reading(x):
        beside = any(lo <= x <= hi for lo, hi in edges)
        return 0.4 if beside else 1.2

    pose = jnp.asarray([0.2, 0.0, 0.0])
    loc = locator_start(jnp.float32(reading(0.2)), pose)
    xs = np.arange(0.2, 4.5, 0.004, dtype=np.float32)
    readings = np.asarray([reading(x) for x in xs], np.float32)
    poses = np.stack([xs, 0 * xs, 0 * xs], axis=1)

    def scan(loc, inputs):
        loc = locator_step(loc, inputs[0], inputs[1])
        return loc, loc.found

    loc, found = jax.jit(lambda s, r, p: jax.lax.scan(scan, s, (r, p)))(loc, readings, poses)
    found = np.asarray(found)
    found_at = xs[np.argmax(found)] if found.any() else None
    assert found_at is not None and 3.3 < found_at < 3.4
    # the target: the long gap's centre, BAND_M / 2 inside the row's edge (0.4 m + the beam's
    # offset from the centre below the rover), parallel to the row
    from wormjax.tasks.rover.sensors import LIDAR

    row_y = LIDAR.origin[1] - 0.4
    assert np.allclose(np.asarray(loc.target), [2.8, row_y - BAND_M / 2, 0.0], atol=0.02)


def test_latency_delays_the_command(env):
    s = draw_scenes(scene_key(0, "train"), 1, TRAIN_RANGES, rv.CTRL_DT_S)
    scene = jax.tree.map(lambda a: a[0], s)
    scene = dataclasses.replace(scene, latency_ticks=jnp.int32(3))
    model = robot.load_model()
    physics = physics_from_state(
        model, full_state(model, np.asarray(rv.start_qpos(env, scene))[None])
    )
    physics = jax.tree.map(lambda a: a[0], physics)
    state = jax.jit(lambda sc, ph: rv.start_state(env, sc, ph))(scene, physics)
    control = jax.jit(rv.control)
    out = []
    for k in range(6):
        state, ctrl = control(state, jnp.asarray([0.5 if k == 0 else 0.0, 0.0]))
        out.append(float(ctrl[0]))
        state = dataclasses.replace(state, t=state.t + 1)
    assert out[:3] == [0.0, 0.0, 0.0] and out[3] > 0 and out[4] == 0.0


@pytest.fixture(scope="module")
def scripted_run(env):
    scenes = draw_scenes(scene_key(DEV_SEED, "train"), 6, TRAIN_RANGES, rv.CTRL_DT_S)
    return scenes, run_episodes(env, scripted_policy(), scenes, "mujoco", record=True)


def test_the_scripted_controller_parks_on_the_c_engine(scripted_run):
    _, (m, rec) = scripted_run
    assert m["flagged"].all() and not m["contact"].any()
    assert m["parked"].all(), m
    assert m["position_error_m"].max() < 0.08 and m["heading_error_deg"].max() < 6
    # it reversed into the spot: the heading swung by more than 45 deg on the way
    assert np.abs(rec["pose"][:, :, 2]).max() > np.deg2rad(45)
    # odometry drifts, but by centimetres
    assert m["odometry_error_m"].max() < 0.15


@pytest.mark.slow
def test_contact_freezes_the_episode(env):
    """Driving straight into the row: a contact, and the state stops changing."""
    scenes = draw_scenes(scene_key(1, "train"), 2, TRAIN_RANGES, rv.CTRL_DT_S)
    from wormjax.rollout import Policy

    into_row = Policy(lambda: jnp.zeros(()), lambda c, obs: (c, jnp.asarray([0.3, -0.8])))
    m, rec = run_episodes(env, into_row, scenes, "mujoco", ticks=600, record=True)
    assert m["contact"].all() and not m["parked"].any()
    assert (m["min_clearance_m"] <= 0).all()
    assert np.allclose(rec["pose"][:, -1], rec["pose"][:, -50])


@pytest.mark.slow
def test_mjx_and_the_c_engine_agree(env):
    """The same scenes and policy on both simulators, 150 ticks of the search (straight driving,
    the locator on): the true poses agree to a millimetre or so."""
    scenes = draw_scenes(scene_key(DEV_SEED, "train"), 2, TRAIN_RANGES, rv.CTRL_DT_S)
    policy = scripted_policy()
    _, a = run_episodes(env, policy, scenes, "mjx", ticks=150, record=True)
    _, b = run_episodes(env, policy, scenes, "mujoco", ticks=150, record=True)
    assert np.abs(a["pose"][:, :, :2] - b["pose"][:, :, :2]).max() < 5e-3
    assert np.abs(a["obs"] - b["obs"]).max() < 0.05


@pytest.mark.slow
def test_avoidance_scenes_place_and_remove_the_obstacle():
    """The obstacle appears behind the reversing rover (it stops for it in some scene) and the
    first half of the scenes are those where it is taken away."""
    from wormjax.tasks.rover.episodes import avoidance_summary, run_avoidance

    scenes = draw_scenes(scene_key(DEV_SEED, "train"), 4, TRAIN_RANGES, rv.CTRL_DT_S)
    m = run_avoidance(TRAIN_RANGES, scripted_policy(), scenes, "mujoco")
    assert m["removed"].tolist() == [True, True, False, False]
    assert m["flagged"].all() and m["stopped"].any()
    out = avoidance_summary(m, TRAIN_RANGES)
    assert out["scenes"] == 4 and 0.0 <= out["stopped_rate"] <= 1.0
    assert out["min_clearance_m"] == pytest.approx(float(m["min_clearance_m"].min()))
    # the obstacle alone: it was there in every scene, it is one of the boxes the clearance covers,
    # and a rover that stopped for it stopped short of it
    obstacle = m["min_obstacle_clearance_m"]
    assert (obstacle < 1.0).all() and (obstacle >= m["min_clearance_m"]).all()
    assert (obstacle[m["stopped"] & ~m["contact"]] > 0.0).all()
    assert out["min_obstacle_clearance_m"] == pytest.approx(float(obstacle.min()))


def test_the_avoidance_obstacle_appears_only_in_free_space():
    """A box in the lane may appear; one reaching into the curb, or within OBSTACLE_FREE_M of a
    parked car's side, may not."""
    scene = jax.tree.map(
        lambda a: a[0], draw_scenes(scene_key(DEV_SEED, "train"), 1, TRAIN_RANGES, rv.CTRL_DT_S)
    )
    car = np.asarray(scene.cars[0])  # (x, y, heading, half length, half width)
    assert bool(rv.in_free_space(scene, box(car[0], 1.0, 0.0, 0.15, 0.15)))
    assert not bool(rv.in_free_space(scene, box(car[0], -BAND_M, 0.0, 0.15, 0.15)))
    near = car[1] + car[4] + 0.15 + 0.5 * rv.OBSTACLE_FREE_M  # its face half the margin away
    assert not bool(rv.in_free_space(scene, box(car[0], near, 0.0, 0.15, 0.15)))
    clear = car[1] + car[4] + 0.15 + 1.5 * rv.OBSTACLE_FREE_M
    assert bool(rv.in_free_space(scene, box(car[0], clear, 0.0, 0.15, 0.15)))


def test_the_avoidance_obstacle_waits_until_the_rover_reverses_straight():
    """A rover that drives on after the flag (as ``pull_up`` does towards an arc start ahead)
    and then backs up fast meets the obstacle AVOIDANCE_APPEAR_TICKS after it starts reversing,
    not after the flag; one that reverses turning (as in ``arc_in``) meets it only once it
    reverses straight, and then in its path; one that backs up slowly (as ``pull_up``) or never
    reverses never meets it."""
    from wormjax.rollout import Policy
    from wormjax.tasks.rover.episodes import AVOIDANCE_APPEAR_TICKS, _avoidance_env

    found, speed = rv.obs_index("spot_found"), rv.obs_index("speed_mps")
    turn_until = 120 + 250  # ticks from the flag

    def after_flag(v_mps, w_radps=0.0):
        # search at 0.3 m/s; from the flag on, 0.1 m/s for 1.2 s, then v_mps (fast enough to back
        # up, rv.BACKING_MPS), turning at w_radps for 2.5 s (a carried tick count)
        def act(since, obs):
            since = jnp.where(obs[found] > 0.5, since + 1, since)
            v = jnp.where(since == 0, 0.3, jnp.where(since < 120, 0.1, v_mps))
            w = jnp.where((since >= 120) & (since < turn_until), w_radps, 0.0)
            return since, jnp.stack([v, w])

        return Policy(lambda: jnp.zeros((), jnp.int32), act)

    env = _avoidance_env(TRAIN_RANGES, -1)
    scenes = draw_scenes(scene_key(DEV_SEED, "train"), 1, TRAIN_RANGES, rv.CTRL_DT_S)
    _, rec = run_episodes(env, after_flag(-0.25), scenes, "mujoco", ticks=1000, record=True)
    o, appear = rec["obs"][0], rec["appear_tick"][0]
    flag = int(np.argmax(o[:, found] > 0.5))
    reversing = int(np.argmax(o[:, speed] < -rv.REVERSING_MPS))  # EnvState.reverse_tick
    assert reversing > flag + 120  # it drove on after the flag
    assert appear[-1] == reversing + AVOIDANCE_APPEAR_TICKS
    assert (appear[: appear[-1] - 1] == -1).all()  # the tick before, it was not there
    # turning right while reversing swings the rear into the lane, away from the cars
    m, rec = run_episodes(env, after_flag(-0.25, -0.6), scenes, "mujoco", ticks=1000, record=True)
    assert not m["contact"][0]
    turned = rec["appear_tick"][0][-1]
    # not during the turn, but once the turn is over (the latency and the wheels' spin-down)
    assert flag + turn_until < turned < flag + turn_until + 40
    yaw = np.gradient(np.unwrap(rec["pose"][0][:, 2])) / rv.CTRL_DT_S
    assert np.abs(yaw[flag + 300 : flag + turn_until]).min() > rv.STRAIGHT_RADPS  # it turned
    for v_mps in (0.1, -0.1):
        m, _ = run_episodes(env, after_flag(v_mps), scenes, "mujoco", ticks=1000)
        assert m["min_obstacle_clearance_m"][0] > 1.0  # never there
