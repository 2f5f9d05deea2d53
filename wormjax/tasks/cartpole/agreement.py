"""How closely MuJoCo's C engine follows MJX on the cart-pole: the same controller, the same
held-out start states, both simulators, trajectories compared tick by tick.

``python -m wormjax.tasks.cartpole.agreement --params DIR --scenes 100 --seed S`` prints one JSON
line: per scene, the largest |angle| (rad) and |x| (m) difference between the two simulators'
observations over the whole episode (:data:`~wormjax.tasks.cartpole.env.SUCCESS_TICKS` ticks),
their largest and median values over the scenes, the success rate on each, the scenes whose
``ticks_balanced`` differ, the wall time of each simulator's episodes (s, compilation included),
the device and the package versions. :func:`main` is a command-line edge; the rest is pure.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

import jax
import numpy as np

from wormjax.tasks.base import load_params_vector
from wormjax.tasks.cartpole import env as cp
from wormjax.tasks.cartpole.task import CartpoleTask, closed_loop, run_record

__all__ = ["simulator_agreement", "main"]


def simulator_agreement(task: CartpoleTask, x: Any, scenes: int, seed: int) -> dict[str, Any]:
    """The agreement of the C engine with MJX (module docstring) on ``scenes`` start states drawn
    from ``seed`` (as :meth:`CartpoleTask.evaluate` draws them). JSON-ready."""
    keys = jax.random.split(jax.random.key(seed), scenes)
    params = jax.jit(task._params)(task._vector(x))

    @jax.jit
    def mjx_episodes(keys):
        def one(key):
            start = cp.reset(task.env, key)
            out = closed_loop(
                task.env, task.controller, params, start, cp.SUCCESS_TICKS, record=True
            )
            return out.record["obs"], out.state.ticks_balanced

        return jax.vmap(one)(keys)

    t0 = time.perf_counter()
    mjx_obs, mjx_ticks = jax.block_until_ready(mjx_episodes(keys))
    t1 = time.perf_counter()
    host = task._host_episodes(x, task._start_angles(keys))
    t2 = time.perf_counter()
    diff = np.abs(np.asarray(mjx_obs, np.float64) - np.asarray(host.record["obs"], np.float64))
    d_angle = diff[..., cp.obs_index("angle_rad")].max(axis=1)
    d_x = diff[..., cp.obs_index("x_m")].max(axis=1)
    mjx_ticks, host_ticks = np.asarray(mjx_ticks), np.asarray(host.state.ticks_balanced)
    return {
        "task": "cartpole",
        "check": "simulator_agreement",
        "simulators": ["mjx", "mujoco"],
        "scenes": int(scenes),
        "seed": int(seed),
        "ticks": cp.SUCCESS_TICKS,
        "max_abs_angle_diff_rad": float(d_angle.max()),
        "median_abs_angle_diff_rad": float(np.median(d_angle)),
        "max_abs_x_diff_m": float(d_x.max()),
        "median_abs_x_diff_m": float(np.median(d_x)),
        "per_scene_max_abs_angle_diff_rad": [float(f"{v:.3g}") for v in d_angle],
        "per_scene_max_abs_x_diff_m": [float(f"{v:.3g}") for v in d_x],
        "success_rate_mjx": float((mjx_ticks == cp.SUCCESS_TICKS).mean()),
        "success_rate_mujoco": float((host_ticks == cp.SUCCESS_TICKS).mean()),
        "scenes_ticks_balanced_differ": int((mjx_ticks != host_ticks).sum()),
        "mjx_s": round(t1 - t0, 2),
        "mujoco_s": round(t2 - t1, 2),
        **run_record(),
    }


def main(argv: list[str] | None = None) -> int:
    """``python -m wormjax.tasks.cartpole.agreement`` (module docstring)."""
    p = argparse.ArgumentParser(
        prog="python -m wormjax.tasks.cartpole.agreement", description=__doc__
    )
    p.add_argument("--params", required=True, help="a results folder with best.npy, or a .npy")
    p.add_argument("--scenes", type=int, default=100)
    p.add_argument("--seed", type=int, required=True, help="seed of the held-out start states")
    args = p.parse_args(argv)
    if args.scenes < 1:
        p.error(f"--scenes must be >= 1, got {args.scenes}")
    task = CartpoleTask.build()
    x = load_params_vector(args.params)
    if x.shape != (task.dim,):
        p.error(f"{args.params}: vector of shape {x.shape}; the controller has {task.dim}")
    print(json.dumps(simulator_agreement(task, x, args.scenes, args.seed), separators=(",", ":")))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
