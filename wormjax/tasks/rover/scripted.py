"""The scripted parking controller: the six primitives of the trajectory circuit as a
closed-loop state machine on the controller's own observations (odometry in the estimated
target's frame, the spot flag, the sonars). It records each scene's reference trajectory (a
reverse S into the spot: pulling up past the spot by as much as the rover is far from it, an arc
turning the rear toward the spot, a steep reverse diagonal, an arc back to the row's heading,
centring) and is the baseline the circuit is compared with.

====  ===========  ==============================================  ===============================
 #    primitive    command (v m/s, w rad/s)                         ends when
====  ===========  ==============================================  ===============================
 0    search       (+SEARCH, 0)                                      the spot is flagged
 1    pull_up      (+SEARCH, hold heading 0)                         x >= ``arc_start_x_m`` +
                                                                      ``arc_start_slope`` y
 2    arc_in       (-ARC_IN_V, +ARC_IN_W): rear swings into the spot  heading >= ``diagonal_rad``
 3    back_in      (-REVERSE, aim the rear at (0, ``arc_out_y_m``))   y <= ``arc_out_y_m``
 4    arc_out      (-ARC_OUT_V, -ARC_OUT_W): back to the row's line   heading <= ``aligned_rad``
 5    centre       (-gain x, hold heading 0), at most CENTRE_V       |x| <= ``centred_m``
 6    stop         (0, 0)                                            (the end)
====  ===========  ==============================================  ===============================

Reversing slows as a rear sonar's range falls below ``sonar_stop_m`` + ``sonar_slow_m`` and
stops below ``sonar_stop_m`` (the collision-avoidance circuit's graded inhibition of the reverse
motor); while reversing is stopped the turn stops too, except in ``arc_out``, which ends as a
pivot by the curb. It resumes when the range clears. x, y, heading are the observations
``x_m``, ``y_m``, ``theta_rad`` (the target frame: x along the row, y to the left; the target
is 0, 0, 0).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from wormjax.rollout import Policy
from wormjax.tasks.rover.env import obs_index

__all__ = ["PRIMITIVES", "Script", "SCRIPT", "scripted_policy"]

PRIMITIVES = ("search", "pull_up", "arc_in", "back_in", "arc_out", "centre", "stop")


class Script(NamedTuple):
    """The scripted controller's set points (a pytree: a grid of them can be vmapped)."""

    search_mps: float = 0.4
    reverse_mps: float = 0.25
    arc_in_v_mps: float = 0.15
    arc_in_w_radps: float = 0.8
    arc_out_v_mps: float = 0.08
    arc_out_w_radps: float = 0.8
    arc_start_x_m: float = 0.2
    arc_start_slope: float = 0.2
    diagonal_rad: float = 0.9
    arc_out_y_m: float = 0.05
    aligned_rad: float = 0.03
    centred_m: float = 0.02
    centre_gain: float = 1.0
    centre_max_mps: float = 0.15
    heading_gain: float = 2.0
    sonar_stop_m: float = 0.08
    sonar_slow_m: float = 0.25
    aim_min_rad: float = 0.6
    aim_max_rad: float = 1.55


SCRIPT = Script()
"""The set points used for the references (fixed before any test scene was drawn)."""

_X, _Y, _TH = obs_index("x_m"), obs_index("y_m"), obs_index("theta_rad")
_FOUND = obs_index("spot_found")
_SONAR = obs_index(("sonar_left_m", "sonar_right_m"))


def _step(p: Script, phase: jax.Array, obs: jax.Array) -> tuple[jax.Array, jax.Array]:
    x, y, th = obs[_X], obs[_Y], obs[_TH]
    sonar = jnp.min(obs[_SONAR])
    ends = jnp.stack(
        [
            obs[_FOUND] > 0.5,
            x >= p.arc_start_x_m + p.arc_start_slope * y,
            th >= p.diagonal_rad,
            y <= p.arc_out_y_m,
            th <= p.aligned_rad,
            jnp.abs(x) <= p.centred_m,
            jnp.zeros((), bool),
        ]
    )
    phase = jnp.where(ends[phase], phase + 1, phase)
    k = p.heading_gain
    centre_v = jnp.clip(-p.centre_gain * x, -p.centre_max_mps, p.centre_max_mps)
    v = jnp.stack(
        [
            p.search_mps,
            p.search_mps,
            -p.arc_in_v_mps,
            -p.reverse_mps,
            -p.arc_out_v_mps,
            centre_v,
            0.0,
        ]
    )[phase]
    aim = jnp.clip(jnp.arctan2(y - p.arc_out_y_m, x), p.aim_min_rad, p.aim_max_rad)
    w = jnp.stack(
        [0.0, -k * th, p.arc_in_w_radps, k * (aim - th), -p.arc_out_w_radps, -k * th, 0.0]
    )[phase]
    room = jnp.clip((sonar - p.sonar_stop_m) / p.sonar_slow_m, 0.0, 1.0)
    reversing = v < 0
    v = jnp.where(reversing, v * room, v)
    # blocked behind: the turn stops too, except in arc_out, which ends as a pivot by the curb
    w = jnp.where(reversing & (room <= 0.0) & (phase != PRIMITIVES.index("arc_out")), 0.0, w)
    return phase, jnp.stack([v, w]).astype(jnp.float32)


def scripted_policy(p: Script = SCRIPT) -> Policy:
    """The scripted controller as a :class:`~wormjax.rollout.Policy` (state: the primitive)."""
    return Policy(init=lambda: jnp.zeros((), jnp.int32), step=lambda c, obs: _step(p, c, obs))
