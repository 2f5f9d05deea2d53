"""Throughput of the parking street in MJX: bare physics (``mjx.step`` of each scene's model) vs
the whole closed loop (the scripted controller, the latency queue, the physics, the sensors,
odometry, locator and contact test), env-steps/s at a batch of scenes, measured in one run.
Appends JSON lines to ``benchmarks/results.jsonl``.

    python benchmarks/rover_env_speed.py --batch 4096 16384 --ticks 200
"""

from __future__ import annotations

import argparse
import functools
import json
import time
from pathlib import Path

import jax
from mujoco import mjx

from wormjax.rollout import Simulator, rollout
from wormjax.tasks.evaluation import run_record
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.scripted import scripted_policy
from wormjax.tasks.rover.street import TRAIN_RANGES, draw_scenes, scene_key

OUT = Path(__file__).resolve().parent / "results.jsonl"


def _time(fn, *args, repeats=2):
    out = fn(*args)
    jax.block_until_ready(out)
    t0 = time.perf_counter()
    for _ in range(repeats):
        out = fn(*args)
    jax.block_until_ready(out)
    return (time.perf_counter() - t0) / repeats


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--batch", type=int, nargs="+", default=[4096, 16384])
    p.add_argument("--ticks", type=int, default=200)
    p.add_argument("--out", default=str(OUT))
    args = p.parse_args(argv)
    env = rv.make_env(TRAIN_RANGES)
    policy = scripted_policy()
    sim = Simulator(reset=None, step=functools.partial(rv.step, env))
    for batch in args.batch:
        scenes = draw_scenes(scene_key(0, "train"), batch, TRAIN_RANGES, rv.CTRL_DT_S)
        states = jax.jit(jax.vmap(functools.partial(rv.reset, env)))(scenes)

        @jax.jit
        def bare(states):
            def one(s):
                model = rv.scene_model(env, s.scene)
                d = s.data.replace(ctrl=s.data.ctrl + 1.0)
                return jax.lax.fori_loop(0, args.ticks, lambda _, d: mjx.step(model, d), d).qpos

            return jax.vmap(one)(states)

        @jax.jit
        def closed(states):
            return jax.vmap(lambda s: rollout(sim, policy, s, args.ticks).state.pose)(states)

        t_bare = _time(bare, states)
        t_closed = _time(closed, states)
        steps = batch * args.ticks
        rec = {
            "benchmark": "rover_env_speed",
            "command": f"python benchmarks/rover_env_speed.py --batch {batch} --ticks {args.ticks}",
            "batch": batch,
            "ticks": args.ticks,
            "bare_env_steps_per_s": steps / t_bare,
            "closed_loop_env_steps_per_s": steps / t_closed,
            "closed_over_bare": t_bare / t_closed,
            "physics_steps_per_env_step": 1,
            **run_record(),
        }
        print(json.dumps(rec), flush=True)
        if args.out:
            with open(args.out, "a") as f:
                f.write(json.dumps(rec) + "\n")


if __name__ == "__main__":
    main()
