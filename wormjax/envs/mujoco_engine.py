"""MuJoCo's C engine as a closed-loop simulator: a batch of scenes stepped by ``mujoco.rollout``
with a jitted JAX policy between the calls.

The MJX path of a task runs everything (physics, sensing, policy) in one ``lax.scan``
(:func:`wormjax.rollout.rollout`). This module runs the same closed loop with the physics on the
host: each control tick is

1. one jitted call for all scenes (``vmap``): the task's bookkeeping of the physics that the last
   tick produced (``update``), the policy step on the task's observations (``observe``), the
   action -> ``ctrl`` map (``control``), the per-tick ``score`` and ``record``;
2. one ``mujoco.rollout.rollout`` call for all scenes (``nstep`` physics steps from each scene's
   last full physics state, its persistent thread pool), no per-scene Python loop.

A task offers it by giving a :class:`HostSimulator`: the plain ``mujoco.MjModel`` (built from the
same MJCF as its MJX model) and pure JAX functions of one scene over its own task state and a
:class:`Physics` pytree. The task's MJX env builds the same :class:`Physics` from ``mjx.Data``
(:func:`physics_of`), so sensing, failure, cost and success code is one function shared by both
simulators.

Precision: the C engine computes in float64; JAX (and MJX) on the CPU in float32 unless x64 is
enabled. The physics a task function sees is cast to the JAX default float dtype.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import mujoco.rollout
import numpy as np

from wormjax.rollout import Policy

__all__ = [
    "Physics",
    "physics_of",
    "HostSimulator",
    "HostRollout",
    "state_slices",
    "full_state",
    "physics_from_state",
    "host_rollout",
    "host_episodes",
]

_FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS.value


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class Physics:
    """What task code may read of the simulation, one scene (batch axes lead when batched).

    Attributes:
        qpos: Joint positions, shape (nq,) (m, rad; quaternions for free and ball joints).
        qvel: Joint velocities, shape (nv,) (m/s, rad/s).
        sensordata: The model's sensor readings, shape (nsensordata,).
        time: Simulation time, s, shape ().
    """

    qpos: jax.Array
    qvel: jax.Array
    sensordata: jax.Array
    time: jax.Array


def physics_of(data: Any) -> Physics:
    """The :class:`Physics` of an ``mjx.Data`` (or anything with ``qpos``, ``qvel``,
    ``sensordata`` and ``time``): what an MJX env hands to its shared sensing code."""
    return Physics(data.qpos, data.qvel, data.sensordata, data.time)


def _own_obs(state: Any) -> Any:
    return state.obs


@dataclass(frozen=True, eq=False)
class HostSimulator:
    """What a task gives to run on MuJoCo's C engine (module docstring). Functions act on one
    scene and must be jittable; :func:`host_rollout` vmaps them.

    Attributes:
        model: The plain MuJoCo model (the same MJCF as the task's MJX model).
        nstep: Physics steps a control tick (>= 1).
        init: ``Physics -> state``: the task state of a scene at its start; with
            :func:`host_rollout`'s ``init_args``, ``(Physics, args of the scene) -> state``.
        control: ``(state, action) -> (state, ctrl)``: what the actuators get this tick, shape
            (nu,), and the task state with the action taken in (e.g. an actuator-latency queue).
        update: ``(state, Physics after the tick) -> state``: the task's bookkeeping of a tick
            (observations, failure, counters).
        observe: ``state -> obs``: what the policy sees (default ``state.obs``).
        hold: ``state -> bool``, or None: scenes whose physics stops changing (e.g. a failed
            episode, frozen as the MJX env freezes it); judged before the tick.
        metrics: ``state -> dict`` of episode metrics of a final state, or None.
    """

    model: mujoco.MjModel
    nstep: int
    init: Callable[[Physics], Any]
    control: Callable[[Any, Any], tuple[Any, jax.Array]]
    update: Callable[[Any, Physics], Any]
    observe: Callable[[Any], Any] = _own_obs
    hold: Callable[[Any], jax.Array] | None = None
    metrics: Callable[[Any], dict[str, jax.Array]] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.model, mujoco.MjModel):
            raise TypeError(f"model must be a mujoco.MjModel, got {type(self.model).__name__}")
        if isinstance(self.nstep, bool) or not isinstance(self.nstep, int | np.integer):
            raise ValueError(f"nstep must be an int >= 1, got {self.nstep!r}")
        if self.nstep < 1:
            raise ValueError(f"nstep must be >= 1 (physics steps a control tick), got {self.nstep}")


class HostRollout(NamedTuple):
    """What :func:`host_rollout` returns, batched over scenes (leading axis): the final task
    states, the final policy states, the summed ``score`` (scenes,) (0 without one), the
    ``record`` stacked as (scenes, ticks, ...) numpy arrays (None without one), and the final full physics
    states (scenes, nstate) float64 (``mjSTATE_FULLPHYSICS``)."""

    state: Any
    policy_state: Any
    score: jax.Array
    record: Any
    physics_state: np.ndarray


def state_slices(model: mujoco.MjModel) -> dict[str, slice]:
    """Where ``time``, ``qpos`` and ``qvel`` are in a ``mjSTATE_FULLPHYSICS`` state vector."""
    out, start = {}, 0
    for name in ("TIME", "QPOS", "QVEL", "ACT", "HISTORY", "WARMSTART"):
        bit = getattr(mujoco.mjtState, f"mjSTATE_{name}").value
        if not _FULL & bit:
            continue
        size = mujoco.mj_stateSize(model, bit)
        out[name.lower()] = slice(start, start + size)
        start += size
    return {k: out[k] for k in ("time", "qpos", "qvel")}


def full_state(model: mujoco.MjModel, qpos: Any, qvel: Any | None = None) -> np.ndarray:
    """Full physics start states (``mjSTATE_FULLPHYSICS``) of a batch of scenes: the model's reset
    state with ``qpos`` (scenes, nq) and ``qvel`` (scenes, nv) (default 0) written in, time 0.

    Raises:
        ValueError: ``qpos`` or ``qvel`` not of shape (scenes, nq) / (scenes, nv), or their batch
            sizes differ.
    """
    qpos = np.asarray(qpos, np.float64)
    if qpos.ndim != 2 or qpos.shape[1] != model.nq:
        raise ValueError(f"qpos must have shape (scenes, nq={model.nq}), got {qpos.shape}")
    qvel = np.zeros((qpos.shape[0], model.nv)) if qvel is None else np.asarray(qvel, np.float64)
    if qvel.ndim != 2 or qvel.shape[1] != model.nv:
        raise ValueError(f"qvel must have shape (scenes, nv={model.nv}), got {qvel.shape}")
    if qvel.shape[0] != qpos.shape[0]:
        raise ValueError(
            f"qpos and qvel disagree on the number of scenes: {qpos.shape[0]} and {qvel.shape[0]}"
        )
    data = mujoco.MjData(model)
    mujoco.mj_resetData(model, data)
    template = np.empty(mujoco.mj_stateSize(model, _FULL))
    mujoco.mj_getState(model, data, template, _FULL)
    out = np.tile(template, (qpos.shape[0], 1))
    at = state_slices(model)
    out[:, at["qpos"]] = qpos
    out[:, at["qvel"]] = qvel
    return out


def physics_from_state(
    model: mujoco.MjModel, state: np.ndarray, sensordata: np.ndarray | None = None
) -> Physics:
    """The :class:`Physics` of full physics states (..., nstate), cast to JAX's default float
    dtype (numpy arrays; sensordata empty unless given)."""
    dtype = jnp.zeros(()).dtype
    at = state_slices(model)
    if sensordata is None:
        sensordata = np.zeros(state.shape[:-1] + (model.nsensordata,))
    return Physics(
        qpos=state[..., at["qpos"]].astype(dtype),
        qvel=state[..., at["qvel"]].astype(dtype),
        sensordata=np.asarray(sensordata).astype(dtype),
        time=state[..., at["time"].start].astype(dtype),
    )


def _batched(tree: Any, scenes: int) -> Any:
    return jax.tree.map(lambda a: jnp.broadcast_to(a, (scenes,) + jnp.shape(a)), tree)


def _start_sensors(model: mujoco.MjModel, start: np.ndarray) -> np.ndarray:
    """Sensor readings of the start states (``mj_forward`` of each; once, before the loop)."""
    out = np.zeros((start.shape[0], model.nsensordata))
    if model.nsensordata:
        data = mujoco.MjData(model)
        for i, row in enumerate(start):
            mujoco.mj_setState(model, data, row, _FULL)
            mujoco.mj_forward(model, data)
            out[i] = data.sensordata
    return out


@functools.lru_cache(maxsize=16)
def _compiled(
    simulator: HostSimulator,
    policy_of: Callable[[Any], Policy],
    score: Callable | None,
    record: Callable | None,
    score_dtype: Any,
) -> tuple[Callable, Callable]:
    """The jitted ``begin`` and ``tick`` of a closed loop, cached on the identity of its
    functions (the same simulator, policy maker, score and record reuse the compiled code)."""
    nu = simulator.model.nu

    def act(params, state, c):
        obs = simulator.observe(state)
        c, action = policy_of(params).step(c, obs)
        hold = simulator.hold(state) if simulator.hold is not None else jnp.zeros((), bool)
        state, ctrl = simulator.control(state, action)
        return state, c, obs, action, jnp.reshape(ctrl, (nu,)), hold

    def settle(state, c, obs, action, physics, t):
        state = simulator.update(state, physics)
        s = score(state, t).astype(score_dtype) if score is not None else jnp.zeros((), score_dtype)
        r = record(state, c, obs, action) if record is not None else None
        return state, s, r

    @jax.jit
    def begin(params, physics, c, init_args):
        if init_args is None:
            state = jax.vmap(simulator.init)(physics)
        else:
            state = jax.vmap(simulator.init)(physics, init_args)
        return jax.vmap(act, (None, 0, 0))(params, state, c)

    @jax.jit
    def tick(params, state, c, total, obs, action, physics, t):
        state, s, r = jax.vmap(settle, (0, 0, 0, 0, 0, None))(state, c, obs, action, physics, t)
        return total + s, r, jax.vmap(act, (None, 0, 0))(params, state, c)

    return begin, tick


def host_rollout(
    simulator: HostSimulator,
    policy: Policy | Callable[[Any], Policy],
    start: np.ndarray,
    ticks: int,
    *,
    policy_params: Any = None,
    score: Callable[[Any, jax.Array], jax.Array] | None = None,
    record: Callable[[Any, Any, Any, Any], Any] | None = None,
    policy_state: Any = None,
    nthread: int = 0,
    score_dtype: Any = jnp.float32,
    models: Any = None,
    init_args: Any = None,
) -> HostRollout:
    """Run ``policy`` on ``simulator`` for ``ticks`` control ticks, a batch of scenes at once, the
    physics on MuJoCo's C engine (module docstring). The same contract as
    :func:`wormjax.rollout.rollout` vmapped over scenes: each tick the policy sees
    ``observe(state)`` and acts, then the physics steps and ``update`` sees it.

    Args:
        simulator: The task's :class:`HostSimulator`.
        policy: The policy of one scene (vmapped here); with ``policy_params``, a function
            ``params -> Policy``.
        start: Full physics start states, shape (scenes, nstate) (:func:`full_state`).
        ticks: Control ticks (>= 1).
        policy_params: A pytree handed to ``policy`` inside the jitted calls as an argument, not
            a constant: another value of it (another trained vector) reuses the compiled code.
        score: ``(state after the tick, tick index) -> scalar``, summed over the ticks.
        record: ``(state after the tick, policy state, obs seen, action) -> pytree``, stacked as
            (scenes, ticks, ...).
        policy_state: The policies' start, batched over scenes (default ``policy.init()`` for
            each).
        nthread: Threads of ``mujoco.rollout``'s persistent pool stepping the scenes (0 or 1: the
            calling thread).
        score_dtype: dtype of the summed score.
        models: One ``mujoco.MjModel`` a scene (copies of ``simulator.model`` with per-scene
            physical parameters, e.g. friction and mass for domain randomisation), or None for
            ``simulator.model`` in every scene.
        init_args: A pytree batched over scenes handed to ``simulator.init`` with each scene's
            start physics (e.g. the scenes' descriptions), or None.

    Returns:
        A :class:`HostRollout`.

    Raises:
        ValueError: ``ticks`` < 1, ``nthread`` < 0, ``start`` not of shape (scenes, nstate), or a
            ``policy_state`` whose batch is not the scenes'.
    """
    model = simulator.model
    nstate = mujoco.mj_stateSize(model, _FULL)
    start = np.array(start, np.float64, order="C")
    if isinstance(ticks, bool) or not isinstance(ticks, int | np.integer) or ticks < 1:
        raise ValueError(f"ticks must be an int >= 1, got {ticks!r}")
    if isinstance(nthread, bool) or not isinstance(nthread, int | np.integer) or nthread < 0:
        raise ValueError(f"nthread must be an int >= 0, got {nthread!r}")
    if start.ndim != 2 or start.shape[1] != nstate or start.shape[0] < 1:
        raise ValueError(
            f"start must have shape (scenes >= 1, nstate={nstate}) (full_state), got {start.shape}"
        )
    scenes = start.shape[0]
    if models is not None:
        models = list(models)
        if len(models) != scenes:
            raise ValueError(f"models must hold one model a scene ({scenes}), got {len(models)}")
        if any(m.nq != model.nq or m.nv != model.nv or m.nu != model.nu for m in models):
            raise ValueError("models must all have the simulator model's nq, nv and nu")
    policy_of = policy if policy_params is not None else (lambda _: policy)
    if policy_state is None:
        policy_state = _batched(policy_of(policy_params).init(), scenes)
    sizes = {int(jnp.shape(a)[0]) if jnp.ndim(a) else -1 for a in jax.tree.leaves(policy_state)}
    if sizes - {scenes}:
        raise ValueError(
            f"policy_state must be batched over the {scenes} scenes (leading axis), got leading "
            f"sizes {sorted(sizes)}"
        )

    begin, tick = _compiled(simulator, policy_of, score, record, jnp.dtype(score_dtype))
    datas = [mujoco.MjData(model) for _ in range(max(nthread, 1))]
    out_state = np.empty((scenes, simulator.nstep, nstate))
    out_sensor = np.empty((scenes, simulator.nstep, model.nsensordata))
    physics_state = start
    last_sensors = _start_sensors(model, start)
    state, c_next, obs, action, ctrl, hold = begin(
        policy_params, physics_from_state(model, start, last_sensors), policy_state, init_args
    )
    c = policy_state
    total = jnp.zeros((scenes,), score_dtype)
    records = []
    for t in range(int(ticks)):
        c = c_next
        control = np.asarray(ctrl, np.float64).reshape(scenes, 1, model.nu)
        mujoco.rollout.rollout(
            model if models is None else models,
            datas,
            physics_state,
            control,
            nstep=simulator.nstep,
            state=out_state,
            sensordata=out_sensor,
            persistent_pool=True,
        )
        after = out_state[:, -1]
        if simulator.hold is not None:
            after = np.where(np.asarray(hold)[:, None], physics_state, after)
        physics_state = np.array(after, order="C")  # a copy: out_state is written next tick
        sensors = out_sensor[:, -1]
        if simulator.hold is not None:
            sensors = np.where(np.asarray(hold)[:, None], last_sensors, sensors)
        last_sensors = sensors
        physics = physics_from_state(model, physics_state, sensors)
        total, r, (state, c_next, obs, action, ctrl, hold) = tick(
            policy_params, state, c, total, obs, action, physics, jnp.int32(t)
        )
        if record is not None:
            records.append(r)
    # stacked on the host: an XLA concatenation of ``ticks`` arrays compiles for seconds
    stacked = (
        jax.tree.map(lambda *xs: np.stack([np.asarray(v) for v in xs], axis=1), *records)
        if records
        else None
    )
    return HostRollout(state, c, total, stacked, physics_state)


def host_episodes(
    simulator: HostSimulator,
    policy: Policy,
    qpos: Any,
    ticks: int,
    *,
    models: Any = None,
    scenes: Any = None,
    record: Callable[[Any, Any, Any, Any], Any] | None = None,
) -> tuple[dict[str, jax.Array], Any]:
    """Whole episodes of ``policy`` on the C engine, a batch of scenes: :func:`host_rollout` from
    the joint positions ``qpos`` (scenes, nq) at rest, with each scene's ``models`` and
    ``scenes`` (``init_args``), then ``simulator.metrics`` of every final state. A task's
    ``run_episodes`` (the arm's, the rover's) calls this for ``--simulator mujoco``.

    Returns:
        ``(metrics, record)``: the per-scene metrics (batched) and :func:`host_rollout`'s record.

    Raises:
        ValueError: ``simulator`` has no ``metrics``, or :func:`host_rollout`'s errors.
    """
    if simulator.metrics is None:
        raise ValueError("host_episodes needs a HostSimulator with metrics")
    out = host_rollout(
        simulator,
        policy,
        full_state(simulator.model, np.asarray(qpos)),
        ticks,
        models=models,
        init_args=scenes,
        record=record,
    )
    return jax.vmap(simulator.metrics)(out.state), out.record
