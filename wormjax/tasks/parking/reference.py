"""The reference parking manoeuvre (the Eq. 2 trajectory T of paper Sec. VII) and the scripted
controller that records it.

The manoeuvre is a skid-steer reverse parking into the spot on the right, in six primitives, the six
command neurons of the trajectory circuit (:mod:`wormjax.tasks.parking.controller`):

====  =============  =============================================  ==============================
 #    primitive      (v m/s, w rad/s)                               ends when (pose from the flag)
====  =============  =============================================  ==============================
 1    back_up        (-0.2, hold heading 0)                         x <= ``BACK_UP_X_M``
 2    turn_in        (0, up to +0.5: turn left on the spot)         heading >= pi/2 - 0.01 rad
 3    back_in        (-0.2, hold heading pi/2)                      y <= ``BACK_IN_Y_M``
 4    turn_out       (0, -0.5: turn right on the spot)              heading <= 0.05 rad
 5    align          (0, -2 heading)                                after 1 s
 6    stop           (0, 0)                                         (the end)
====  =============  =============================================  ==============================

The scripted controller is a pure function of the observations (:func:`scripted_action`), so the same
code records the reference in MJX (:func:`record_reference`) and serves as a baseline. The thresholds
were set so that the default scene ends within 2 cm of the target pose (turning on the spot moves
the centre a few cm: the skid-steer base does not rotate about its centre). The shipped reference,
``wormjax/data/mjx_parking_reference.csv``, is the recording in the default scene (no shift, no extra
gap), one row per tick from the flag on; ``python -m wormjax.tasks.parking.reference`` rewrites it.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.tasks.parking.observations import obs_index

__all__ = [
    "PRIMITIVES",
    "BACK_UP_X_M",
    "BACK_IN_Y_M",
    "SEARCH_SPEED_MPS",
    "scripted_init",
    "scripted_action",
    "reference_path",
    "load_reference",
]

PRIMITIVES = ("back_up", "turn_in", "back_in", "turn_out", "align", "stop")
SEARCH_SPEED_MPS = 0.3
"""Forward speed while searching for the spot, m/s."""
REVERSE_SPEED_MPS = 0.2
TURN_RATE_RADPS = 0.5
BACK_UP_X_M = -0.129
"""End of ``back_up``: x from the flag, m."""
BACK_IN_Y_M = -0.941
"""End of ``back_in``: y from the flag, m."""
ALIGN_TICKS = 100
_HALF_PI = float(np.pi / 2)
_FLAG = obs_index("spot_flag")
_FROM_FLAG_X = obs_index("x_from_flag_m")
_FROM_FLAG_Y = obs_index("y_from_flag_m")
_FROM_FLAG_HEADING = obs_index("heading_from_flag_rad")


def scripted_init() -> dict[str, jax.Array]:
    """The scripted controller's state: ``phase`` (0 = searching, 1..6 = the primitives) and the
    tick at which ``align`` began."""
    return {"phase": jnp.zeros((), jnp.int32), "ticks_in_phase": jnp.zeros((), jnp.int32)}


def scripted_action(state: dict, obs: jax.Array) -> tuple[dict, jax.Array]:
    """One tick of the scripted manoeuvre: (state, observations (17,)) -> (state, (v m/s, w rad/s))."""
    flagged = obs[_FLAG] > 0.5
    x, y, th = obs[_FROM_FLAG_X], obs[_FROM_FLAG_Y], obs[_FROM_FLAG_HEADING]
    phase = state["phase"]
    # phase transitions (at most one a tick), evaluated on the current observation
    done = jnp.stack(
        [
            flagged,  # 0 search -> back_up
            x <= BACK_UP_X_M,  # back_up -> turn_in
            th >= _HALF_PI - 0.01,  # turn_in -> back_in
            y <= BACK_IN_Y_M,  # back_in -> turn_out
            th <= 0.05,  # turn_out -> align
            state["ticks_in_phase"] >= ALIGN_TICKS,  # align -> stop
            jnp.array(False),
        ]
    )
    advance = done[phase]
    phase = jnp.where(advance, phase + 1, phase)
    ticks = jnp.where(advance, 0, state["ticks_in_phase"] + 1)
    v = jnp.stack([SEARCH_SPEED_MPS, -REVERSE_SPEED_MPS, 0.0, -REVERSE_SPEED_MPS, 0.0, 0.0, 0.0])[
        phase
    ]
    w = jnp.stack(
        [
            0.0,
            -2.0 * th,
            jnp.minimum(TURN_RATE_RADPS, 2.0 * (_HALF_PI - th) + 0.05),
            2.0 * (_HALF_PI - th),
            -TURN_RATE_RADPS,
            -2.0 * th,
            0.0,
        ]
    )[phase]
    return {"phase": phase, "ticks_in_phase": ticks}, jnp.stack([v, w]).astype(obs.dtype)


def reference_path() -> Path:
    return Path(str(resources.files("wormjax.data").joinpath("mjx_parking_reference.csv")))


def load_reference(path: str | Path | None = None) -> np.ndarray:
    """The reference manoeuvre: poses relative to the flag pose, one per tick from the flag on
    (tick 0 = the flag), shape (ticks, 3) (m, m, rad)."""
    path = Path(path) if path is not None else reference_path()
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return table[:, 1:4].astype(np.float32)
