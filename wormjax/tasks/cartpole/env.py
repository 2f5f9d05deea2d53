"""Cart-pole balancing in MJX: a cart on a rail with a hinged pole, pure ``reset`` / ``step``.

The model (:data:`CARTPOLE_XML`, MJCF held here so the package needs no data file) is the
classic cart-pole of Barto, Sutton and Anderson (1983) that the authors' earlier work balanced
with the tap-withdrawal circuit (Hasani, Lechner et al., arXiv 1809.04423): a 1 kg cart on an
unbounded rail (slide joint ``slider``), a 1 m, 0.1 kg pole on a hinge (``hinge``; the angle is
0 upright and positive when the tip leans toward +x), a motor of at most :data:`MAX_FORCE_N` on
the cart. MuJoCo's defaults otherwise (gravity 9.81 m/s^2, Euler integrator, no joint damping), a
:data:`TIMESTEP_S` physics step, contacts off (nothing touches). One control tick is
:data:`CTRL_DT_S`.

A scene (:func:`reset`) starts the pole at an angle drawn uniformly from
+-``CartpoleEnv.start_angle_rad``, the cart at rest at 0. An episode fails at the first tick with
|angle| >= :data:`ANGLE_LIMIT_RAD` or |x| >= :data:`X_LIMIT_M`; the state then stops changing
(``EnvState.failed``), and ``EnvState.ticks_balanced`` counts the ticks before it. Success: no
failure in :data:`SUCCESS_TICKS` ticks (10 s).

The same task runs on MuJoCo's C engine (:func:`host_simulator`): observations, the failure test
and the bookkeeping of a tick (:func:`observe`, :func:`out_of_bounds`, :func:`start_state`,
:func:`advance`) are functions of a :class:`~wormjax.envs.mujoco_engine.Physics` pytree, which
the MJX path builds from ``mjx.Data``.

Observations (:data:`OBS_NAMES`): cart position x (m), velocity (m/s), pole angle (rad) and
angular velocity (rad/s); read them by name (:func:`obs_index`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx

from wormjax.envs.mujoco_engine import HostSimulator, Physics, physics_of
from wormjax.envs.observations import name_index
from wormjax.tasks.cartpole.limits import (
    ANGLE_LIMIT_RAD,
    CTRL_DT_S,
    MAX_FORCE_N,
    START_ANGLE_RAD,
    SUCCESS_TICKS,
    X_LIMIT_M,
)

__all__ = [
    "CARTPOLE_XML",
    "TIMESTEP_S",
    "CTRL_DT_S",
    "MAX_FORCE_N",
    "ANGLE_LIMIT_RAD",
    "X_LIMIT_M",
    "START_ANGLE_RAD",
    "SUCCESS_TICKS",
    "OBS_NAMES",
    "OBS_SIZE",
    "obs_index",
    "CartpoleEnv",
    "EnvState",
    "observe",
    "out_of_bounds",
    "start_state",
    "control",
    "advance",
    "host_simulator",
    "start_physics",
    "load_model",
    "make_env",
    "reset",
    "reset_angle",
    "start_angle",
    "step",
    "episode_metrics",
]

TIMESTEP_S = 0.005
"""Physics step, s (two a control tick)."""

CARTPOLE_XML = f"""
<mujoco model="cartpole">
  <option timestep="{TIMESTEP_S}">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <light pos="0 -3 3" dir="0 1 -1"/>
    <geom name="rail" type="capsule" fromto="-{X_LIMIT_M} 0 0 {X_LIMIT_M} 0 0" size="0.01"
          rgba="0.4 0.4 0.4 1"/>
    <body name="cart" pos="0 0 0">
      <joint name="slider" type="slide" axis="1 0 0"/>
      <geom name="cart" type="box" size="0.2 0.1 0.05" mass="1.0" rgba="0.2 0.4 0.8 1"/>
      <body name="pole" pos="0 0 0">
        <joint name="hinge" type="hinge" axis="0 1 0"/>
        <geom name="pole" type="cylinder" fromto="0 0 0 0 0 1" size="0.02" mass="0.1"
              rgba="0.8 0.4 0.2 1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="force" joint="slider" gear="1" ctrllimited="true"
           ctrlrange="-{MAX_FORCE_N} {MAX_FORCE_N}"/>
  </actuator>
</mujoco>
"""
"""The cart-pole's MJCF (module docstring)."""

OBS_NAMES = ("x_m", "x_dot_mps", "angle_rad", "angle_dot_radps")
"""Names of the observations, in order: cart position (m), cart velocity (m/s), pole angle (rad,
positive toward +x), pole angular velocity (rad/s)."""
OBS_SIZE = len(OBS_NAMES)


def obs_index(wanted: str | tuple[str, ...]):
    """Where the observations ``wanted`` are in ``EnvState.obs``
    (:func:`wormjax.envs.observations.name_index`)."""
    return name_index(OBS_NAMES, wanted)


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class CartpoleEnv:
    """The MJX model and its static indices.

    Attributes:
        model: The MJX model.
        start_angle_rad: Start angles are uniform in +- this, rad.
        substeps: Physics steps a control tick.
        x_qpos, angle_qpos: qpos addresses of the slider and the hinge.
        x_qvel, angle_qvel: Their qvel addresses.
    """

    model: mjx.Model
    start_angle_rad: float = dataclasses.field(metadata=dict(static=True))
    substeps: int = dataclasses.field(metadata=dict(static=True))
    x_qpos: int = dataclasses.field(metadata=dict(static=True))
    angle_qpos: int = dataclasses.field(metadata=dict(static=True))
    x_qvel: int = dataclasses.field(metadata=dict(static=True))
    angle_qvel: int = dataclasses.field(metadata=dict(static=True))


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class EnvState:
    """One episode's state (a pytree; vmap for batches).

        Attributes:
            data: The MJX simulation state (frozen from the failing tick on); None under MuJoCo's C
                engine, which holds the physics itself (:func:`host_simulator`).
            obs: The same task runs on MuJoCo's C engine (:func:`host_simulator`): observations, the failure test
    and the bookkeeping of a tick (:func:`observe`, :func:`out_of_bounds`, :func:`start_state`,
    :func:`advance`) are functions of a :class:`~wormjax.envs.mujoco_engine.Physics` pytree, which
    the MJX path builds from ``mjx.Data``.

    Observations (:data:`OBS_NAMES`), shape (4,).
            failed: Whether a limit has been reached (sticky).
            ticks_balanced: Ticks completed before the failure (all ticks if none).
            t: Control ticks so far.
    """

    data: mjx.Data
    obs: jax.Array
    failed: jax.Array
    ticks_balanced: jax.Array
    t: jax.Array


def load_model() -> mujoco.MjModel:
    """The cart-pole as a plain MuJoCo model (:data:`CARTPOLE_XML`)."""
    return mujoco.MjModel.from_xml_string(CARTPOLE_XML)


def make_env(start_angle_rad: float = START_ANGLE_RAD) -> CartpoleEnv:
    """The cart-pole, put on the device.

    Args:
        start_angle_rad: Start angles are uniform in +- this, rad (>= 0, below
            :data:`ANGLE_LIMIT_RAD`).

    Raises:
        ValueError: ``start_angle_rad`` outside [0, ANGLE_LIMIT_RAD).
    """
    if not 0.0 <= start_angle_rad < ANGLE_LIMIT_RAD:
        raise ValueError(
            f"start_angle_rad is {start_angle_rad}; it must be in [0, {ANGLE_LIMIT_RAD}) "
            "(a start beyond the failure angle has failed already)"
        )
    m = load_model()
    substeps = int(round(CTRL_DT_S / m.opt.timestep))
    slider, hinge = m.joint("slider"), m.joint("hinge")
    return CartpoleEnv(
        model=mjx.put_model(m),
        start_angle_rad=float(start_angle_rad),
        substeps=substeps,
        x_qpos=int(slider.qposadr[0]),
        angle_qpos=int(hinge.qposadr[0]),
        x_qvel=int(slider.dofadr[0]),
        angle_qvel=int(hinge.dofadr[0]),
    )


# ---- shared by both simulators: functions of a Physics pytree and of the task state ----------
def observe(env: CartpoleEnv, physics: Physics) -> jax.Array:
    """The observations (:data:`OBS_NAMES`), shape (4,) float32, of a scene's physics (from
    ``mjx.Data`` or MuJoCo's C engine, :mod:`wormjax.envs.mujoco_engine`)."""
    return jnp.stack(
        [
            physics.qpos[env.x_qpos],
            physics.qvel[env.x_qvel],
            physics.qpos[env.angle_qpos],
            physics.qvel[env.angle_qvel],
        ]
    ).astype(jnp.float32)


def out_of_bounds(obs: jax.Array) -> jax.Array:
    """Whether observations are at or past a failure limit (|angle| or |x|)."""
    angle = obs[obs_index("angle_rad")]
    x = obs[obs_index("x_m")]
    return (jnp.abs(angle) >= ANGLE_LIMIT_RAD) | (jnp.abs(x) >= X_LIMIT_M)


def start_state(env: CartpoleEnv, physics: Physics, data: mjx.Data | None = None) -> EnvState:
    """The task state at the start of an episode whose physics is ``physics`` (``data``: the MJX
    state, None under the C engine)."""
    obs = observe(env, physics)
    return EnvState(
        data=data,
        obs=obs,
        failed=out_of_bounds(obs),
        ticks_balanced=jnp.zeros((), jnp.int32),
        t=jnp.zeros((), jnp.int32),
    )


def control(action: jax.Array) -> jax.Array:
    """The actuator input of an action: the force on the cart, N, shape (1,) (MuJoCo clips it to
    +-:data:`MAX_FORCE_N`)."""
    return jnp.reshape(action, (1,))


def advance(
    env: CartpoleEnv, state: EnvState, physics: Physics, data: mjx.Data | None = None
) -> EnvState:
    """The task's bookkeeping of one tick whose physics ended at ``physics`` (frozen already if
    ``state.failed``): observations, the limits, the counters; ``data`` as in
    :func:`start_state`."""
    obs = jnp.where(state.failed, state.obs, observe(env, physics))
    failed = state.failed | out_of_bounds(obs)
    return EnvState(
        data=data,
        obs=obs,
        failed=failed,
        ticks_balanced=state.ticks_balanced + (~failed).astype(jnp.int32),
        t=state.t + 1,
    )


# ---- MJX -------------------------------------------------------------------------------------
def reset_angle(env: CartpoleEnv, angle_rad: jax.Array) -> EnvState:
    """The cart at rest at x = 0, the pole at rest at ``angle_rad`` (rad)."""
    data = mjx.make_data(env.model)
    data = data.replace(qpos=data.qpos.at[env.angle_qpos].set(angle_rad))
    data = mjx.forward(env.model, data)
    return start_state(env, physics_of(data), data)


def start_angle(env: CartpoleEnv, key: jax.Array) -> jax.Array:
    """The start angle of the episode of ``key``: uniform in +-``env.start_angle_rad``, rad."""
    a = env.start_angle_rad
    return jax.random.uniform(key, (), jnp.float32, -a, a)


def reset(env: CartpoleEnv, key: jax.Array) -> EnvState:
    """A new episode: the pole at rest at :func:`start_angle` of ``key``, the cart at rest at 0."""
    return reset_angle(env, start_angle(env, key))


def step(env: CartpoleEnv, state: EnvState, action: jax.Array) -> EnvState:
    """One control tick: ``action`` (shape (1,), the force on the cart, N, clipped to
    +-:data:`MAX_FORCE_N`) for ``env.substeps`` physics steps, then the limits. A failed episode
    does not change any more (its ``t`` still counts)."""
    data = state.data.replace(ctrl=control(action).astype(state.data.ctrl.dtype))
    data = jax.lax.fori_loop(0, env.substeps, lambda _, d: mjx.step(env.model, d), data)
    data = jax.tree.map(lambda old, new: jnp.where(state.failed, old, new), state.data, data)
    return advance(env, state, physics_of(data), data)


def episode_metrics(state: EnvState) -> dict[str, jax.Array]:
    """Final-state figures of an episode: ``ticks_balanced``, ``failed``, ``final_angle_rad``,
    ``final_x_m``. Scalars; vmap for batches."""
    return {
        "ticks_balanced": state.ticks_balanced,
        "failed": state.failed,
        "final_angle_rad": state.obs[obs_index("angle_rad")],
        "final_x_m": state.obs[obs_index("x_m")],
    }


# ---- MuJoCo's C engine ---------------------------------------------------------------------
def host_simulator(env: CartpoleEnv) -> HostSimulator:
    """The cart-pole on MuJoCo's C engine (:mod:`wormjax.envs.mujoco_engine`): the same MJCF,
    :data:`CTRL_DT_S` ticks, and the shared :func:`observe`, :func:`control`, :func:`advance` and
    failure freeze as the MJX :func:`step`. Its task state is an :class:`EnvState` without
    ``data``."""
    return HostSimulator(
        model=load_model(),
        nstep=env.substeps,
        init=lambda physics: start_state(env, physics),
        control=lambda state, action: (state, control(action)),
        update=lambda state, physics: advance(env, state, physics),
        hold=lambda state: state.failed,
        metrics=episode_metrics,
    )


def start_physics(env: CartpoleEnv, angle_rad) -> tuple[np.ndarray, np.ndarray]:
    """``(qpos (scenes, 2), qvel (scenes, 2))`` of scenes starting with the pole at rest at
    ``angle_rad`` (scenes,) rad and the cart at rest at 0 (as :func:`reset_angle`)."""
    angle = np.asarray(angle_rad, np.float32).reshape(-1)
    qpos = np.zeros((angle.shape[0], env.model.nq))
    qpos[:, env.angle_qpos] = angle
    return qpos, np.zeros((angle.shape[0], env.model.nv))
