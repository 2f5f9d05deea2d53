"""Closed-loop throughput in MJX: a controller + its MJX environment against bare MJX.

Both sides run the same model, the same batch and the same number of control ticks (one tick = the
model's physics substeps at the 10 ms control period) in one ``lax.scan`` under ``jit``, vmapped over
the batch:

* ``bare_mjx``: ``mjx.step`` with a constant control, nothing else;
* ``closed_loop``: ``--robot rover``: the parking controller (LTC network, sensor and motor maps)
  and the street's step (latency queue, physics, range sensors, odometry, spot locator, contact
  test); ``--robot arm``: the pick-and-place controller and the arm's step (grip-point IK,
  physics, contacts, observations, trajectory cost).

Prints a table and appends JSON lines (``impl``, ``batch``, ``env_steps_per_s``, ...) to
``benchmarks/results.jsonl``; with ``--json`` prints only the JSON lines. An env-step is one control
tick of one environment.

Usage: python benchmarks/mjx_closed_loop.py --robot rover|arm --batch 1024 4096 16384 [--ticks 200]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
from mujoco import mjx
from timing import best_of

from wormjax.tasks.rover.street import TRAIN_RANGES, draw_scenes, scene_key


def _measure(robot: str, batch: int, ticks: int, repeats: int, substeps: int, inputs, fns):
    """Time ``fns`` (``(impl, jitted fn of the batched inputs)``, bare first): best of ``repeats``."""
    rows = []
    device = jax.devices()[0]
    for impl, fn in fns:
        run = lambda f=fn: jax.block_until_ready(f(inputs))  # noqa: E731
        _, compile_s, best = best_of(run, repeats)
        print(
            f"  {robot} batch {batch} {impl}: first call {compile_s:.1f} s, best {best:.3f} s",
            file=sys.stderr,
            flush=True,
        )
        rows.append(
            {
                "benchmark": "mjx_closed_loop",
                "robot": robot,
                "impl": impl,
                "batch": batch,
                "ticks": ticks,
                "substeps": substeps,
                "env_steps_per_s": batch * ticks / best,
                "seconds": best,
                "first_call_s": compile_s,
                "device": f"{device.platform}:{getattr(device, 'device_kind', '')}",
                "jax": jax.__version__,
            }
        )
    by_impl = {r["impl"]: r for r in rows}
    for row in rows[1:]:
        row["ratio_to_bare"] = row["env_steps_per_s"] / rows[0]["env_steps_per_s"]
        if "bare_replay" in by_impl and row["impl"] != "bare_replay":
            row["ratio_to_replay"] = (
                row["env_steps_per_s"] / by_impl["bare_replay"]["env_steps_per_s"]
            )
    return rows


def _bare(start, substeps: int, ticks: int, ctrl):
    """Bare MJX: ``substeps`` ``mjx.step`` a tick at the control ``ctrl``, vmapped over the inputs;
    ``start(input)`` gives the (model, data) to step. ``ctrl`` is one constant control, or a
    function of the input giving the controls of every tick, shape (ticks, nu), replayed in order."""

    @jax.jit
    def run(inputs):
        def one(x):
            model, data = start(x)

            def tick(d, u):
                d = d.replace(ctrl=u)
                return jax.lax.fori_loop(0, substeps, lambda _, x: mjx.step(model, x), d), None

            if callable(ctrl):
                data, _ = jax.lax.scan(tick, data, ctrl(x))
            else:
                data, _ = jax.lax.scan(lambda d, _: tick(d, ctrl), data, None, length=ticks)
            return data.qpos[0]

        return jax.vmap(one)(inputs)

    return run


def rover_loops(batch: int, ticks: int):
    """``(substeps, inputs, [(impl, jitted fn)])`` of the rover: bare MJX (each scene's model, a
    constant forward command) and the closed loop (the parking controller's LTC network and the
    street's step: latency queue, physics, range sensors, odometry, spot locator, contact test)."""
    import functools

    from wormjax.rollout import Simulator, rollout
    from wormjax.tasks.rover import env as rv
    from wormjax.tasks.rover import robot
    from wormjax.tasks.rover.task import RoverParkingTask

    task = RoverParkingTask.build(scenes=1)
    env, policy = task.env, task.policy(task.initial_vector())
    scenes = draw_scenes(scene_key(0, "train"), batch, TRAIN_RANGES, rv.CTRL_DT_S)
    states = jax.jit(jax.vmap(functools.partial(rv.reset, env)))(scenes)
    sim = Simulator(reset=None, step=functools.partial(rv.step, env))

    @jax.jit
    def run_closed(states):
        return jax.vmap(lambda s: rollout(sim, policy, s, ticks).state.pose)(states)

    ctrl = jnp.asarray(robot.wheel_speeds(0.3, 0.0), jnp.float32)
    run_bare = _bare(lambda s: (rv.scene_model(env, s.scene), s.data), 1, ticks, ctrl)
    return 1, states, [("bare_mjx", run_bare), ("closed_loop", run_closed)]


def _rover(batch: int, ticks: int, repeats: int) -> list[dict]:
    return _measure("rover", batch, ticks, repeats, *rover_loops(batch, ticks))


def arm_loops(batch: int, ticks: int, split: bool = False):
    """``(substeps, inputs, [(impl, jitted fn)])`` of the arm: the 72-neuron joint-space
    pick-and-place controller (the design's weights) + the MJX arm (contacts, observations, cost)
    against bare MJX, each scene its own model (mass, friction).

    Two bare baselines: ``bare_mjx`` holds the start pose (the arm still, the cube on the table),
    ``bare_replay`` replays the actuator targets the closed loop produced in each scene (recorded in
    an untimed call), so the physics does the same work (the same motion, the same contacts) with
    no controller and no environment code. With ``split`` also ``env_only``: the arm's step at a
    constant (zero) command, no controller."""
    import functools

    from wormjax.controllers.base import circuit_policy
    from wormjax.rollout import Simulator, rollout
    from wormjax.tasks.arm import env as E
    from wormjax.tasks.arm.scenes import draw_scenes, scene_key
    from wormjax.tasks.arm.task import MjxArmTask

    task = MjxArmTask.build(stage="mjx", scenes=1)
    env = task.env
    policy = circuit_policy(task.controller, task.params_of(task.initial_vector()))
    sim = Simulator(reset=None, step=functools.partial(E.step, env))
    scenes = draw_scenes(scene_key(0, "train"), batch, env.ranges)

    def closed(scene, record: bool):
        keep = (lambda s, c, o, a: s.target) if record else None
        return rollout(sim, policy, E.reset(env, scene), ticks, record=keep)

    targets = jax.jit(jax.vmap(lambda s: closed(s, True).record))(scenes)
    inputs = (scenes, jax.block_until_ready(targets).astype(jnp.float32))

    @jax.jit
    def run_closed(inputs):
        return jax.vmap(lambda s: closed(s, False).state.cost)(inputs[0])

    # Every side resets inside its jit (one forward pass each, not a tick).
    def start(x):
        return E.scene_model(env, x[0]), E.reset(env, x[0]).data

    first = jax.tree.map(lambda a: a[0], scenes)
    ctrl = E.reset(env, first).target.astype(jnp.float32)
    fns = [
        ("bare_mjx", _bare(start, env.substeps, ticks, ctrl)),
        ("bare_replay", _bare(start, env.substeps, ticks, lambda x: x[1])),
        ("closed_loop", run_closed),
    ]
    if split:
        zero = jnp.zeros(E.ACTION_SIZE, jnp.float32)

        @jax.jit
        def run_env(inputs):
            def one(scene):
                tick = lambda s, _: (E.step(env, s, zero), None)  # noqa: E731
                return jax.lax.scan(tick, E.reset(env, scene), None, length=ticks)[0].cost

            return jax.vmap(one)(inputs[0])

        fns.insert(1, ("env_only", run_env))
    return env.substeps, inputs, fns


def _arm(batch: int, ticks: int, repeats: int, split: bool = False) -> list[dict]:
    return _measure("arm", batch, ticks, repeats, *arm_loops(batch, ticks, split))


ROBOTS = {"rover": _rover, "arm": _arm}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", choices=tuple(ROBOTS), default="rover")
    parser.add_argument("--batch", type=int, nargs="+", default=[64])
    parser.add_argument("--ticks", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", action="store_true", help="print only JSON lines")
    parser.add_argument(
        "--split", action="store_true", help="arm: also time the environment alone (env_only)"
    )
    parser.add_argument("--out", default=str(Path(__file__).with_name("results.jsonl")))
    args = parser.parse_args()
    rows = []
    for b in args.batch:
        kw = {"split": True} if args.split else {}
        new = ROBOTS[args.robot](b, args.ticks, args.repeats, **kw)
        rows += new
        with open(args.out, "a", encoding="utf-8") as f:  # each batch as it ends
            for r in new:
                f.write(json.dumps(r) + "\n")
        if not args.json:
            bare = new[0]
            others = ", ".join(
                f"{r['impl']} {r['env_steps_per_s']:.4g} ({r['ratio_to_bare']:.1%} of bare"
                + (f", {r['ratio_to_replay']:.1%} of replay" if "ratio_to_replay" in r else "")
                + f", first call {r['first_call_s']:.1f} s)"
                for r in new[1:]
            )
            print(
                f"batch {b:>6}: bare MJX {bare['env_steps_per_s']:.4g} env-steps/s (first call "
                f"{bare['first_call_s']:.1f} s), {others}; {bare['device']}",
                flush=True,
            )
    if args.json:
        for r in rows:
            print(json.dumps(r))


if __name__ == "__main__":
    main()
