"""The stages of the joint-space arm controller's hierarchical training (paper Sec. VIII) that run
before the whole circuit is fine-tuned: (b) the motor network and (a) the upper interneurons, each
trained in isolation on the kinematic surrogate with the command neurons forced by the scripted
timeline. In this controller the triggers read the servo neurons (arrived = no error left), so the
motor network trains first and the triggers on top of it.

**Motor stage** (:func:`train_motor_stage`), "move the arm to the desired position while its
command neuron is active": the command neurons are forced (pulse inputs) by the scripted timeline's phase
(:data:`PHASE_PRIMITIVE`), the controller drives the kinematic surrogate
(:mod:`wormjax.tasks.arm.surrogate`), and the loss is the squared error of the joint angles and the
gripper target to the phase's goal (:func:`phase_goals`: the offline closed-form inverse kinematics
of the phase's end waypoint, the wrist roll turned to the cube's yaw, the shoulder and wrist yaw
0) plus :data:`GRIP_WEIGHT_PER_M2` x the grip point's squared distance from the goal's, averaged
over the last :data:`SCORED_S` of every phase: the arm must have arrived when the phase ends. Only
the synapses into the servo, descent-gate, hold and motor neurons train (:func:`motor_mask`); the
gradient flows through the whole closed loop (BPTT, optax Adam with a cosine schedule),
conductances kept >= 0 and slopes in range (:func:`feasible`).

**Trigger stage** (:func:`train_trigger_stage`), "activate when the arm reaches the desired
positions": each upper interneuron's potential against when its condition holds
(:func:`trigger_labels`: ``t_start`` always, ``t_at_a`` closing would grasp the cube at A,
``t_at_b`` the grip within :data:`AT_RADIUS_M` of B, ``t_grasped`` the cube held, ``t_lifted``
held and 5 cm up), scored by :func:`margin_error` (on the right side of its command's threshold,
with a margin), in both the forced and the stacked loop (:func:`trigger_stage_loss`). Only the
synapses into the triggers train (:func:`trigger_mask`).
"""

from __future__ import annotations

import dataclasses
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
from wormjax.tasks.arm import env as E
from wormjax.tasks.arm.controller import (
    HOLD_JOINTS,
    HOLDS_STILL,
    INPUT_ENCODING,
    JOINT_MOTORS,
    MOTOR_RANGES,
    MOTORS,
    PRIMITIVES,
    SERVO_JOINTS,
    TRIGGERS,
)
from wormjax.tasks.arm.kinematics import TIMELINE, grip_fk, grip_ik, phase_at, waypoints
from wormjax.tasks.arm.scenes import ArmScene
from wormjax.tasks.arm.surrogate import in_grasp_region, surrogate_episode

__all__ = [
    "PHASE_PRIMITIVE",
    "SCORED_S",
    "GRIPPER_WEIGHT",
    "GRIP_WEIGHT_PER_M2",
    "phase_goals",
    "forced_controller",
    "motor_mask",
    "hold_mask",
    "stage_mask",
    "trigger_mask",
    "trigger_labels",
    "trigger_loss",
    "train_trigger_stage",
    "balanced_error",
    "balanced_mean",
    "margin_error",
    "trigger_stage_loss",
    "TRIGGER_ON_MV",
    "TRIGGER_OFF_MV",
    "AT_RADIUS_M",
    "SIGMA_RANGE_PER_MV",
    "feasible",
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
GRIP_WEIGHT_PER_M2 = 2000.0
"""Weight of the grip point's squared distance (m^2) from the phase goal's in the motor loss: 5 mm
off counts as 0.22 rad off. The grasp needs the grip within 8 mm of the cube's centre across the
fingers (:data:`~wormjax.tasks.arm.surrogate.GRASP_ACROSS_M`, measured on the C engine), and joint
errors alone let 8-13 mm through (``docs/mjx_arm.md``)."""
_AT_TIME = E.obs_index("time")


def phase_goals(env: E.ArmEnv, scene: ArmScene) -> jax.Array:
    """The goal of each phase: joint angles (7,) and gripper target, shape (phases, 8)."""
    points = waypoints(env.config, scene.place_a, scene.place_b)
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
    table = np.asarray(PHASE_PRIMITIVE)  # a constant: the controller may be built under a trace

    def sensors(obs):
        one_hot = jax.nn.one_hot(jnp.asarray(table)[phase_at(obs[_AT_TIME])], len(PRIMITIVES))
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


def stage_mask(controller: CircuitController, posts) -> CircuitParams:
    """The trainable entries of the synapses into the neurons named ``posts`` (a gap junction's
    either way); every other entry frozen."""
    c = controller.circuit
    into = {c.index(n) for n in posts}

    def keep(s):
        return s.post in into or (s.kind == SynapseType.GAP_JUNCTION and s.pre in into)

    staged = c.with_synapses(
        s if keep(s) else dataclasses.replace(s, trainable=frozenset()) for s in c.synapses
    )
    return trainable_mask(staged)


def motor_mask(controller: CircuitController) -> CircuitParams:
    """The motor stage's trainable entries: the synapses into the servo, descent-gate, hold and
    motor neurons."""
    names = [
        *(f"{t}_{j}{s}" for t in "ab" for j in SERVO_JOINTS for s in "+-"),
        "d_a",
        "d_b",
        *(f"h_{j}{s}" for j in HOLD_JOINTS for s in "+-"),
        *MOTORS,
    ]
    return stage_mask(controller, names)


def hold_mask(controller: CircuitController) -> CircuitParams:
    """The hold stage's trainable entries: the weights ``w`` of the synapses of the
    :data:`~wormjax.tasks.arm.controller.HOLDS_STILL` commands onto the joint motor neurons (the
    ``grasp_holds`` design's additions; none in the plain design), as the memetic stages train
    weights only."""
    c = controller.circuit
    pres = {c.index(p) for p in HOLDS_STILL}
    joints = {c.index(m) for m in JOINT_MOTORS}

    def one(s):
        keep = s.pre in pres and s.post in joints
        return dataclasses.replace(s, trainable=s.trainable & {"w"} if keep else frozenset())

    staged = c.with_synapses(one(s) for s in c.synapses)
    return trainable_mask(staged)


CLIP_NORM = 10.0
"""Largest global norm of a stage's gradient (larger ones are scaled down)."""
SIGMA_RANGE_PER_MV = (0.01, 2.0)
"""The range a trained sigmoid slope is kept in, 1/mV (the operators' default is 0.5): from nearly
linear across the 50 mV a sensor spans to a step 2 mV wide."""


def feasible(params: CircuitParams) -> CircuitParams:
    """``params`` projected onto what the model allows: conductances >= 0, slopes in
    :data:`SIGMA_RANGE_PER_MV`."""
    lo, hi = SIGMA_RANGE_PER_MV
    return dataclasses.replace(
        params,
        w=jnp.maximum(params.w, 0.0),
        gap_w=jnp.maximum(params.gap_w, 0.0),
        sigma_per_mv=jnp.clip(params.sigma_per_mv, lo, hi),
    )


def motor_loss(
    forced: CircuitController, env: E.ArmEnv, params: CircuitParams, scene: ArmScene
) -> jax.Array:
    """The stage's loss of one scene (module docstring)."""
    goals = phase_goals(env, scene)
    ends = jnp.array([p[1] for p in TIMELINE])
    dt = env.config.ctrl_dt_s
    weight = jnp.array([1.0] * 7 + [GRIPPER_WEIGHT])
    grip_goals = jax.vmap(lambda g: grip_fk(g[:7]))(goals)

    def score(s, tick):
        time_s = s.t * dt
        k = phase_at(time_s - dt)  # the phase the tick was in
        scored = (time_s > ends[k] - SCORED_S) & (time_s <= ends[k])
        err = jnp.sum(weight * (s.target - goals[k]) ** 2)
        err = err + GRIP_WEIGHT_PER_M2 * jnp.sum((s.grip - grip_goals[k]) ** 2)
        return jnp.where(scored, err, 0.0)

    ticks = int(round(TIMELINE[-1][1] / dt))
    out = surrogate_episode(
        env, circuit_policy(forced, feasible(params)), scene, ticks, score=score
    )
    return out.score / (len(TIMELINE) * round(SCORED_S / dt))


def _train(
    loss_of: Callable[[CircuitParams, ArmScene], jax.Array],
    base: CircuitParams,
    mask: CircuitParams,
    draw: Callable[[jax.Array, int], ArmScene],
    steps: int,
    batch: int,
    lr: float,
    seed: int,
    progress: Callable[[int, float], None] | None,
) -> tuple[CircuitParams, list[float]]:
    """Adam (cosine schedule, gradients clipped to :data:`CLIP_NORM`) on the ``mask`` entries of
    ``base``: ``steps`` steps of the mean ``loss_of`` over ``batch`` scenes drawn anew each step; a
    step whose loss or gradient is not finite is skipped."""
    opt = optax.chain(
        optax.clip_by_global_norm(CLIP_NORM), optax.adam(optax.cosine_decay_schedule(lr, steps))
    )

    def loss(x, scenes):
        p = unravel_trainable(x, base, mask)
        return jnp.mean(jax.vmap(lambda s: loss_of(p, s))(scenes))

    @jax.jit
    def update(x, state, key):
        value, grad = jax.value_and_grad(loss)(x, draw(key, batch))
        finite = jnp.isfinite(value) & jnp.all(jnp.isfinite(grad))
        upd, new_state = opt.update(jnp.where(finite, grad, 0.0), state, x)
        keep = lambda new, old: jnp.where(finite, new, old)  # noqa: E731
        new_x = keep(optax.apply_updates(x, upd), x)
        return new_x, jax.tree.map(keep, new_state, state), value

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
    return feasible(unravel_trainable(x, base, mask)), history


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
    ``batch`` scenes a step from ``draw(key, n)``; returns the trained parameters (:func:`feasible`) and the
    loss of every step."""
    forced = forced_controller(controller, env.config)
    base = controller.params if params is None else params
    return _train(
        lambda p, scene: motor_loss(forced, env, p, scene),
        base,
        motor_mask(controller),
        draw,
        steps,
        batch,
        lr,
        seed,
        progress,
    )


# ---- the trigger stage --------------------------------------------------------------------------
AT_RADIUS_M = 0.015
"""Grip-point distance from B within which the arm counts as arrived there, m (at A, arrived means
closing now would grasp: :func:`~wormjax.tasks.arm.surrogate.in_grasp_region`)."""
LIFTED_M = 0.05
"""Height of the held cube's centre above the table at which it counts as lifted, m."""


def trigger_mask(controller: CircuitController) -> CircuitParams:
    """The trigger stage's trainable entries: the synapses into the upper interneurons."""
    return stage_mask(controller, TRIGGERS)


def trigger_labels(s) -> jax.Array:
    """When each trigger (:data:`~wormjax.tasks.arm.controller.TRIGGERS`) should be active in the
    surrogate state ``s``, shape (5,) of 0/1 (module docstring)."""
    sc = s.scene
    at_a = in_grasp_region(s.grip, sc.place_a, sc.yaw)
    at_b = jnp.linalg.norm(s.grip - sc.place_b) < AT_RADIUS_M
    lifted = s.held & (s.obj[2] > sc.place_a[2] + LIFTED_M)
    return jnp.stack([jnp.ones_like(at_a), at_a, s.held, lifted, at_b]).astype(jnp.float32)


def balanced_mean(err: jax.Array, label: jax.Array) -> jax.Array:
    """Per-tick errors (ticks, neurons) averaged separately over each neuron's active and inactive
    ticks of the 0/1 ``label`` (then over both and the neurons), so a neuron that is rarely meant
    to be active cannot score well by staying off."""
    on = label > 0.5

    def part(mask):
        n = jnp.sum(mask, axis=0)
        return jnp.where(n > 0, jnp.sum(err * mask, axis=0) / jnp.maximum(n, 1), 0.0), n > 0

    e_on, has_on = part(on)
    e_off, has_off = part(~on)
    return jnp.mean((e_on + e_off) / jnp.maximum(has_on.astype(err.dtype) + has_off, 1.0))


def balanced_error(level: jax.Array, label: jax.Array) -> jax.Array:
    """Squared error of activation levels (ticks, neurons) in [0, 1] against 0/1 labels,
    :func:`balanced_mean`."""
    return balanced_mean((level - label) ** 2, label)


TRIGGER_ON_MV = -30.0
"""Potential an active trigger must reach, mV: 10 mV above the -40 mV threshold of the synapse
that starts its command neuron (:func:`wormjax.design.latched_sequence`, the operators' default)."""
TRIGGER_OFF_MV = -50.0
"""Potential an inactive trigger must stay below, mV (10 mV under that threshold)."""


def margin_error(v_mv: jax.Array, label: jax.Array) -> jax.Array:
    """How far the triggers' potentials (ticks, neurons) are on the wrong side of
    :data:`TRIGGER_ON_MV` (label 1) or :data:`TRIGGER_OFF_MV` (label 0), squared in units of 10
    mV, :func:`balanced_mean`. A level error ((v + 70) / 50 against the label) let a trigger sit
    at -40.5 mV, just under its command's threshold, at a small cost and no command ever started
    (``docs/mjx_arm.md``); this one is zero only on the right side of the threshold, with a
    margin."""
    short = jnp.where(label > 0.5, TRIGGER_ON_MV - v_mv, v_mv - TRIGGER_OFF_MV)
    return balanced_mean((jnp.maximum(short, 0.0) / 10.0) ** 2, label)


def trigger_loss(
    controller: CircuitController, env: E.ArmEnv, params: CircuitParams, scene: ArmScene
) -> jax.Array:
    """:func:`margin_error` of the triggers in one scene with ``controller`` (the stacked network,
    or its :func:`forced_controller`) driving the surrogate."""
    idx = jnp.asarray([controller.structure.names.index(t) for t in TRIGGERS])
    out = surrogate_episode(
        env,
        circuit_policy(controller, feasible(params)),
        scene,
        record=lambda s, v, obs, action: (v[idx], trigger_labels(s)),
    )
    v, labels = out.record
    return margin_error(v, labels)


def trigger_stage_loss(
    controller: CircuitController,
    forced: CircuitController,
    env: E.ArmEnv,
    params: CircuitParams,
    scene: ArmScene,
) -> jax.Array:
    """The trigger stage's loss of one scene: the mean of :func:`trigger_loss` in the forced loop
    (``forced``: the scripted phases drive the arm through every condition, so every trigger has
    ticks when it must fire) and in the stacked network's own loop (``controller``: the inputs the
    triggers see when they drive the commands themselves). Either alone fails: trained in the
    stacked loop only, a trigger whose condition the arm never reaches scores perfectly by staying
    off; in the forced loop only, ``t_at_b`` fired at the lift in the stacked network
    (``docs/mjx_arm.md``)."""
    return 0.5 * (
        trigger_loss(forced, env, params, scene) + trigger_loss(controller, env, params, scene)
    )


def train_trigger_stage(
    controller: CircuitController,
    env: E.ArmEnv,
    draw: Callable[[jax.Array, int], ArmScene],
    *,
    params: CircuitParams,
    steps: int = 300,
    batch: int = 16,
    lr: float = 0.02,
    seed: int = 0,
    progress: Callable[[int, float], None] | None = None,
) -> tuple[CircuitParams, list[float]]:
    """Train the upper interneurons (module docstring) on top of ``params`` (the motor stage's
    result) on :func:`trigger_stage_loss`: the trained parameters and the loss of every step."""
    forced = forced_controller(controller, env.config)
    return _train(
        lambda p, scene: trigger_stage_loss(controller, forced, env, p, scene),
        params,
        trigger_mask(controller),
        draw,
        steps,
        batch,
        lr,
        seed,
        progress,
    )
