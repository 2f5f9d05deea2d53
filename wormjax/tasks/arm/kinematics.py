"""The arm's kinematics and the scripted reference manoeuvre of the pick-and-place task: pure JAX,
no MJX, shared by the environment (:mod:`wormjax.tasks.arm.env`, MJX and MuJoCo's C engine) and the
kinematic surrogate (:mod:`wormjax.tasks.arm.surrogate`).

Kinematics: the model's geometry (``robots/cyton_arm/arm.xml``), its forward kinematics
:func:`grip_fk` and the closed-form inverse kinematics :func:`grip_ik` (shoulder yaw, wrist yaw and
roll at 0, the hand pointing down), used offline only: for the reference, the scripted policy and
the motor stage's targets; the controller commands the joints.

Reference and cost: the scripted manoeuvre is a timeline of grip-point waypoints (above A, at A,
close, lift, above B, at B, open, lift: :data:`TIMELINE`), its joint targets from :func:`grip_ik`.
The cost adds, every ``reference_stride`` ticks, the squared distance (m^2) of the grip point to the
reference path (:func:`reference_grip`) and of the cube to where the reference carries it
(:func:`reference_object`): :func:`trajectory_cost_term`. Success (:func:`place_metrics`): at the
end the cube rests within ``success_radius_m`` of B on the table and the gripper has let go.
:func:`action_limits` are the joint-velocity command's limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp

__all__ = [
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
    "phase_at",
    "trajectory_cost_term",
    "waypoints",
    "place_metrics",
    "action_limits",
    "grip_fk",
]


@dataclass(frozen=True)
class ArmConfig:
    """Static settings of the pick-and-place task.

    Attributes:
        ctrl_dt_s: Control period, s (a multiple of the model's 5 ms timestep).
        hover_m: Height of the grip point above the cube's centre when approaching, m.
        grasp_below_m: How far below the cube's centre the reference closes the fingers (and
            carries and sets the cube down), m: inside the grasp window measured on MuJoCo's C
            engine, 12 mm below to 3 mm above the centre
            (:data:`wormjax.tasks.arm.surrogate.GRASP_BELOW_M`, ``GRASP_ABOVE_M``), where the pads
            pinch the cube's middle rather than its top edge.
        home_m: Grip point at rest (x, y, z), m.
        max_joint_speed_radps: Joint velocity command limit, rad/s.
        max_gripper_speed_mps: Finger velocity command limit, m/s.
        reference_stride: Ticks between scored reference points.
        success_radius_m: Cube centre to B (horizontal) at the end, m.
        episode_s: Episode length, s.
    """

    ctrl_dt_s: float = 0.01
    hover_m: float = 0.08
    grasp_below_m: float = 0.004
    home_m: tuple = (0.2, 0.0, 0.2)
    max_joint_speed_radps: float = 1.5
    max_gripper_speed_mps: float = 0.06
    reference_stride: int = 10
    success_radius_m: float = 0.03
    episode_s: float = 11.0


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
def waypoints(config: ArmConfig, place_a, place_b) -> dict[str, jax.Array]:
    """The reference's grip-point waypoints (3,) m by name (:data:`_WAYPOINTS`): ``above_*``
    ``hover_m`` over the cube's centre at A / B, ``at_*`` ``grasp_below_m`` under it."""
    up = jnp.array([0.0, 0.0, config.hover_m])
    down = jnp.array([0.0, 0.0, config.grasp_below_m])
    return {
        "home": jnp.asarray(config.home_m, jnp.float32),
        "above_a": place_a + up,
        "at_a": place_a - down,
        "above_b": place_b + up,
        "at_b": place_b - down,
    }


def _waypoints(config: ArmConfig, place_a, place_b) -> jax.Array:
    """Grip-point waypoints, shape (5, 3) in :data:`_WAYPOINTS` order."""
    points = waypoints(config, place_a, place_b)
    return jnp.stack([points[n] for n in _WAYPOINTS])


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
    with the grip point (``grasp_below_m`` above it), at B from the release on."""
    grip = reference_grip(config, place_a, place_b, time_s)
    lift = TIMELINE[2][1]
    release = TIMELINE[5][1]
    carried = (time_s >= lift) & (time_s < release)
    held = grip + jnp.array([0.0, 0.0, config.grasp_below_m])
    return jnp.where(time_s < lift, place_a, jnp.where(carried, held, place_b))


# ---- scenes and scoring -------------------------------------------------------------------------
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
    """Per-entry limits of the command (8,): the 7 joint velocities rad/s, the finger's m/s."""
    return jnp.array([config.max_joint_speed_radps] * 7 + [config.max_gripper_speed_mps])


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
