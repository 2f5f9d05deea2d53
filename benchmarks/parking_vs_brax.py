"""The memetic search against Brax's ES and ARS on the parking task, at the same number of env steps.

Methods (``--methods``):

* ``memetic``: our memetic search over the parking circuit's 49 weights, through ``wormjax run``
  on ``experiments/mjx_parking_kinematic.toml`` (surrogate) or ``experiments/mjx_parking.toml``
  (MJX), rounds capped by the env-step budget;
* ``es_mlp`` / ``ars_linear``: Brax's ES and ARS with their default policies (ES: a 4 x 32 MLP with
  a tanh-normal action distribution; ARS: a linear map), on :class:`BraxSurrogateParkingEnv` or
  :class:`BraxParkingEnv` (from the flag);
* ``es_circuit`` / ``ars_circuit``: Brax's ES and ARS with the parking circuit as their policy
  (:mod:`wormjax.tasks.parking.brax_policy`).

Every method gets ``--env-steps`` steps of the environment (the circuit under Brax gets its 100
settle ticks per episode on top, as frozen steps that Brax counts: they move nothing). Brax's agents
use their default hyper-parameters apart from the population (``--es-population``,
``--ars-directions``); ``--init stage1`` starts the circuit methods from the shipped stage-1
vector (fine-tuning) instead of random weights.

Each trained policy is saved to ``--out`` (``{env}_{method}.pkl``) and a JSON line (training wall
time, env steps) is printed and appended to ``benchmarks/results.jsonl``.
``--evaluate DIR`` scores every saved policy: the surrogate episode (position / heading error to the
reference's end, cost) and, with ``--scenes N``, MJX episodes from the flag in N scenes drawn from
``--seed`` (success: < 0.10 m, < 10 deg, no collision), one JSON line each. MLPs trained on the
surrogate are not run in MJX (they never saw its LIDAR and pose observations).

Usage:
  python benchmarks/parking_vs_brax.py --env surrogate --env-steps 578000000 --out runs/vs_brax
  python benchmarks/parking_vs_brax.py --env mjx --env-steps 20000000 --init stage1 --out runs/vs_brax
  python benchmarks/parking_vs_brax.py --evaluate runs/vs_brax --scenes 100 --seed 7
"""

from __future__ import annotations

import argparse
import functools
import json
import pickle
import sys
import tempfile
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from wormjax.tasks.parking.brax_env import BraxParkingEnv, BraxSurrogateParkingEnv  # noqa: E402
from wormjax.tasks.parking.brax_policy import (  # noqa: E402
    ars_circuit_factory,
    es_circuit_factory,
    parking_circuit_network,
    wrap_for_parking_circuit,
)
from wormjax.tasks.parking.controller import SETTLE_TICKS, make_controller  # noqa: E402
from wormjax.tasks.parking.env import ParkingConfig, make_task, parked  # noqa: E402
from wormjax.tasks.parking.task import manoeuvre_ticks  # noqa: E402

METHODS = ("memetic", "es_mlp", "ars_linear", "es_circuit", "ars_circuit")
MLPS = ("es_mlp", "ars_linear")
CIRCUITS = ("memetic", "es_circuit", "ars_circuit")
CONFIGS = {
    "surrogate": ROOT / "experiments" / "mjx_parking_kinematic.toml",
    "mjx": ROOT / "experiments" / "mjx_parking.toml",
}
STAGE1 = ROOT / "experiments" / "results" / "mjx_parking" / "best.npy"


def _device() -> str:
    d = jax.devices()[0]
    return f"{d.platform}:{getattr(d, 'device_kind', '')}"


def _base_env(env_kind: str):
    if env_kind == "surrogate":
        return BraxSurrogateParkingEnv()
    return BraxParkingEnv(ParkingConfig(start_at_spot=True))


@functools.cache
def _ticks() -> int:
    return manoeuvre_ticks(make_task(ParkingConfig(start_at_spot=True)))


def _wrapped(base, circuit: bool, controller):
    """(env, settle ticks per episode): ``base`` itself, or wrapped for the circuit as the policy."""
    if circuit:
        return wrap_for_parking_circuit(base, controller), SETTLE_TICKS
    return base, 0


def _init_vector(init: str):
    return None if init == "random" else jnp.asarray(np.load(STAGE1), jnp.float32)


def train_memetic(env_kind, budget, seed, init, pop, local_steps, scenes):
    from wormjax.experiments.config import load_config
    from wormjax.experiments.runner import run_experiment

    ticks = _ticks()
    per_round = pop * (1 + local_steps) * scenes * ticks
    rounds = max(1, budget // per_round)
    sets = [
        f"experiment.seed={seed}",
        "experiment.max_seconds=0",
        f"memetic.pop_size={pop}",
        f"memetic.local_steps={local_steps}",
        f"memetic.max_rounds={rounds}",
        f"memetic.patience={rounds + 1}",
        f"task.scenes={scenes}",
        "output.plots=false",
        "output.progress=false",
        "checkpoint.every_rounds=1000000",
    ]
    sets += (
        ["task.init=random"]
        if init == "random"
        else ["task.init=params", f"task.init_params={STAGE1}"]
    )
    if env_kind == "mjx" and init == "random":
        sets += ["task.init_low=0.0", "task.init_high=2.0"]
    config = load_config(CONFIGS[env_kind], sets)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        result = run_experiment(config, Path(tmp))
        wall = time.perf_counter() - t0
    return {
        "params": np.asarray(result.best_vector),
        "env_steps": int(result.summary["evaluations"]) * scenes * ticks,
        "wall_s": wall,
        "train_cost": float(result.best_cost),
        "settings": {
            "pop_size": pop,
            "local_steps": local_steps,
            "scenes": scenes,
            "rounds": rounds,
        },
    }


def train_brax(env_kind, method, budget, seed, init, es_population, ars_directions, controller):
    from brax.training.agents.ars import train as ars
    from brax.training.agents.es import train as es

    env, warm = _wrapped(_base_env(env_kind), method in CIRCUITS, controller)
    ticks = _ticks()
    episode = ticks + warm
    # the same number of real env steps: the settle ticks come on top
    num_timesteps = int(budget * episode / ticks)
    common = dict(
        num_timesteps=num_timesteps,
        episode_length=episode,
        num_evals=1,  # one evaluation, at the end
        num_eval_envs=16,
        seed=seed,
    )
    agent = method.split("_")[0]
    vector = _init_vector(init)
    if agent == "es":
        extra = {"network_factory": es_circuit_factory(controller, vector)} if warm else {}
        settings = {"population_size": es_population}
        t0 = time.perf_counter()
        _, params, metrics = es.train(env, population_size=es_population, **common, **extra)
    else:
        extra = {"network_factory": ars_circuit_factory(controller, vector)} if warm else {}
        top = max(1, ars_directions // 3)
        settings = {"number_of_directions": ars_directions, "top_directions": top}
        t0 = time.perf_counter()
        _, params, metrics = ars.train(
            env, number_of_directions=ars_directions, top_directions=top, **common, **extra
        )
    wall = time.perf_counter() - t0
    envs_per_epoch = 2 * (es_population if agent == "es" else ars_directions)
    epochs = int(np.ceil(num_timesteps / (envs_per_epoch * episode)))
    return {
        "params": jax.tree.map(np.asarray, params),
        "env_steps": epochs * envs_per_epoch * ticks,
        "wall_s": wall,
        "train_cost": -float(metrics["eval/episode_reward"]),
        "settings": {**settings, "epochs": epochs},
    }


# ---- evaluation ---------------------------------------------------------------------------------
def _policy_fn(method: str, params, controller):
    """A deterministic ``obs -> action`` for a saved policy."""
    if method in CIRCUITS:
        vector = params if method == "memetic" else params[1]
        net = parking_circuit_network(controller)
        return lambda obs: net.apply(None, jnp.asarray(vector, jnp.float32), obs)
    if method == "es_mlp":
        from brax.training.agents.es import networks as es_networks

        net = es_networks.make_es_networks(17, 2)
        policy = es_networks.make_inference_fn(net)(params, deterministic=True)
    else:
        from brax.training.agents.ars import networks as ars_networks

        net = ars_networks.make_policy_network(17, 2)
        policy = ars_networks.make_inference_fn(net)(params)
    return lambda obs: policy(obs, jax.random.key(0))[0]


def evaluate(env_kind: str, method: str, params, controller, scenes: int, seed: int) -> dict:
    base = _base_env(env_kind)
    circuit = method in CIRCUITS
    env, warm = _wrapped(base, circuit, controller)
    policy = _policy_fn(method, params, controller)
    ticks = _ticks() + warm

    @jax.jit
    def run(keys):
        def one(key):
            def tick(s, _):
                return env.step(s, policy(s.obs)), None

            final, _ = jax.lax.scan(tick, env.reset(key), None, length=ticks)
            return final.pipeline_state["env"] if circuit else final.pipeline_state

        return jax.vmap(one)(keys)

    n = 1 if env_kind == "surrogate" else scenes
    t0 = time.perf_counter()
    finals = run(jax.random.split(jax.random.key(seed), n))
    m = {k: np.asarray(v) for k, v in jax.vmap(base.episode_metrics)(finals).items()}
    ok = np.asarray(parked(m))  # the surrogate has no obstacles: no collision test
    collided = m.get("collided", np.zeros_like(ok))
    return {
        "eval_env": env_kind,
        "scenes": n,
        "seed": seed,
        "success_rate": float(ok.mean()),
        "collision_rate": float(np.mean(collided)),
        "mean_position_error_m": float(m["position_error_m"].mean()),
        "mean_heading_error_deg": float(m["heading_error_deg"].mean()),
        "mean_cost": float(m["cost"].mean()),
        "eval_s": round(time.perf_counter() - t0, 1),
    }


def _emit(row: dict, results: Path) -> None:
    line = json.dumps(row)
    print(line, flush=True)
    with results.open("a") as f:
        f.write(line + "\n")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", choices=("surrogate", "mjx"), default="surrogate")
    p.add_argument("--methods", default=",".join(METHODS))
    p.add_argument("--env-steps", type=int, default=578_000_000)
    p.add_argument("--init", choices=("random", "stage1"), default="random")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--es-population", type=int, default=1250)  # Brax defaults to 128
    p.add_argument("--ars-directions", type=int, default=60)  # Brax's default
    p.add_argument("--memetic-pop", type=int, default=256)
    p.add_argument("--memetic-local-steps", type=int, default=10)
    p.add_argument("--memetic-scenes", type=int, default=1)
    p.add_argument("--out", default="runs/vs_brax")
    p.add_argument("--evaluate", metavar="DIR")
    p.add_argument("--scenes", type=int, default=0, help="MJX scenes to evaluate in (0: none)")
    p.add_argument("--results", default=str(ROOT / "benchmarks" / "results.jsonl"))
    args = p.parse_args(argv)
    results = Path(args.results)
    controller = make_controller()
    if args.evaluate:
        for path in sorted(Path(args.evaluate).glob("*.pkl")):
            saved = pickle.loads(path.read_bytes())
            kinds = [("surrogate", 1)] if saved["env"] == "surrogate" else []
            mlp_on_surrogate = saved["env"] == "surrogate" and saved["method"] in MLPS
            if saved["env"] == "mjx" or (args.scenes > 0 and not mlp_on_surrogate):
                kinds.append(("mjx", args.scenes or 100))
            rows = [
                evaluate(kind, saved["method"], saved["params"], controller, n, args.seed)
                for kind, n in kinds
            ]
            for r in rows:
                meta = {
                    k: saved[k] for k in ("env", "method", "init", "env_steps", "wall_s", "device")
                }
                _emit(
                    {"bench": "parking_vs_brax_eval", **meta, **r, "eval_device": _device()},
                    results,
                )
        return 0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for method in args.methods.split(","):
        if method not in METHODS:
            p.error(f"--methods: unknown method {method!r}; known: {', '.join(METHODS)}")
        init = args.init if method in CIRCUITS else "random"
        if method == "memetic":
            r = train_memetic(
                args.env,
                args.env_steps,
                args.seed,
                init,
                args.memetic_pop,
                args.memetic_local_steps,
                args.memetic_scenes,
            )
        else:
            r = train_brax(
                args.env,
                method,
                args.env_steps,
                args.seed,
                init,
                args.es_population,
                args.ars_directions,
                controller,
            )
        saved = {"env": args.env, "method": method, "init": init, "device": _device(), **r}
        (out / f"{args.env}_{method}.pkl").write_bytes(pickle.dumps(saved))
        row = {k: v for k, v in saved.items() if k != "params"}
        row["wall_s"] = round(row["wall_s"], 1)
        _emit(
            {"bench": "parking_vs_brax_train", **row, "budget_env_steps": args.env_steps}, results
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
