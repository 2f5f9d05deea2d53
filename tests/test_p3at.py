"""The Pioneer 3-AT MJCF model in MuJoCo and MJX (issue 5, first part)."""

import math
import tomllib
from pathlib import Path

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from mujoco import mjx

from wormjax.tasks.parking.p3at import load_street_model, wheel_speeds


def yaw(qpos):
    w, x, y, z = qpos[3:7]
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


@pytest.fixture(scope="module")
def model():
    return load_street_model()


def drive(model, v, w, seconds):
    d = mujoco.MjData(model)
    d.ctrl[:] = wheel_speeds(v, w)
    for _ in range(int(seconds / model.opt.timestep)):
        mujoco.mj_step(model, d)
    return d


def test_drives_straight(model):
    d = drive(model, 0.5, 0.0, 2.0)
    assert d.qpos[0] == pytest.approx(0.95, abs=0.06)  # 0.5 m/s after a short spin-up
    assert abs(d.qpos[1]) < 0.01 and abs(yaw(d.qpos)) < 0.01
    assert d.qvel[0] == pytest.approx(0.5, abs=0.02)


def test_turns_in_place(model):
    d = drive(model, 0.0, 1.0, 2.0)
    assert np.hypot(d.qpos[0], d.qpos[1]) < 0.02
    assert yaw(d.qpos) > 0.2  # skid steering slips: well below the commanded 2 rad
    d = drive(model, 0.0, -1.0, 2.0)
    assert yaw(d.qpos) < -0.2


def test_lidar_sees_the_parked_car_in_mujoco_and_mjx(model):
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    # lidar_1 points 15 degrees ahead of the right side; car_1's near face is at y = -0.75 m and the
    # LIDAR sits at y = -0.2 m, so the ray travels 0.55 / cos(15 deg).
    expected = 0.55 / math.cos(math.radians(15))
    i = model.sensor("lidar_1").adr[0]
    assert d.sensordata[i] == pytest.approx(expected, abs=1e-3)
    mx = mjx.put_model(model)
    dx = jax.jit(mjx.forward)(mx, mjx.put_data(model, d))
    np.testing.assert_allclose(np.asarray(dx.sensordata), d.sensordata, atol=1e-4)
    assert d.sensordata[model.sensor("sonar_rear_left").adr[0]] == -1.0  # nothing behind


def test_mjx_steps_deterministically_and_moves(model):
    mx = mjx.put_model(model)
    step = jax.jit(lambda dx: jax.lax.fori_loop(0, 100, lambda _, x: mjx.step(mx, x), dx))
    dx0 = mjx.put_data(model, mujoco.MjData(model)).replace(
        ctrl=jnp.asarray(wheel_speeds(0.5, 0.0))
    )
    a, b = step(dx0), step(dx0)
    np.testing.assert_array_equal(np.asarray(a.qpos), np.asarray(b.qpos))
    assert 0.15 < float(a.qpos[0]) < 0.3  # 0.5 s at up to 0.5 m/s


def test_every_package_is_installed():
    """setup.py finds every package under wormjax/ (a new task package needs no edit) and adds the
    MJCF models as wormjax.robots; pyproject.toml maps that one to robots/."""
    from setuptools import find_packages

    root = Path(__file__).parent.parent
    found = {
        str(p.parent.relative_to(root)).replace("/", ".")
        for p in (root / "wormjax").rglob("__init__.py")
    }
    assert found == set(find_packages(str(root), include=["wormjax", "wormjax.*"]))
    assert "wormjax.robots" in (root / "setup.py").read_text()
    setuptools = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert setuptools["package-dir"] == {"wormjax.robots": "robots"}
