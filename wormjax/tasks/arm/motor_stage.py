"""Stage (b) of the arm controller's hierarchical training (paper Sec. VIII): the motor network
trained in isolation to move the arm to the desired position while its command neuron is active.

The command neurons are forced (pulse inputs) by the scripted timeline's phase
(:data:`PHASE_PRIMITIVE`), the controller drives the kinematic surrogate
(:mod:`wormjax.tasks.arm.surrogate`), and the loss is the squared error of the joint angles and the
gripper target to the phase's goal (:func:`phase_goals`: the offline closed-form inverse kinematics
of the phase's end waypoint, the wrist roll turned to the cube's yaw, the shoulder and wrist yaw
0), averaged over the last :data:`SCORED_S` of every phase: the arm must have arrived when the
phase ends. Only the synapses into the servo, descent-gate, hold and motor neurons train
(:func:`motor_mask`); the gradient flows through the whole closed loop (BPTT, optax Adam with a
cosine schedule), conductances kept >= 0.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np
import optax

from wormjax.circuit.circuit import Role, SynapseType
from wormjax.circuit.compiled import (
    CircuitParams,
    ravel_trainable,
    trainable_mask,
    unravel_trainable,
)
from wormjax.controllers.base import CircuitController, build_controller, circuit_policy
from wormjax.rollout import Simulator, rollout
from wormjax.tasks.arm import env as E
from wormjax.tasks.arm.controller import (
    HOLD_JOINTS,
    INPUT_ENCODING,
    MOTOR_RANGES,
    MOTORS,
    PRIMITIVES,
    SERVO_JOINTS,
)
from wormjax.tasks.arm.kinematics import TIMELINE, grip_ik
from wormjax.tasks.arm.scenes import ArmScene
from wormjax.tasks.arm.surrogate import surrogate_reset, surrogate_step

__all__ = [
    "PHASE_PRIMITIVE",
    "SCORED_S",
    "GRIPPER_WEIGHT",
    "phase_goals",
    "forced_controller",
    "motor_mask",
    "motor_loss",
    "train_motor_stage",
]

PHASE_PRIMITIVE = (0, 0, 1, 2, 3, 3, 4, 4)
"""The primitive (:data:`~wormjax.tasks.arm.controller.PRIMITIVES` index) of each scripted phase
(:data:`~wormjax.tasks.arm.kinematics.TIMELINE`): reach_a (reach, descend), grasp, lift, carry
(carry, descend), release (release, retreat)."""
SCORED_S = 0.3
"""The end of each phase that the loss scores, s."""
GRIPPER_WEIGHT = 400.0
"""Weight of the gripper target's squared error (m^2) against the joints' (rad^2): 1 cm off
counts as 0.2 rad."""
_AT_TIME = E.obs_index("time")


def _phase(time_s: jax.Array) -> jax.Array:
    ends = jnp.array([p[1] for p in TIMELINE])
    return jnp.minimum(jnp.sum(time_s >= ends), len(TIMELINE) - 1)


def phase_goals(env: E.ArmEnv, scene: ArmScene) -> jax.Array:
    """The goal of each phase: joint angles (7,) and gripper target, shape (phases, 8)."""
    cfg = env.config
    up = jnp.array([0.0, 0.0, cfg.hover_m])
    points = {
        "above_a": scene.place_a + up,
        "at_a": scene.place_a,
        "above_b": scene.place_b + up,
        "at_b": scene.place_b,
    }
    yaw = E.fold_yaw(scene.yaw)
    rows = []
    for _, _, waypoint, gripper in TIMELINE:
        q = grip_ik(points[waypoint])
        q = q.at[6].set(q[0] - yaw)
        rows.append(jnp.concatenate([q, jnp.array([gripper], jnp.float32)]))
    return jnp.stack(rows)


def forced_controller(controller: CircuitController, config) -> CircuitController:
    """``controller`` with its command neurons forced from the scripted phase: pulse inputs at
    -20 mV while their primitive runs, -70 mV otherwise (the same synapses, so the same
    parameters)."""
    c = controller.circuit
    for p in PRIMITIVES:
        c = c.replace_neuron(p, role=Role.PULSE)
    n = E.OBS_SIZE
    encoding = {
        **INPUT_ENCODING,
        **{p: (n + i, 50.0, -70.0, np.inf) for i, p in enumerate(PRIMITIVES)},
    }
    table = jnp.asarray(PHASE_PRIMITIVE)

    def sensors(obs):
        one_hot = jax.nn.one_hot(table[_phase(obs[_AT_TIME])], len(PRIMITIVES))
        return jnp.concatenate([obs, one_hot])

    return build_controller(
        c,
        encoding,
        MOTOR_RANGES,
        E.ACTION_SIZE,
        dt_s=controller.dt_s,
        solver=controller.solver,
        sensors=sensors,
    )


def motor_mask(controller: CircuitController) -> CircuitParams:
    """The stage's trainable entries: every trainable parameter of the synapses into the servo,
    descent-gate, hold and motor neurons (a gap junction's both ways)."""
    c = controller.circuit
    names = [
        *(f"{t}_{j}{s}" for t in "ab" for j in SERVO_JOINTS for s in "+-"),
        "d_a",
        "d_b",
        *(f"h_{j}{s}" for j in HOLD_JOINTS for s in "+-"),
        *MOTORS,
    ]
    posts = {c.index(n) for n in names}

    def keep(s):
        return s.post in posts or (s.kind == SynapseType.GAP_JUNCTION and s.pre in posts)

    staged = c.with_synapses(
        s if keep(s) else dataclasses.replace(s, trainable=frozenset()) for s in c.synapses
    )
    return trainable_mask(staged)


def _nonnegative(params: CircuitParams) -> CircuitParams:
    return dataclasses.replace(
        params, w=jnp.maximum(params.w, 0.0), gap_w=jnp.maximum(params.gap_w, 0.0)
    )


def motor_loss(
    forced: CircuitController, env: E.ArmEnv, params: CircuitParams, scene: ArmScene
) -> jax.Array:
    """The stage's loss of one scene (module docstring)."""
    goals = phase_goals(env, scene)
    ends = jnp.array([p[1] for p in TIMELINE])
    dt = env.config.ctrl_dt_s
    weight = jnp.array([1.0] * 7 + [GRIPPER_WEIGHT])

    def score(s, tick):
        time_s = s.t * dt
        k = _phase(time_s - dt)  # the phase the tick was in
        scored = (time_s > ends[k] - SCORED_S) & (time_s <= ends[k])
        err = jnp.sum(weight * (s.target - goals[k]) ** 2)
        return jnp.where(scored, err, 0.0)

    sim = Simulator(reset=None, step=functools.partial(surrogate_step, env))
    ticks = int(round(TIMELINE[-1][1] / dt))
    out = rollout(
        sim, circuit_policy(forced, _nonnegative(params)), surrogate_reset(env, scene), ticks,
        score=score,
    )  # fmt: skip
    return out.score / (len(TIMELINE) * round(SCORED_S / dt))


def train_motor_stage(
    controller: CircuitController,
    env: E.ArmEnv,
    draw: Callable[[jax.Array, int], ArmScene],
    *,
    steps: int = 300,
    batch: int = 16,
    lr: float = 0.02,
    seed: int = 0,
    params: CircuitParams | None = None,
    progress: Callable[[int, float], None] | None = None,
) -> tuple[CircuitParams, list[float]]:
    """Train the motor network (module docstring) from ``params`` (default the controller's) on
    ``batch`` scenes a step from ``draw(key, n)``; returns the trained parameters (w >= 0) and the
    loss of every step."""
    forced = forced_controller(controller, env.config)
    base = controller.params if params is None else params
    mask = motor_mask(controller)
    opt = optax.adam(optax.cosine_decay_schedule(lr, steps))

    def loss(x, scenes):
        p = unravel_trainable(x, base, mask)
        return jnp.mean(jax.vmap(lambda s: motor_loss(forced, env, p, s))(scenes))

    @jax.jit
    def update(x, state, key):
        value, grad = jax.value_and_grad(loss)(x, draw(key, batch))
        upd, state = opt.update(grad, state, x)
        return optax.apply_updates(x, upd), state, value

    x = ravel_trainable(base, mask)
    state = opt.init(x)
    key = jax.random.key(seed)
    history = []
    for i in range(steps):
        key, k = jax.random.split(key)
        x, state, value = update(x, state, k)
        history.append(float(value))
        if progress is not None:
            progress(i, history[-1])
    return _nonnegative(unravel_trainable(x, base, mask)), history
