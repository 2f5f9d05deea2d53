"""How far off the cube the arm's gripper may close and still pick it up, on MuJoCo's C engine: the
scripted pick-and-place (:mod:`wormjax.tasks.arm.scripted`) aimed at a point ``d`` from the cube's
centre, along the fingers' closing axis and across it, or above or below it (``height``), or set
down at B that far above the table (``release``: a drop; the cube's frame: the scripted wrist roll
turns the fingers to the cube's yaw), on training-distribution scenes of ``--seed`` sensed exactly
(no bias or noise on the camera's readings, so the offset is the grip's from the true centre). A placement
counts (the environment's ``success``). This measures the tolerance the kinematic surrogate's grasp
region (:data:`wormjax.tasks.arm.surrogate.GRASP_ALONG_M`, ``GRASP_ACROSS_M``) stands for. Appends one JSON line to
``--out``.

    python benchmarks/arm_grasp_tolerance.py --scenes 8 --offsets-mm 0 5 8 10 12 15 20
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import jax.numpy as jnp
import numpy as np
from records import append_record, positive_int

from wormjax.rollout import Policy
from wormjax.tasks.arm import env as E
from wormjax.tasks.arm.episodes import run_episodes
from wormjax.tasks.arm.scenes import TRAIN_RANGES, draw_scenes, scene_key
from wormjax.tasks.arm.scripted import scripted_policy
from wormjax.tasks.evaluation import run_record

OUT = Path(__file__).resolve().parents[1] / "experiments" / "results" / "mjx_arm"
_AT_OBJECT = E.obs_index(("object_x", "object_y"))
_AT_YAW = E.obs_index("object_yaw")
AXES = {"along": 0.0, "across": np.pi / 2, "diagonal": np.pi / 4}
"""Horizontal offset directions in the cube's frame, rad from its x axis."""
HEIGHT = "height"
"""The vertical axis: the grip point at A raised by the offset above the cube's centre (negative:
below it)."""
RELEASE = "release"
"""The drop at B: the fingers open with the cube the offset above its resting height."""


def aimed_off(policy: Policy, offset_m: float, angle_rad: float) -> Policy:
    """``policy`` seeing the cube ``offset_m`` away from where the camera reports it, at
    ``angle_rad`` in the cube's (seen) frame."""

    def step(c, obs):
        a = angle_rad + obs[_AT_YAW]
        shift = offset_m * jnp.stack([jnp.cos(a), jnp.sin(a)])
        return policy.step(c, obs.at[_AT_OBJECT].add(shift))

    return Policy(init=policy.init, step=step)


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", type=positive_int, default=8)
    p.add_argument("--seed", type=int, default=3000, help="a training-stream key, not a test seed")
    p.add_argument("--offsets-mm", type=float, nargs="+", default=[0, 5, 8, 10, 12, 15, 20])
    p.add_argument(
        "--axes", nargs="+", choices=(*AXES, HEIGHT, RELEASE), default=["along", "across"]
    )
    p.add_argument("--out", default=str(OUT / "grasp_tolerance.jsonl"))
    args = p.parse_args(argv)
    exact = dataclasses.replace(
        TRAIN_RANGES, position_bias_m=0.0, position_noise_m=0.0, yaw_bias_rad=0.0, yaw_noise_rad=0.0
    )
    env = E.make_env(ranges=exact)
    scenes = draw_scenes(scene_key(args.seed, "train"), args.scenes, exact)
    t0 = time.perf_counter()
    table = {}
    for axis in args.axes:
        for d in args.offsets_mm:
            if axis == HEIGHT:
                policy = scripted_policy(env.config, grasp_height_m=d / 1000.0)
            elif axis == RELEASE:
                policy = scripted_policy(env.config, release_height_m=d / 1000.0)
            else:
                policy = aimed_off(scripted_policy(env.config), d / 1000.0, AXES[axis])
            m, _ = run_episodes(env, policy, scenes, "mujoco")
            table.setdefault(axis, {})[f"{d:g}"] = round(float(np.mean(m["success"])), 4)
            print(f"{axis:>8} {d:5.1f} mm: placed {int(np.sum(m['success']))}/{args.scenes}",
                  flush=True)  # fmt: skip
    record = {
        "benchmark": "arm_grasp_tolerance",
        "simulator": "mujoco",
        "scenes": args.scenes,
        "sensing": "exact (no bias, no noise)",
        "reference_grasp_below_m": env.config.grasp_below_m,
        "scene_key": f"scene_key({args.seed}, 'train')",
        "success_rate_by_offset_mm": table,
        "seconds": round(time.perf_counter() - t0, 1),
        "command": "python benchmarks/arm_grasp_tolerance.py " + " ".join(argv or sys.argv[1:]),
        **run_record(),
    }
    print(append_record(args.out, record))
    return record


if __name__ == "__main__":
    main()
