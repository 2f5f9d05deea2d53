"""The MJX parking environment (issue 5): reset/step, scenes, sensors, collisions."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wormjax.tasks.parking.env import make_task, reset, step


@pytest.fixture(scope="module")
def env():
    task = make_task()
    roll = jax.jit(lambda st, a: jax.lax.fori_loop(0, 50, lambda _, x: step(task, x, a), st))
    return task, jax.jit(reset), roll, jax.jit(step)


def test_reset_is_deterministic_and_randomises_the_scene(env):
    task, r, _, _ = env
    a, b, c = r(task, jax.random.key(0)), r(task, jax.random.key(0)), r(task, jax.random.key(1))
    np.testing.assert_array_equal(np.asarray(a.body_pos), np.asarray(b.body_pos))
    assert not np.array_equal(np.asarray(a.body_pos), np.asarray(c.body_pos))
    car = [task.car_bodies[0], task.car_bodies[2]]
    spot = np.asarray(c.body_pos)[car[1], 0] - np.asarray(c.body_pos)[car[0], 0]
    default = (
        np.asarray(task.default_body_pos)[car[1], 0] - np.asarray(task.default_body_pos)[car[0], 0]
    )
    assert default <= spot <= default + task.config.gap_extra_m
    assert a.obs.shape == (17,) and np.allclose(np.asarray(a.obs)[:3], 0.0, atol=1e-6)


def test_step_drives_and_senses(env):
    task, r, roll, _ = env
    st = r(task, jax.random.key(0))
    a = roll(st, jnp.array([0.5, 0.0]))  # 0.5 s
    x, y, yaw = np.asarray(a.obs)[:3]
    assert 0.15 < x < 0.3 and abs(y) < 0.01 and abs(yaw) < 0.01 and int(a.t) == 50
    b = roll(st, jnp.array([0.5, 0.0]))
    np.testing.assert_array_equal(np.asarray(a.obs), np.asarray(b.obs))  # deterministic
    ranges = np.asarray(a.obs)[3:13]  # 9 rays and the filtered range
    assert np.all(ranges >= 0) and np.all(ranges <= 3.0)
    assert np.asarray(a.obs)[13] == 0.0 and np.all(np.asarray(a.obs)[14:] == 0.0)  # no spot yet


def test_collisions_are_counted(env):
    task, r, _, one = env
    st = r(task, jax.random.key(0))
    free = one(task, st, jnp.zeros(2))
    assert int(free.collisions) == 0
    # put the rover half into the row of parked cars (their near faces are at y = -0.75 m)
    car = np.asarray(st.body_pos)[task.car_bodies[1]]
    qpos = st.data.qpos.at[0].set(float(car[0])).at[1].set(-0.7)
    hit = one(task, dataclasses.replace(st, data=st.data.replace(qpos=qpos)), jnp.zeros(2))
    assert int(hit.collisions) == 1
