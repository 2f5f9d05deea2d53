"""Regenerates the shipped reference manoeuvre (``wormjax/data/mjx_parking_reference.csv``): the
scripted controller of :mod:`wormjax.tasks.parking.reference` driving the MJX street in its default
scene, recorded from the flag on::

    python -m wormjax.tasks.parking.record_reference
"""

from __future__ import annotations

import functools
from pathlib import Path

import jax
import numpy as np

from wormjax.rollout import Policy, Simulator, rollout
from wormjax.tasks.parking.env import ParkingConfig, make_task, obs_index, reset_scene, step
from wormjax.tasks.parking.reference import reference_path, scripted_action, scripted_init

__all__ = ["record_reference"]


def record_reference(task, ticks: int = 2100) -> dict[str, np.ndarray]:
    """Run the scripted controller in the default scene of ``task`` (a
    :class:`~wormjax.tasks.parking.env.ParkingTask` with ``start_at_spot`` off) and return per-tick arrays
    ``pose`` (ticks, 3), ``from_flag`` (ticks, 3), ``phase`` (ticks,), ``flag_tick``, ``collisions``."""
    pose_i = obs_index(("x_m", "y_m", "heading_rad"))
    flag_i = obs_index(("x_from_flag_m", "y_from_flag_m", "heading_from_flag_rad"))
    street = Simulator(reset=None, step=functools.partial(step, task))
    scripted = Policy(init=scripted_init, step=scripted_action)

    def keep(env, sc, obs, action):
        return env.obs[pose_i], env.obs[flag_i], sc["phase"], env.flag_tick

    @jax.jit
    def run():
        out = rollout(street, scripted, reset_scene(task, 0.0, 0.0), ticks, record=keep)
        return out.state, out.record

    env, (pose, from_flag, phase, flag) = run()
    return {
        "pose": np.asarray(pose),
        "from_flag": np.asarray(from_flag),
        "phase": np.asarray(phase),
        "flag_tick": int(flag[-1]),
        "collisions": int(env.collisions),
    }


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
    task = make_task(ParkingConfig(), reference=np.zeros((1, 3), np.float32))
    rec = record_reference(task)
    n = _write(rec, reference_path())
    final = rec["pose"][-1]
    print(
        f"flag at tick {rec['flag_tick']}, {n} reference ticks, final pose {final.round(4)}, "
        f"collision ticks {rec['collisions']}; wrote {reference_path()}"
    )
