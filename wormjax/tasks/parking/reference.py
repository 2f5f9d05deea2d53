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

__all__ = [
    "PRIMITIVES",
    "BACK_UP_X_M",
    "BACK_IN_Y_M",
    "SEARCH_SPEED_MPS",
    "scripted_init",
    "scripted_action",
    "record_reference",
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


def scripted_init() -> dict[str, jax.Array]:
    """The scripted controller's state: ``phase`` (0 = searching, 1..6 = the primitives) and the
    tick at which ``align`` began."""
    return {"phase": jnp.zeros((), jnp.int32), "ticks_in_phase": jnp.zeros((), jnp.int32)}


def scripted_action(state: dict, obs: jax.Array) -> tuple[dict, jax.Array]:
    """One tick of the scripted manoeuvre: (state, observations (17,)) -> (state, (v m/s, w rad/s))."""
    flagged = obs[13] > 0.5
    x, y, th = obs[14], obs[15], obs[16]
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


def record_reference(task, ticks: int = 2100) -> dict[str, np.ndarray]:
    """Run the scripted controller in the default scene of ``task`` (a
    :class:`~wormjax.tasks.parking.env.ParkingTask` with ``start_at_spot`` off) and return per-tick arrays
    ``pose`` (ticks, 3), ``from_flag`` (ticks, 3), ``phase`` (ticks,), ``flag_tick``, ``collisions``."""
    from wormjax.tasks.parking.env import reset_scene, step

    def tick(carry, _):
        env, sc = carry
        sc, action = scripted_action(sc, env.obs)
        env = step(task, env, action)
        return (env, sc), (env.obs[:3], env.obs[14:17], sc["phase"], env.flag_tick)

    @jax.jit
    def run():
        env = reset_scene(task, 0.0, 0.0)
        (env, _), out = jax.lax.scan(tick, (env, scripted_init()), None, length=ticks)
        return env, out

    env, (pose, from_flag, phase, flag) = run()
    return {
        "pose": np.asarray(pose),
        "from_flag": np.asarray(from_flag),
        "phase": np.asarray(phase),
        "flag_tick": int(flag[-1]),
        "collisions": int(env.collisions),
    }


def reference_path() -> Path:
    return Path(str(resources.files("wormjax.data").joinpath("mjx_parking_reference.csv")))


def load_reference(path: str | Path | None = None) -> np.ndarray:
    """The reference manoeuvre: poses relative to the flag pose, one per tick from the flag on
    (tick 0 = the flag), shape (ticks, 3) (m, m, rad)."""
    path = Path(path) if path is not None else reference_path()
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return table[:, 1:4].astype(np.float32)


def _write(recording: dict, path: Path) -> int:
    flag = recording["flag_tick"]
    phase = recording["phase"]
    # rows from the flag (tick index flag-1 in the recording: obs after step t is row t-1) until
    # the stop primitive has held for 50 ticks
    start = flag - 1
    stop_rows = np.nonzero(phase >= 6)[0]
    end = int(stop_rows[0]) + 50 if stop_rows.size else len(phase)
    rows = recording["from_flag"][start:end]
    ticks = np.arange(rows.shape[0])
    with open(path, "w", encoding="utf-8") as f:
        f.write("tick,x_from_flag_m,y_from_flag_m,heading_from_flag_rad,primitive\n")
        for t, r, p in zip(ticks, rows, phase[start:end]):
            f.write(f"{t},{r[0]:.6f},{r[1]:.6f},{r[2]:.6f},{int(p)}\n")
    return rows.shape[0]


if __name__ == "__main__":  # pragma: no cover - regenerates the shipped reference
    from wormjax.tasks.parking.env import ParkingConfig, make_task

    task = make_task(ParkingConfig(), reference=np.zeros((1, 3), np.float32))
    rec = record_reference(task)
    n = _write(rec, reference_path())
    final = rec["pose"][-1]
    print(
        f"flag at tick {rec['flag_tick']}, {n} reference ticks, final pose {final.round(4)}, "
        f"collision ticks {rec['collisions']}; wrote {reference_path()}"
    )
