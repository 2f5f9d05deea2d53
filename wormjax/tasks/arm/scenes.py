"""The pick-and-place scenes of the arm (issue 19): where the cube starts and where it goes, how it
is turned, its mass and friction, and the errors of what the arm senses of it.

Frame: the arm's base, x forward, y to the left, the table top the plane z = 0 (m, rad).

A and B (the cube's start and place, cube centres) are uniform in two squares of side
``workspace_m`` centred at :data:`A_CENTRE_M` and :data:`B_CENTRE_M` (left and right of the arm),
kept where the arm reaches them with the hand pointing down (horizontal distance from the base in
[:data:`MIN_REACH_M`, :data:`MAX_REACH_M`]) and at least ``min_separation_m`` apart: a draw that
misses is drawn again (up to :data:`_TRIES` times; the last draw is clamped into reach). The paper's
positions were fixed; the squares go beyond it (10, 20 and 30 cm are reported).

The cube's yaw is uniform in ``yaw_rad`` (a cube's yaw matters modulo 90 degrees; +-45 degrees is
every orientation). Its mass and the friction of every contact (pads, cube, table) are scaled by
uniform factors. What the arm senses of the cube (a camera) and of the place (a table marker) has a
bias drawn once a scene (uniform in +-``position_bias_m`` per axis, +-``yaw_bias_rad``) and Gaussian
noise a tick (``position_noise_m``, ``yaw_noise_rad``), from the scene's ``noise_key``.

:data:`TRAIN_RANGES` and :data:`TEST_RANGES` are the training and test distributions (the same
ranges, drawn on different key streams of a seed: :func:`wormjax.tasks.scenes.scene_key`).
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp

from wormjax.tasks.scenes import Ranges, scene_key

__all__ = [
    "A_CENTRE_M",
    "B_CENTRE_M",
    "MIN_REACH_M",
    "MAX_REACH_M",
    "CUBE_HALF_M",
    "ArmSceneRanges",
    "TRAIN_RANGES",
    "TEST_RANGES",
    "ArmScene",
    "draw_scene",
    "draw_scenes",
    "scene_key",
]

A_CENTRE_M = (0.26, 0.13)
"""Centre of the square A is drawn from (x, y), m."""
B_CENTRE_M = (0.26, -0.13)
"""Centre of the square B is drawn from (x, y), m."""
MIN_REACH_M = 0.16
"""Nearest horizontal distance from the base the hand reaches pointing down (with the hover above
the cube; :func:`wormjax.tasks.arm.kinematics.grip_ik`), m."""
MAX_REACH_M = 0.36
"""Farthest (the planar chain 0.4 m from the shoulder pitch axis to the wrist, the wrist 0.1 m above
the grip and the hover 8 cm above the cube leave about 0.37 m), m."""
CUBE_HALF_M = 0.015
"""Half the cube's side (``robots/cyton_arm/arm.xml``), m."""
_TRIES = 16


@dataclass(frozen=True)
class ArmSceneRanges(Ranges):
    """What a scene is drawn from (module docstring; checked when made).

    Attributes:
        workspace_m: Side of the squares A and B are drawn from, m.
        min_separation_m: Least horizontal distance from A to B, m.
        yaw_rad: The cube's yaw about the vertical, rad.
        mass: Factor on the cube's mass.
        friction: Factor on the sliding friction of every contact.
        position_bias_m: Bound of the per-scene bias of the sensed cube and place positions, per
            axis, m.
        position_noise_m: Sigma of their per-tick noise, per axis, m.
        yaw_bias_rad: Bound of the per-scene bias of the sensed yaw, rad.
        yaw_noise_rad: Sigma of its per-tick noise, rad.
    """

    workspace_m: float = 0.10
    min_separation_m: float = 0.10
    yaw_rad: tuple[float, float] = (-0.785398, 0.785398)
    mass: tuple[float, float] = (0.8, 1.2)
    friction: tuple[float, float] = (0.8, 1.2)
    position_bias_m: float = 0.005
    position_noise_m: float = 0.002
    yaw_bias_rad: float = 0.035
    yaw_noise_rad: float = 0.017

    POSITIVE = ("mass", "friction")

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0 < self.workspace_m <= 0.3:
            raise ValueError(
                f"ArmSceneRanges.workspace_m must be in (0, 0.3] m, got {self.workspace_m!r}"
            )


TRAIN_RANGES = ArmSceneRanges()
"""The training distribution (10 cm squares)."""
TEST_RANGES = ArmSceneRanges()
"""The test distribution (the same ranges, drawn on the test stream)."""


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class ArmScene:
    """Everything that varies between scenes (a pytree of arrays; batch axes lead when batched).

    Attributes:
        place_a: The cube's start, its centre (3,), m.
        place_b: Where it is to be placed, its centre (3,), m.
        yaw: The cube's start yaw, rad.
        mass: Factor on the cube's mass.
        friction: Factor on the contacts' sliding friction.
        bias_a: Bias of the sensed cube position (3,), m.
        bias_b: Bias of the sensed place (2,), m.
        bias_yaw: Bias of the sensed yaw, rad.
        noise_key: Key of the per-tick sensor noise.
    """

    place_a: jax.Array
    place_b: jax.Array
    yaw: jax.Array
    mass: jax.Array
    friction: jax.Array
    bias_a: jax.Array
    bias_b: jax.Array
    bias_yaw: jax.Array
    noise_key: jax.Array


def _in_reach(xy: jax.Array) -> jax.Array:
    r = jnp.linalg.norm(xy)
    return (r >= MIN_REACH_M) & (r <= MAX_REACH_M)


def _clamp_reach(xy: jax.Array) -> jax.Array:
    r = jnp.linalg.norm(xy)
    return xy * jnp.clip(r, MIN_REACH_M, MAX_REACH_M) / jnp.maximum(r, 1e-9)


def _draw_places(key: jax.Array, ranges: ArmSceneRanges) -> tuple[jax.Array, jax.Array]:
    """A and B (x, y) in reach and apart (module docstring), by rejection over :data:`_TRIES`."""
    half = ranges.workspace_m / 2
    centres = jnp.asarray([A_CENTRE_M, B_CENTRE_M], jnp.float32)
    draws = jax.random.uniform(key, (_TRIES, 2, 2), jnp.float32, -half, half) + centres
    ok = jax.vmap(
        lambda ab: (
            _in_reach(ab[0])
            & _in_reach(ab[1])
            & (jnp.linalg.norm(ab[0] - ab[1]) >= ranges.min_separation_m)
        )
    )(draws)
    first = jnp.where(jnp.any(ok), jnp.argmax(ok), _TRIES - 1)
    ab = draws[first]
    return _clamp_reach(ab[0]), _clamp_reach(ab[1])


def draw_scene(key: jax.Array, ranges: ArmSceneRanges) -> ArmScene:
    """One scene drawn from ``ranges`` (module docstring)."""
    k = jax.random.split(key, 8)

    def u(i, lo_hi, shape=()):
        return jax.random.uniform(k[i], shape, jnp.float32, lo_hi[0], lo_hi[1])

    a_xy, b_xy = _draw_places(k[0], ranges)
    z = jnp.full((1,), CUBE_HALF_M, jnp.float32)
    pb, yb = ranges.position_bias_m, ranges.yaw_bias_rad
    return ArmScene(
        place_a=jnp.concatenate([a_xy, z]),
        place_b=jnp.concatenate([b_xy, z]),
        yaw=u(1, ranges.yaw_rad),
        mass=u(2, ranges.mass),
        friction=u(3, ranges.friction),
        bias_a=u(4, (-pb, pb), (3,)),
        bias_b=u(5, (-pb, pb), (2,)),
        bias_yaw=u(6, (-yb, yb)),
        noise_key=k[7],
    )


def draw_scenes(key: jax.Array, n: int, ranges: ArmSceneRanges) -> ArmScene:
    """``n`` scenes (a batched :class:`ArmScene`) drawn i.i.d. from ``ranges`` with ``key``.

    Raises:
        ValueError: ``n`` < 1.
    """
    if n < 1:
        raise ValueError(f"the number of scenes must be >= 1, got {n}")
    return jax.vmap(lambda kk: draw_scene(kk, ranges))(jax.random.split(key, n))
