"""Brax's ES and ARS on the rover parking task in MJX, beside the memetic search, at a budget of env
steps: their default policies (ES: a 4 x 32 MLP; ARS: linear) and the parking circuit as their
policy (:mod:`wormjax.controllers.brax_policy`, starting from the design's weights or uniform in [0,
2]). Each trained policy is scored on ``--eval-scenes`` test scenes of ``--eval-seed`` in MJX
(success, collisions, errors) and one JSON line (env steps, training wall time, device, versions)
is appended to ``experiments/results/rover_vs_brax/results.jsonl``. Brax's agents cannot resume:
each run is one call. The memetic figure at the same budget is the training run's own record
(``wormjax run experiments/mjx_parking.toml``; env steps = evaluations x scenes x ticks).

    python benchmarks/rover_vs_brax.py --agent es --policy circuit --env-steps 200000000 \\
        --eval-scenes 200 --eval-seed 20261219
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from records import append_record, positive_int

from wormjax.controllers.brax_policy import (
    ars_circuit_factory,
    es_circuit_factory,
    wrap_for_circuit,
)
from wormjax.rollout import Policy
from wormjax.tasks.evaluation import run_record
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.brax_env import BraxRoverEnv, action_from_command, command_from_action
from wormjax.tasks.rover.episodes import EPISODE_TICKS, run_episodes, summary
from wormjax.tasks.rover.street import TEST_RANGES, draw_scenes, scene_key
from wormjax.tasks.rover.task import RoverParkingTask

OUT = Path(__file__).resolve().parents[1] / "experiments" / "results" / "rover_vs_brax"


def train(args, task: RoverParkingTask):
    """Brax's agent on the street: ``(obs -> action policy, train record)``."""
    from brax.training.agents.ars import networks as ars_networks
    from brax.training.agents.ars import train as ars
    from brax.training.agents.es import networks as es_networks
    from brax.training.agents.es import train as es

    base = BraxRoverEnv()
    circuit = args.policy == "circuit"
    env = wrap_for_circuit(base, task.controller) if circuit else base
    init = task.initial_vector() if (circuit and args.init == "design") else None
    fargs = (task.controller, rv.OBS_SIZE, action_from_command, init)
    common = dict(num_timesteps=args.env_steps, episode_length=args.ticks, num_evals=1,
                  num_eval_envs=16, seed=args.seed)  # fmt: skip
    t0 = time.perf_counter()
    if args.agent == "es":
        extra = {"network_factory": es_circuit_factory(*fargs)} if circuit else {}
        _, params, metrics = es.train(env, population_size=args.population, **common, **extra)
    else:
        extra = {"network_factory": ars_circuit_factory(*fargs)} if circuit else {}
        _, params, metrics = ars.train(
            env, number_of_directions=args.population,
            top_directions=max(1, args.population // 3), **common, **extra,
        )  # fmt: skip
    wall = time.perf_counter() - t0
    if circuit:
        vector = jnp.clip(jnp.asarray(params[1], task.dtype), 0.0, 2.0)
        policy = task.policy(vector)
    else:
        if args.agent == "es":
            net = es_networks.make_es_networks(rv.OBS_SIZE, 2)
            act = es_networks.make_inference_fn(net)(params, deterministic=True)
        else:
            net = ars_networks.make_policy_network(rv.OBS_SIZE, 2)
            act = ars_networks.make_inference_fn(net)(params)
        step = lambda c, obs: (c, command_from_action(act(obs, jax.random.key(0))[0]))  # noqa: E731
        policy = Policy(init=lambda: jnp.zeros(()), step=step)
    record = {"wall_s": round(wall, 1),
              "train_return": float(metrics["eval/episode_reward"])}  # fmt: skip
    if circuit:
        record["best_vector"] = np.asarray(vector).round(6).tolist()
    return policy, record


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--agent", choices=("es", "ars"), required=True)
    p.add_argument("--policy", choices=("mlp", "circuit"), default="circuit")
    p.add_argument("--init", choices=("design", "random"), default="design")
    p.add_argument("--env-steps", type=positive_int, required=True)
    p.add_argument("--population", type=positive_int, default=128, help="ES population / ARS dirs")
    p.add_argument("--ticks", type=positive_int, default=EPISODE_TICKS, help="episode length")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--eval-scenes", type=positive_int, default=50)
    p.add_argument("--eval-seed", type=int, required=True)
    p.add_argument("--out", default=str(OUT / "results.jsonl"))
    args = p.parse_args(argv)
    task = RoverParkingTask.build(scenes=1)
    policy, record = train(args, task)
    scenes = draw_scenes(scene_key(args.eval_seed, "test"), args.eval_scenes, TEST_RANGES,
                         rv.CTRL_DT_S)  # fmt: skip
    t0 = time.perf_counter()
    metrics, _ = run_episodes(task.test_env, policy, scenes, "mjx", EPISODE_TICKS)
    result = {
        "benchmark": "rover_vs_brax",
        "agent": args.agent,
        "policy": args.policy,
        "init": args.init if args.policy == "circuit" else None,
        "env_steps": args.env_steps,
        "population": args.population,
        "seed": args.seed,
        "eval_seed": args.eval_seed,
        "split": "test",
        **summary(metrics, TEST_RANGES),
        "eval_s": round(time.perf_counter() - t0, 1),
        **record,
        "command": "python benchmarks/rover_vs_brax.py " + " ".join(argv or sys.argv[1:]),
        **run_record(),
    }
    print(append_record(args.out, result)[:2000])
    return result


if __name__ == "__main__":
    main()
