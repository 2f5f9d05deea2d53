"""The skid-steer Pioneer 3-AT of robots/p3at_skid (issue 18, item 1): C engine only, seconds."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from wormjax.tasks.rover import robot


@pytest.fixture(scope="module")
def model():
    return robot.load_model()


def _drive(m, v, w, seconds):
    d = mujoco.MjData(m)
    d.ctrl[:] = robot.wheel_speeds(np.float64(v), np.float64(w))
    n = int(round(seconds / m.opt.timestep))
    yaws = []
    for _ in range(n):
        mujoco.mj_step(m, d)
        yaws.append(robot.heading_rad(d.qpos))
    return d, np.unwrap(yaws)


def test_model_matches_datasheet(model):
    m = model
    assert m.nu == 4 and [m.actuator(i).name for i in range(4)] == list(robot.ACTUATOR_ORDER)
    chassis = m.body("chassis").id
    assert np.isclose(m.body_subtreemass[chassis], robot.MASS_KG)
    box = m.geom("chassis")
    assert box.type[0] == mujoco.mjtGeom.mjGEOM_BOX
    np.testing.assert_allclose(2 * box.size[:2], robot.BODY_SIZE_M[:2], atol=1e-9)
    # the box's top is at the datasheet height once the wheels stand on the floor
    assert np.isclose(m.body_pos[chassis][2] + box.pos[2] + box.size[2], robot.BODY_SIZE_M[2])
    for name in robot.ACTUATOR_ORDER:
        g = m.geom(name)
        assert g.type[0] == mujoco.mjtGeom.mjGEOM_SPHERE
        assert np.isclose(g.size[0], robot.WHEEL_RADIUS_M)
    left, right = m.body("wheel_front_left").pos, m.body("wheel_front_right").pos
    assert np.isclose(left[1] - right[1], robot.TRACK_M)
    assert np.isclose(
        m.body("wheel_front_left").pos[0] - m.body("wheel_rear_left").pos[0], robot.WHEEL_BASE_M
    )
    np.testing.assert_allclose(
        m.actuator_ctrlrange[:, 1], robot.MAX_SPEED_MPS / robot.WHEEL_RADIUS_M, rtol=0.01
    )


def test_wheel_speeds_use_the_real_track():
    u = robot.wheel_speeds(np.float64(0.2), np.float64(1.0))
    r, b = robot.WHEEL_RADIUS_M, robot.TRACK_M
    np.testing.assert_allclose(u, [(0.2 - b / 2) / r] * 2 + [(0.2 + b / 2) / r] * 2)


def test_straight_command_drives_straight(model):
    d, yaws = _drive(model, 0.4, 0.0, 3.0)
    x, y, th = robot.pose(d.qpos)
    assert 1.0 < x < 1.25  # 0.4 m/s for 3 s, less the start-up
    assert abs(y) < 1e-3 and abs(th) < 1e-3


@pytest.mark.parametrize("v", [0.0, 0.3, -0.3])
@pytest.mark.parametrize("w", [0.5, -0.5])
def test_turn_command_turns_slower_than_commanded(model, v, w):
    d, yaws = _drive(model, v, w, 3.0)
    n = len(yaws)
    rate = (yaws[-1] - yaws[n // 2]) / (model.opt.timestep * (n - 1 - n // 2))
    assert np.sign(rate) == np.sign(w)
    assert 0.3 * abs(w) < abs(rate) < 0.95 * abs(w)  # skid: slower than commanded


def test_pose_helpers_agree_with_yaw_quat():
    th = np.array([0.3, -2.0, 3.0])
    q = np.zeros((3, 7))
    q[:, 3:7] = robot.yaw_quat(th)
    np.testing.assert_allclose(robot.heading_rad(q), th, atol=1e-12)
    np.testing.assert_allclose(robot.pose(q)[:, 2], th, atol=1e-12)
