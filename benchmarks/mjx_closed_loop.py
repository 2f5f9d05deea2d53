"""Closed-loop throughput in MJX: the parking controller + the MJX street against bare MJX.

Both sides run the same model, the same batch and the same number of control ticks (one tick = the
model's physics substeps at the 10 ms control period) in one ``lax.scan`` under ``jit``, vmapped over
the batch:

* ``bare_mjx``: ``mjx.step`` with a constant control, nothing else;
* ``closed_loop``: the parking controller (LTC network, sensor and motor maps) and the parking
  environment's step (physics, range sensors, spot filter, Eq. 2 cost, collision test).

Prints a table and appends JSON lines (``impl``, ``batch``, ``env_steps_per_s``, ...) to
``benchmarks/results.jsonl``; with ``--json`` prints only the JSON lines. An env-step is one control
tick of one environment.

Usage: python benchmarks/mjx_closed_loop.py --robot rover --batch 1024 4096 16384 [--ticks 200]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from mujoco import mjx


def _rover(batch: int, ticks: int, repeats: int) -> list[dict]:
    from wormjax.controllers.parking import make_controller
    from wormjax.envs.p3at import wheel_speeds
    from wormjax.envs.parking import ParkingConfig, make_task, reset
    from wormjax.experiments.mjx_parking import closed_loop

    env = make_task(ParkingConfig())
    controller = make_controller()
    params = controller.params
    keys = jax.random.split(jax.random.key(0), batch)
    states = jax.jit(jax.vmap(lambda k: reset(env, k)))(keys)

    @jax.jit
    def run_closed(states):
        final, _ = jax.vmap(lambda s: closed_loop(env, controller, params, s, ticks))(states)
        return final.cost

    ctrl = jnp.asarray(wheel_speeds(0.3, 0.0), jnp.float32)

    @jax.jit
    def run_bare(states):
        def one(state):
            model = env.model.replace(body_pos=state.body_pos)
            data = state.data.replace(ctrl=ctrl)

            def tick(d, _):
                return jax.lax.fori_loop(0, env.substeps, lambda _, x: mjx.step(model, x), d), None

            data, _ = jax.lax.scan(tick, data, None, length=ticks)
            return data.qpos[0]

        return jax.vmap(one)(states)

    rows = []
    device = jax.devices()[0]
    for impl, fn in (("bare_mjx", run_bare), ("closed_loop", run_closed)):
        t0 = time.perf_counter()
        fn(states).block_until_ready()
        compile_s = time.perf_counter() - t0
        best = np.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn(states).block_until_ready()
            best = min(best, time.perf_counter() - t0)
        rows.append(
            {
                "benchmark": "mjx_closed_loop",
                "robot": "rover",
                "impl": impl,
                "batch": batch,
                "ticks": ticks,
                "substeps": env.substeps,
                "env_steps_per_s": batch * ticks / best,
                "seconds": best,
                "first_call_s": compile_s,
                "device": f"{device.platform}:{getattr(device, 'device_kind', '')}",
                "jax": jax.__version__,
            }
        )
    rows[1]["ratio_to_bare"] = rows[1]["env_steps_per_s"] / rows[0]["env_steps_per_s"]
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", choices=("rover",), default="rover")
    parser.add_argument("--batch", type=int, nargs="+", default=[64])
    parser.add_argument("--ticks", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", action="store_true", help="print only JSON lines")
    parser.add_argument("--out", default=str(Path(__file__).with_name("results.jsonl")))
    args = parser.parse_args()
    rows = []
    for b in args.batch:
        rows += _rover(b, args.ticks, args.repeats)
        if not args.json:
            bare, closed = rows[-2], rows[-1]
            print(
                f"batch {b:>6}: bare MJX {bare['env_steps_per_s']:.4g} env-steps/s, closed loop "
                f"{closed['env_steps_per_s']:.4g} ({closed['ratio_to_bare']:.1%} of bare); "
                f"first calls {bare['first_call_s']:.1f} / {closed['first_call_s']:.1f} s, "
                f"{bare['device']}"
            )
    with open(args.out, "a", encoding="utf-8") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")
    if args.json:
        for r in rows:
            print(json.dumps(r))


if __name__ == "__main__":
    main()
