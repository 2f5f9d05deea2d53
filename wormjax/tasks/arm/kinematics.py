"""The arm's kinematics and the scripted reference manoeuvre of the pick-and-place task: pure JAX,
no MJX, shared by the MJX environment (:mod:`wormjax.tasks.arm.grip_env`) and the kinematic surrogate
(:mod:`wormjax.tasks.arm.grip_surrogate`).

Kinematics: the model's geometry (``robots/cyton_arm/arm.xml``) and the closed-form inverse
kinematics :func:`grip_ik` (shoulder yaw, wrist yaw and roll at 0, the hand pointing down).

Reference and cost: the scripted manoeuvre is a timeline of grip-point waypoints (above A, at A,
close, lift, above B, at B, open, lift: :data:`TIMELINE`), its joint targets from :func:`grip_ik`.
The cost adds, every ``reference_stride`` ticks, the squared distance (m^2) of the grip point to the
reference path (:func:`reference_grip`) and of the cube to where the reference carries it
(:func:`reference_object`): :func:`trajectory_cost_term`. Success (:func:`place_metrics`): at the
end the cube rests within ``success_radius_m`` of B on the table and the gripper has let go.
:func:`scripted_command` is the manoeuvre as a ``"grip"``-mode command; :func:`draw_places` draws a
scene's A and B; :func:`action_limits` and :func:`integrate_grip_command` are the command interface
of the action modes.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp

__all__ = [
    "ACTION_MODES",
    "ArmConfig",
    "SHOULDER_Z_M",
    "UPPER_ARM_M",
    "FOREARM_M",
    "WRIST_TO_GRIP_M",
    "CUBE_HALF_M",
    "OPEN_M",
    "CLOSE_M",
    "TIMELINE",
    "grip_ik",
    "reference_grip",
    "reference_object",
    "phase_index",
    "phase_at",
    "scripted_command",
    "draw_places",
    "trajectory_cost_term",
    "place_metrics",
    "action_limits",
    "integrate_grip_command",
    "grip_fk",
]

ACTION_MODES = ("joint", "grip")
"""The arm's action modes (:class:`ArmConfig`)."""


@dataclass(frozen=True)
class ArmConfig:
    """Static settings of the pick-and-place task.

    Attributes:
        ctrl_dt_s: Control period, s (a multiple of the model's 5 ms timestep).
        a_box: Cube start A: ((x lo, x hi), (y lo, y hi)), m.
        b_box: Place B: ((x lo, x hi), (y lo, y hi)), m.
        hover_m: Height of the grip point above the cube's centre when approaching, m.
        home_m: Grip point at rest (x, y, z), m.
        max_joint_speed_radps: Joint velocity command limit, rad/s.
        max_gripper_speed_mps: Finger velocity command limit, m/s.
        action_mode: ``"joint"`` (8 joint and gripper velocities) or ``"grip"`` (grip-point
            velocity (3,) and gripper velocity).
        max_grip_speed_mps: Grip-point velocity command limit per axis, m/s (``"grip"`` mode).
        workspace_box: Bounds of the grip-point target ((x lo, x hi), (y lo, y hi), (z lo, z hi)), m.
        reference_stride: Ticks between scored reference points.
        success_radius_m: Cube centre to B (horizontal) at the end, m.
        episode_s: Episode length, s.
    """

    ctrl_dt_s: float = 0.01
    a_box: tuple = ((0.24, 0.34), (0.05, 0.2))
    b_box: tuple = ((0.2, 0.32), (-0.22, -0.08))
    hover_m: float = 0.08
    home_m: tuple = (0.2, 0.0, 0.2)
    max_joint_speed_radps: float = 1.5
    max_gripper_speed_mps: float = 0.06
    action_mode: str = "joint"
    max_grip_speed_mps: float = 0.15
    workspace_box: tuple = ((0.12, 0.42), (-0.3, 0.3), (0.01, 0.3))
    reference_stride: int = 10
    success_radius_m: float = 0.03
    episode_s: float = 11.0

    def __post_init__(self) -> None:
        if self.action_mode not in ACTION_MODES:
            raise ValueError(
                f"ArmConfig.action_mode must be one of {ACTION_MODES}, got {self.action_mode!r}"
            )


# Geometry of the model (robots/cyton_arm/arm.xml), m: shoulder pitch axis height, upper arm, forearm,
# wrist pitch axis to the grip point.
SHOULDER_Z_M = 0.12
UPPER_ARM_M = 0.2
FOREARM_M = 0.2
WRIST_TO_GRIP_M = 0.10
CUBE_HALF_M = 0.015
OPEN_M = 0.03  # finger travel when open (the joint range)
CLOSE_M = -0.005  # the gripper's target when closed: squeezes a 3 cm cube (fingers stop at 0.013)

# The scripted manoeuvre: (phase name, end time s, grip waypoint, gripper target).
# Waypoints: "home", "above_a", "at_a", "above_b", "at_b".
TIMELINE = (
    ("reach_a", 2.0, "above_a", OPEN_M),
    ("descend_a", 3.2, "at_a", OPEN_M),
    ("grasp", 4.0, "at_a", CLOSE_M),
    ("lift_a", 5.0, "above_a", CLOSE_M),
    ("carry", 7.0, "above_b", CLOSE_M),
    ("descend_b", 8.2, "at_b", CLOSE_M),
    ("release", 9.0, "at_b", OPEN_M),
    ("retreat", 10.0, "above_b", OPEN_M),
)
_WAYPOINTS = ("home", "above_a", "at_a", "above_b", "at_b")


# ---- kinematics ---------------------------------------------------------------------------------
def grip_ik(grip_m: jax.Array) -> jax.Array:
    """Joint angles (7,) rad that put the grip point at ``grip_m`` (x, y, z) with the hand pointing
    straight down, closed form: shoulder roll to the azimuth, then the planar shoulder-pitch /
    elbow-pitch / wrist-pitch chain (elbow bent forward); shoulder yaw, wrist yaw and roll 0. Points
    out of reach are clamped to the reachable boundary."""
    x, y, z = grip_m[0], grip_m[1], grip_m[2]
    roll = jnp.arctan2(y, x)
    r = jnp.hypot(x, y)
    # the wrist pitch axis sits WRIST_TO_GRIP_M above the grip point
    pr, pz = r, z + WRIST_TO_GRIP_M - SHOULDER_Z_M
    d2 = pr**2 + pz**2
    cos_elbow = (d2 - UPPER_ARM_M**2 - FOREARM_M**2) / (2 * UPPER_ARM_M * FOREARM_M)
    elbow = jnp.arccos(jnp.clip(cos_elbow, -1.0, 1.0))
    # angles from the vertical, positive toward the target (pitch about y tilts +z toward +x)
    shoulder = jnp.arctan2(pr, pz) - jnp.arctan2(
        FOREARM_M * jnp.sin(elbow), UPPER_ARM_M + FOREARM_M * jnp.cos(elbow)
    )
    wrist = jnp.pi - shoulder - elbow
    zero = jnp.zeros_like(roll)
    return jnp.stack([roll, shoulder, zero, elbow, zero, wrist, zero])


# ---- the reference manoeuvre --------------------------------------------------------------------
def _waypoints(config: ArmConfig, place_a, place_b) -> jax.Array:
    """Grip-point waypoints, shape (5, 3) in :data:`_WAYPOINTS` order."""
    up = jnp.array([0.0, 0.0, config.hover_m])
    return jnp.stack(
        [jnp.asarray(config.home_m, jnp.float32), place_a + up, place_a, place_b + up, place_b]
    )


def phase_at(time_s: jax.Array) -> jax.Array:
    """The :data:`TIMELINE` phase at ``time_s`` (0 .. len - 1; the last after the timeline)."""
    ends = jnp.array([p[1] for p in TIMELINE])
    return jnp.minimum(jnp.sum(time_s >= ends), len(TIMELINE) - 1)


def _segments(config: ArmConfig, place_a, place_b):
    """Per phase: (start waypoint, end waypoint) positions (phases, 2, 3), start and end times."""
    wp = _waypoints(config, place_a, place_b)
    index = {n: i for i, n in enumerate(_WAYPOINTS)}
    ends = [index[p[2]] for p in TIMELINE]
    starts = [index["home"]] + ends[:-1]
    t_end = jnp.array([p[1] for p in TIMELINE])
    t_start = jnp.concatenate([jnp.zeros((1,)), t_end[:-1]])
    return wp[jnp.array(starts)], wp[jnp.array(ends)], t_start, t_end


def reference_grip(config: ArmConfig, place_a, place_b, time_s) -> jax.Array:
    """The reference grip point at ``time_s`` (3,), m: each phase moves linearly from the previous
    waypoint to its own (smoothstep in time), then holds after the timeline's end."""
    start, end, t0, t1 = _segments(config, place_a, place_b)
    k = phase_at(time_s)
    s = jnp.clip((time_s - t0[k]) / (t1[k] - t0[k]), 0.0, 1.0)
    s = s * s * (3 - 2 * s)
    return start[k] + s * (end[k] - start[k])


def reference_object(config: ArmConfig, place_a, place_b, time_s) -> jax.Array:
    """Where the reference has the cube's centre at ``time_s`` (3,), m: at A until the lift, then
    with the grip point (the cube's centre is the grip point), at B from the release on."""
    grip = reference_grip(config, place_a, place_b, time_s)
    lift = TIMELINE[2][1]
    release = TIMELINE[5][1]
    carried = (time_s >= lift) & (time_s < release)
    return jnp.where(time_s < lift, place_a, jnp.where(carried, grip, place_b))


def phase_index(config: ArmConfig, t: jax.Array) -> jax.Array:
    """The :data:`TIMELINE` phase of tick ``t`` (0 .. len - 1; the last after the timeline)."""
    return phase_at(t * config.ctrl_dt_s)


def scripted_command(
    config: ArmConfig,
    t: jax.Array,
    place_a: jax.Array,
    place_b: jax.Array,
    grip_target: jax.Array,
    gripper_target: jax.Array,
    gain_per_s: float = 4.0,
) -> jax.Array:
    """The scripted manoeuvre's ``"grip"``-mode command (4,) at tick ``t``: toward the reference grip
    point a moment ahead, and the phase's gripper target."""
    time_s = t * config.ctrl_dt_s
    grip = reference_grip(config, place_a, place_b, time_s + 0.1)
    gripper = jnp.array([p[3] for p in TIMELINE])[phase_at(time_s)] - gripper_target
    return gain_per_s * jnp.concatenate([grip - grip_target, gripper[None]])


# ---- scenes and scoring -------------------------------------------------------------------------
def draw_places(config: ArmConfig, key: jax.Array) -> tuple[jax.Array, jax.Array]:
    """A scene's A and B (cube centres (3,), m), uniform in ``a_box`` / ``b_box``."""
    ka, kb = jax.random.split(key)

    def draw(k, box):
        lo = jnp.array([box[0][0], box[1][0]])
        hi = jnp.array([box[0][1], box[1][1]])
        xy = jax.random.uniform(k, (2,), minval=lo, maxval=hi)
        return jnp.concatenate([xy, jnp.array([CUBE_HALF_M])])

    return draw(ka, config.a_box), draw(kb, config.b_box)


def trajectory_cost_term(config: ArmConfig, place_a, place_b, t, grip, obj) -> jax.Array:
    """The cost added at tick ``t`` (every ``reference_stride`` ticks, else 0), m^2: squared
    distances of the grip point and the cube to the reference's."""
    time_s = t * config.ctrl_dt_s
    grip_err = grip - reference_grip(config, place_a, place_b, time_s)
    obj_err = obj - reference_object(config, place_a, place_b, time_s)
    due = t % config.reference_stride == 0
    return jnp.where(due, jnp.sum(grip_err**2) + jnp.sum(obj_err**2), 0.0)


def place_metrics(config: ArmConfig, obj, place_b, held, cost) -> dict[str, jax.Array]:
    """Final-state figures from the cube's centre ``obj`` (3,), the place ``place_b``, whether the
    gripper still ``held`` it and the ``cost``: ``place_error_m`` (horizontal), ``height_m``,
    ``grasped``, ``success`` (within ``success_radius_m`` of B, resting on the table, let go),
    ``cost``."""
    error = jnp.linalg.norm(obj[:2] - place_b[:2])
    resting = obj[2] < CUBE_HALF_M + 0.005
    return {
        "place_error_m": error,
        "height_m": obj[2],
        "grasped": held,
        "success": (error < config.success_radius_m) & resting & ~held,
        "cost": cost,
    }


# ---- commands ----------------------------------------------------------------------------------
def action_limits(config: ArmConfig) -> jax.Array:
    """Per-entry limits of the config's action mode: ``"joint"`` (8,) rad/s and m/s, ``"grip"``
    (4,) m/s."""
    if config.action_mode == "joint":
        return jnp.array([config.max_joint_speed_radps] * 7 + [config.max_gripper_speed_mps])
    return jnp.array([config.max_grip_speed_mps] * 3 + [config.max_gripper_speed_mps])


def integrate_grip_command(config: ArmConfig, grip, gripper, action):
    """One tick of a ``"grip"``-mode command (4,), clipped to :func:`action_limits`: the grip-point
    target (3,) m, kept in ``workspace_box``, and the finger travel target, kept in
    [``CLOSE_M``, ``OPEN_M``]."""
    box = jnp.asarray(config.workspace_box, jnp.float32)
    v = jnp.clip(action, -action_limits(config), action_limits(config))
    grip = jnp.clip(grip + config.ctrl_dt_s * v[:3], box[:, 0], box[:, 1])
    return grip, jnp.clip(gripper + config.ctrl_dt_s * v[3], CLOSE_M, OPEN_M)


# ---- forward kinematics -----------------------------------------------------------------------
# The chain of robots/cyton_arm/arm.xml, base to grip site: (offset along the parent's z before the
# joint, m; joint axis). The shoulder roll sits 0.06 m above the table, the grip site 0.06 m past
# the wrist roll.
_CHAIN = ((0.06, "z"), (0.06, "y"), (0.1, "z"), (0.1, "y"), (0.1, "z"), (0.1, "y"), (0.04, "z"))
_GRIP_OFFSET_M = 0.06


def _rot(axis: str, angle: jax.Array) -> jax.Array:
    c, s = jnp.cos(angle), jnp.sin(angle)
    one, zero = jnp.ones_like(c), jnp.zeros_like(c)
    if axis == "z":
        rows = ((c, -s, zero), (s, c, zero), (zero, zero, one))
    else:
        rows = ((c, zero, s), (zero, one, zero), (-s, zero, c))
    return jnp.stack([jnp.stack(r) for r in rows])


def grip_fk(q: jax.Array) -> jax.Array:
    """The grip point (x, y, z) m of the 7 joint angles ``q`` (rad): the model's chain, pure JAX
    (the inverse of :func:`grip_ik` where that is exact)."""
    pos = jnp.zeros(3, q.dtype)
    rot = jnp.eye(3, dtype=q.dtype)
    for i, (offset, axis) in enumerate(_CHAIN):
        pos = pos + rot @ jnp.array([0.0, 0.0, offset], q.dtype)
        rot = rot @ _rot(axis, q[i])
    return pos + rot @ jnp.array([0.0, 0.0, _GRIP_OFFSET_M], q.dtype)
