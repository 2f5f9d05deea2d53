"""Where a memetic round of the MJX rover task spends its time (issue 20, item 3).

One round of ``experiments/mjx_parking.toml``'s search (the memetic round: score, ``--local-steps``
hill-climbing steps, selection and resampling) on ``--pop`` particles x ``--scenes`` parking
training scenes of ``--ticks`` control ticks, and its parts, each a jitted call timed apart (best
of ``--repeats`` after the compiling call, ``timing.best_of``):

* ``round``: :func:`wormjax.optim.memetic.run_round` with the task's population cost;
* ``evaluation``: the population cost alone (``RoverParkingTask.population_cost``), which a round
  calls ``1 + local_steps`` times;
* ``physics``: bare ``mjx.step`` of every (particle, scene) for the same ticks, replaying the wheel
  commands the closed loop produced (recorded in an untimed call), each scene its own model: the
  same simulation with no controller and no street code;
* ``env``: the street's whole step (latency queue, physics, range sensors, odometry, spot locator,
  contact test) replaying the closed loop's actions, no controller;
* ``controller``: the LTC controller alone (sensor map, network, motor map) on the observations
  the closed loop saw.

Shares of the evaluation: ``physics`` / ``evaluation``; ``sensors`` (the street's own code) =
(``env`` - ``physics``) / ``evaluation``; ``controller`` / ``evaluation``; the rest (the coupling of
the two in one scan) what is left. ``selection`` = 1 - (1 + local_steps) x ``evaluation`` /
``round``, the round's share outside its evaluations. Prints one table and appends one JSON line
(``benchmark: "mjx_round_split"``, the times, shares, device, versions) to ``--out``.

    python benchmarks/mjx_round_split.py --pop 4096 --scenes 16 --ticks 2000 --repeats 2
    python benchmarks/mjx_round_split.py --pop 8 --scenes 2 --ticks 50 --repeats 1   # a CPU check
"""

from __future__ import annotations

import argparse
import functools
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from mujoco import mjx
from records import ROOT, append_record, positive_int
from timing import best_of

from wormjax.experiments.config import load_config
from wormjax.optim import memetic
from wormjax.rollout import Simulator, rollout
from wormjax.tasks.evaluation import run_record
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.task import RoverParkingTask

OUT = ROOT / "benchmarks" / "results.jsonl"
CONFIG = ROOT / "experiments" / "mjx_parking.toml"


def _flat(pop: jax.Array, scenes):
    """Every (particle, scene) pair as one batch: vectors (P * S, dim), scenes (P * S, ...)."""
    p, s = pop.shape[0], jax.tree.leaves(scenes)[0].shape[0]
    xs = jnp.repeat(pop, s, axis=0)
    tiled = jax.tree.map(lambda a: jnp.tile(a, (p,) + (1,) * (a.ndim - 1)), scenes)
    return xs, tiled


def split_calls(task: RoverParkingTask, pop: jax.Array, local_steps: int, seed: int = 0):
    """``[(name, call of no argument)]`` of the round and its parts (module docstring), each a
    jitted function of inputs prepared here (the replays' recorded closed loop among them). The
    round is :data:`CONFIG`'s ``[memetic]`` search with this population size and ``local_steps``."""
    env, ticks = task.env, task.ticks
    sim = Simulator(reset=None, step=functools.partial(rv.step, env))
    xs, scenes = _flat(pop, task.scenes)

    @jax.jit
    def record(xs, scenes):
        def one(x, scene):
            keep = lambda s, c, o, a: (o, a, s.data.ctrl)  # noqa: E731
            return rollout(sim, task.policy(x), rv.reset(env, scene), ticks, record=keep).record

        return jax.vmap(one)(xs, scenes)

    obs, actions, ctrls = jax.block_until_ready(record(xs, scenes))

    sets = [f"memetic.pop_size={pop.shape[0]}", f"memetic.local_steps={local_steps}"]
    search = load_config(CONFIG, sets).memetic
    structure, params = search.structure(), search.params()
    state = memetic.init_from_population(jax.random.key(seed), pop, structure, params)

    round_fn = jax.jit(lambda st: memetic.run_round(st, task.population_cost, structure, params))
    evaluation = jax.jit(task.population_cost)

    @jax.jit
    def physics(scenes, ctrls):
        def one(scene, ctrl):
            model, data = rv.scene_model(env, scene), rv.reset(env, scene).data

            def tick(d, u):
                return mjx.step(model, d.replace(ctrl=u.astype(d.ctrl.dtype))), None

            return jax.lax.scan(tick, data, ctrl)[0].qpos

        return jax.vmap(one)(scenes, ctrls)

    @jax.jit
    def street(scenes, actions):
        def one(scene, action):
            tick = lambda s, a: (rv.step(env, s, a), None)  # noqa: E731
            return jax.lax.scan(tick, rv.reset(env, scene), action)[0].pose

        return jax.vmap(one)(scenes, actions)

    @jax.jit
    def controller(xs, obs):
        def one(x, o):
            policy = task.policy(x)
            return jax.lax.scan(lambda c, ob: policy.step(c, ob), policy.init(), o)[1]

        return jax.vmap(one)(xs, obs)

    calls = [
        ("round", lambda: round_fn(state).best_cost),
        ("evaluation", lambda: evaluation(pop)),
        ("physics", lambda: physics(scenes, ctrls)),
        ("env", lambda: street(scenes, actions)),
        ("controller", lambda: controller(xs, obs)),
    ]
    return calls


def shares(times: dict[str, float], local_steps: int) -> dict[str, float]:
    """The evaluation's and the round's split (module docstring) from the parts' seconds."""
    ev = times["evaluation"]
    out = {
        "physics": times["physics"] / ev,
        "sensors": (times["env"] - times["physics"]) / ev,
        "controller": times["controller"] / ev,
    }
    out["rest"] = 1.0 - sum(out.values())
    out["selection_of_round"] = 1.0 - (1 + local_steps) * ev / times["round"]
    return out


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--pop", type=positive_int, default=4096)
    p.add_argument("--scenes", type=positive_int, default=16)
    p.add_argument("--ticks", type=positive_int, default=2000)
    p.add_argument("--local-steps", type=positive_int, default=1)
    p.add_argument("--repeats", type=positive_int, default=2)
    p.add_argument("--seed", type=int, default=0, help="training scenes and population")
    p.add_argument("--params", default=str(ROOT / "experiments/results/mjx_parking/best.npy"))
    p.add_argument("--out", default=str(OUT))
    args = p.parse_args(argv)
    task = RoverParkingTask.build(scenes=args.scenes, seed=args.seed, ticks=args.ticks)
    x0 = jnp.asarray(np.load(args.params), task.dtype)
    noise = jax.random.uniform(
        jax.random.key(args.seed), (args.pop, task.dim), task.dtype, -0.02, 0.02
    )
    pop = jnp.clip(x0[None] * (1.0 + noise), 0.0, 2.0)
    times, first = {}, {}
    for name, call in split_calls(task, pop, args.local_steps, args.seed):
        _, first[name], times[name] = best_of(
            lambda c=call: jax.block_until_ready(c()), args.repeats
        )
        print(
            f"  {name}: first call {first[name]:.1f} s, best {times[name]:.3f} s",
            file=sys.stderr,
            flush=True,
        )
    split = shares(times, args.local_steps)
    device = jax.devices()[0]
    for k, v in split.items():
        print(f"{k:>20}: {100 * v:5.1f} %")
    result = {
        "benchmark": "mjx_round_split",
        "robot": "rover",
        "pop": args.pop,
        "scenes": args.scenes,
        "ticks": args.ticks,
        "local_steps": args.local_steps,
        "seconds": times,
        "first_call_s": first,
        "shares": split,
        "particle_episodes_per_s": args.pop * args.scenes / times["evaluation"],
        "card": getattr(device, "device_kind", device.platform),
        "command": "python benchmarks/mjx_round_split.py "
        + " ".join(argv if argv is not None else sys.argv[1:]),
        **run_record(),
    }
    print(append_record(Path(args.out), result))
    return result


if __name__ == "__main__":
    main()
