"""The joint-space arm environment of issue 19 (wormjax.tasks.arm.env, .scenes): scenes, sensing,
the physics of a pick-and-place on MuJoCo's C engine and its agreement with MJX."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wormjax.tasks.arm import env as E
from wormjax.tasks.arm.episodes import run_episodes
from wormjax.tasks.arm.kinematics import TIMELINE
from wormjax.tasks.arm.scenes import (
    A_CENTRE_M,
    B_CENTRE_M,
    MAX_REACH_M,
    MIN_REACH_M,
    TEST_RANGES,
    ArmSceneRanges,
    draw_scenes,
    scene_key,
)
from wormjax.tasks.arm.scripted import scripted_policy


@functools.lru_cache(maxsize=1)
def _env():
    return E.make_env(ranges=TEST_RANGES)


@functools.lru_cache(maxsize=2)
def _scripted_on_c(n: int, seed: int):
    """The scripted manoeuvre in ``n`` test scenes of ``seed`` on the C engine."""
    scenes = draw_scenes(scene_key(seed, "test"), n, TEST_RANGES)
    metrics, rec = run_episodes(_env(), scripted_policy(), scenes, "mujoco", record=True)
    return scenes, metrics, rec


def test_scenes_lie_in_their_squares_in_reach_and_apart():
    for side in (0.1, 0.2, 0.3):
        ranges = ArmSceneRanges(workspace_m=side)
        s = draw_scenes(scene_key(0, "train"), 256, ranges)
        for place, centre in ((s.place_a, A_CENTRE_M), (s.place_b, B_CENTRE_M)):
            xy = np.asarray(place[:, :2])
            assert np.all(np.abs(xy - np.asarray(centre)) <= side / 2 + 1e-6)
            r = np.linalg.norm(xy, axis=1)
            assert np.all((r >= MIN_REACH_M - 1e-6) & (r <= MAX_REACH_M + 1e-6))
            assert np.allclose(np.asarray(place[:, 2]), 0.015)
        sep = np.linalg.norm(np.asarray(s.place_a[:, :2] - s.place_b[:, :2]), axis=1)
        assert sep.min() >= ranges.min_separation_m - 1e-6
        # the squares are covered, not a corner of them
        spread = np.ptp(np.asarray(s.place_a[:, 0]))
        assert spread > 0.8 * side or side == 0.3  # the 30 cm square is cut by the reach
        for name in ("mass", "friction", "yaw"):
            lo, hi = getattr(ranges, name if name != "yaw" else "yaw_rad")
            v = np.asarray(getattr(s, name))
            assert v.min() >= lo and v.max() <= hi and np.ptp(v) > 0.5 * (hi - lo)
        assert np.abs(np.asarray(s.bias_a)).max() <= ranges.position_bias_m + 1e-7


def test_train_and_test_scenes_differ_and_repeat():
    a = draw_scenes(scene_key(3, "train"), 4, TEST_RANGES)
    b = draw_scenes(scene_key(3, "test"), 4, TEST_RANGES)
    c = draw_scenes(scene_key(3, "test"), 4, TEST_RANGES)
    assert not np.allclose(np.asarray(a.place_a), np.asarray(b.place_a))
    np.testing.assert_array_equal(np.asarray(b.place_a), np.asarray(c.place_a))


@pytest.mark.parametrize(
    "changes, field",
    [
        ({"workspace_m": 0.0}, "workspace_m"),
        ({"workspace_m": 0.5}, "workspace_m"),
        ({"mass": (1.2, 0.8)}, "mass"),
        ({"friction": (0.0, 1.0)}, "friction"),
        ({"position_noise_m": -0.001}, "position_noise_m"),
    ],
)
def test_bad_scene_ranges_name_the_field(changes, field):
    with pytest.raises(ValueError, match=f"ArmSceneRanges.{field}"):
        ArmSceneRanges(**changes)


def test_fold_yaw():
    y = jnp.linspace(-4.0, 4.0, 101)
    f = np.asarray(E.fold_yaw(y))
    assert np.all((f >= -np.pi / 4 - 1e-6) & (f < np.pi / 4 + 1e-6))
    # folding keeps the angle modulo 90 degrees
    k = (np.asarray(y) - f) / (np.pi / 2)
    np.testing.assert_allclose(k, np.round(k), atol=1e-4)


def test_scripted_pick_and_place_holds_the_cube_through_the_carry_on_the_c_engine():
    """The physics can do the task: the offline-IK script places the cube in every scene (with
    yaw, mass and friction varied), and the pads hold it, lifted, through the whole carry."""
    scenes, metrics, rec = _scripted_on_c(6, 11)
    assert metrics["success"].all(), metrics["place_error_m"]
    assert not metrics["grasped"].any()
    ends = {name: t for name, t, _, _ in TIMELINE}
    dt = _env().config.ctrl_dt_s
    carry = slice(round(ends["lift_a"] / dt) + 20, round(ends["carry"] / dt))
    assert rec["held"][:, carry].all()
    assert (rec["obj"][:, carry, 2] > 0.06).all()
    # at the start the cube rests at A, turned by the scene's yaw
    np.testing.assert_allclose(rec["obj"][:, 0], np.asarray(scenes.place_a), atol=2e-3)


def test_sensed_positions_carry_the_scene_bias_and_the_tick_noise():
    """While the cube rests at A (before the grasp), the camera's reading minus the truth has the
    scene's bias as its mean and the configured noise as its spread."""
    scenes, _, rec = _scripted_on_c(6, 11)
    at = E.obs_index(("object_x", "object_y", "object_z"))
    rest = slice(0, 150)
    err = rec["obs"][:, rest, at] - rec["obj"][:, rest]  # the cube rests: before = after the tick
    np.testing.assert_allclose(err.mean(axis=1), np.asarray(scenes.bias_a), atol=6e-4)
    np.testing.assert_allclose(err.std(axis=1), TEST_RANGES.position_noise_m, rtol=0.25)
    b = rec["obs"][:, :, E.obs_index(("b_x", "b_y"))] - np.asarray(scenes.place_b)[:, None, :2]
    np.testing.assert_allclose(b.mean(axis=1), np.asarray(scenes.bias_b), atol=6e-4)
    # the polar readings are the same readings about the shoulder axis (the origin)
    for p in ("object", "b"):
        x, y, r, bearing = (
            rec["obs"][..., E.obs_index(f"{p}_{q}")] for q in ("x", "y", "range", "bearing")
        )
        np.testing.assert_allclose(r, np.hypot(x, y), rtol=1e-5)
        np.testing.assert_allclose(bearing, np.arctan2(y, x), atol=1e-5)


@pytest.mark.slow
def test_mjx_starts_where_the_c_engine_starts():
    """Both simulators see the same observations at the start of a scene: MJX's forward pass and
    the C engine's mj_forward of the same start qpos through the one shared sensing function."""
    import mujoco

    from wormjax.envs.mujoco_engine import Physics

    env = _env()
    scenes = draw_scenes(scene_key(11, "test"), 1, TEST_RANGES)
    scene = jax.tree.map(lambda a: a[0], scenes)
    s = jax.jit(functools.partial(E.reset, env))(scene)
    model = E.scene_models(env, scenes)[0]
    data = mujoco.MjData(model)
    data.qpos[:] = np.asarray(E.start_qpos(env, scene))
    mujoco.mj_forward(model, data)
    f32 = functools.partial(jnp.asarray, dtype=jnp.float32)
    physics = Physics(f32(data.qpos), f32(data.qvel), f32(data.sensordata), f32(data.time))
    c_start = E.start_state(env, scene, physics)
    np.testing.assert_allclose(np.asarray(s.obs), np.asarray(c_start.obs), atol=1e-5)
    np.testing.assert_allclose(np.asarray(s.obj), np.asarray(scene.place_a), atol=1e-5)


@pytest.mark.slow
def test_mjx_and_the_c_engine_agree_on_the_scripted_manoeuvre():
    """The scripted manoeuvre in MJX (CPU) gives the C engine's verdict in the same scenes, the
    cube within 1.5 cm."""
    scenes, metrics, _ = _scripted_on_c(6, 11)
    part = jax.tree.map(lambda a: a[:3], scenes)
    m, _ = run_episodes(_env(), scripted_policy(), part, "mjx")
    np.testing.assert_array_equal(np.asarray(m["success"]), metrics["success"][:3])
    err = np.abs(np.asarray(m["place_error_m"]) - metrics["place_error_m"][:3])
    assert err.max() < 0.015, err


def test_the_scene_models_of_both_simulators_agree_on_the_mass_constants():
    """A scene's cube mass reaches the constants MuJoCo derives from it alike in MJX's
    ``scene_model`` and the C engine's ``scene_models`` (which reruns ``mj_setConst``): the
    subtree masses, ``body_invweight0``, ``dof_invweight0`` and ``dof_M0``."""
    env = _env()
    scenes = draw_scenes(scene_key(12, "test"), 3, TEST_RANGES)
    assert np.ptp(np.asarray(scenes.mass)) > 0.05  # the scenes do scale the mass
    for i, c_model in enumerate(E.scene_models(env, scenes)):
        mjx_model = E.scene_model(env, jax.tree.map(lambda a, i=i: a[i], scenes))
        for field in (
            "body_mass",
            "body_inertia",
            "body_subtreemass",
            "body_invweight0",
            "dof_invweight0",
            "dof_M0",
            "geom_friction",
        ):
            np.testing.assert_allclose(
                np.asarray(getattr(mjx_model, field)),
                getattr(c_model, field),
                rtol=2e-6,
                err_msg=field,
            )


# A released cube tumbling onto the table (a development scene of the trained controller, the
# cube's mass scaled by 0.821): the state at which the C engine blew its free joint up (1.7e3
# rad/s within 40 steps) while the scene models kept the nominal body_subtreemass.
_TUMBLE_QPOS = [-0.49099657, 0.69441139, -8.5502e-05, 1.48813079, -1.4337e-05, 0.92304544,
                -0.62259888, 0.02812022, 0.0280894, 0.34706461, -0.20778414, 0.02442379,
                -0.49247303, 0.7478383, 0.35429872, -0.26959342]  # fmt: skip
_TUMBLE_QVEL = [-0.03329241, -0.056625, -0.00038514, 0.02485419, -0.00025566, 0.02654037,
                0.08229346, 0.05138882, 0.0486586, 0.71567279, -0.63991191, -0.19475568,
                -6.23139852, 33.58032355, -2.27718841]  # fmt: skip
_TUMBLE_CTRL = [-0.49115562, 0.66183203, 0.0, 1.47551596, 0.0, 0.92356467, -0.61873311,
                0.02818682]  # fmt: skip


def test_a_tumbling_released_cube_stays_bounded_on_the_c_engine():
    """From :data:`_TUMBLE_QPOS`, in a scene model with that mass, the C engine keeps the cube's
    speed near where it started (the fixed blow-up: tumbling cube, corner-sphere contacts,
    implicitfast's free-body terms fed a stale subtree mass)."""
    import mujoco

    env = _env()
    scenes = draw_scenes(scene_key(12, "test"), 1, TEST_RANGES)
    scenes = scenes.__class__(**{**vars(scenes), "mass": jnp.full((1,), 0.8212916)})
    model = E.scene_models(env, scenes)[0]
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:], data.ctrl[:] = _TUMBLE_QPOS, _TUMBLE_QVEL, _TUMBLE_CTRL
    dofs = slice(env.object_dof, env.object_dof + 6)
    peak = 0.0
    for _ in range(40):
        mujoco.mj_step(model, data)
        peak = max(peak, float(np.abs(data.qvel[dofs]).max()))
    assert peak < 60.0, peak  # rad/s or m/s; it starts at 33.6 rad/s
