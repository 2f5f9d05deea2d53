"""The memetic search against evosax strategies on the legacy parking cost, same evaluation budget.

Every method starts from the same random weights (uniform in [0, 2], the authors' bounds), proposes
populations of the same size, and is scored by the same batched closed-loop cost; proposals are
clipped to [0, 2]. Printed per method: best cost after the budget, evaluations and seconds to reach
cost 0.2 and the target, and evaluations per second. Needs the ``bench`` extra (evosax).

Usage: python benchmarks/search_vs_evosax.py [--budget 100000] [--pop 256] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import optax

from wormjax.experiments.config import load_config
from wormjax.experiments.runner import _initial_state, build_task
from wormjax.optim import memetic

CONFIG = Path(__file__).parent.parent / "experiments" / "legacy_parking.toml"


def run_memetic(task, cfg, budget):
    mc = cfg.memetic.optimizer_config()
    state = _initial_state(task, cfg)
    step = jax.jit(lambda s: memetic.run_round(s, task.population_cost, mc)).lower(state).compile()
    t0, trace = time.perf_counter(), []
    while int(state.n_evaluations) < budget:
        state = step(state)
        trace.append((int(state.n_evaluations), time.perf_counter() - t0, float(state.best_cost)))
    return trace


def run_evosax(name, task, cfg, budget, pop):
    from evosax.algorithms import CMA_ES, Open_ES, SimpleGA

    key = jax.random.key(cfg.experiment.seed)
    key_init, key = jax.random.split(key)
    x0 = jax.random.uniform(key_init, (task.dim,), minval=0.0, maxval=2.0)
    if name == "CMA_ES":
        es = CMA_ES(pop, x0)
        params = es.default_params.replace(std_init=0.5)
        state = es.init(key, x0, params)
    elif name == "Open_ES":
        es = Open_ES(pop, x0, optimizer=optax.adam(0.05), std_schedule=optax.constant_schedule(0.1))
        params = es.default_params
        state = es.init(key, x0, params)
    else:
        es = SimpleGA(pop, x0, std_schedule=optax.constant_schedule(0.1))
        params = es.default_params
        population = jax.random.uniform(key_init, (pop, task.dim), minval=0.0, maxval=2.0)
        state = es.init(key, population, task.population_cost(population), params)

    @jax.jit
    def generation(state, key):
        k1, k2 = jax.random.split(key)
        xs, state = es.ask(k1, state, params)
        xs = jnp.clip(xs, 0.0, 2.0)
        f = task.population_cost(xs)
        f = jnp.where(jnp.isfinite(f), f, 1e6)
        state, _ = es.tell(k2, xs, f, state, params)
        return state, f.min()

    state, _ = generation(state, key)  # compile
    t0, trace, evals, best = time.perf_counter(), [], 0, np.inf
    while evals < budget:
        key, k = jax.random.split(key)
        state, fmin = generation(state, k)
        evals += pop
        best = min(best, float(fmin))
        trace.append((evals, time.perf_counter() - t0, best))
    return trace


def first(trace, level):
    for evals, seconds, best in trace:
        if best <= level:
            return evals, seconds
    return None, None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=100_000)
    parser.add_argument("--pop", type=int, default=256)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--methods", nargs="+", default=["memetic", "CMA_ES", "Open_ES", "SimpleGA"]
    )
    parser.add_argument("--out", default=str(Path(__file__).with_name("results.jsonl")))
    args = parser.parse_args()
    cfg = load_config(CONFIG, [f"memetic.pop_size={args.pop}", f"experiment.seed={args.seed}"])
    task = build_task(cfg)
    device = jax.devices()[0]
    machine = f"{device.platform}:{getattr(device, 'device_kind', '')}, jax {jax.__version__}"
    print(
        f"legacy parking, budget {args.budget} evaluations, population {args.pop}, seed {args.seed}, {machine}"
    )
    print(
        f"{'method':<9} {'best':>8} {'evals->0.2':>10} {'s->0.2':>7} {'evals->0.0845':>13} {'s->0.0845':>9} {'evals/s':>8}"
    )
    with open(args.out, "a") as out:
        for name in args.methods:
            trace = (
                run_memetic(task, cfg, args.budget)
                if name == "memetic"
                else run_evosax(name, task, cfg, args.budget, args.pop)
            )
            e02, s02 = first(trace, 0.2)
            et, st = first(trace, 0.0845)
            evals, seconds, best = trace[-1]
            fmt = lambda v, f: "-" if v is None else format(v, f)  # noqa: E731
            print(
                f"{name:<9} {best:>8.4f} {fmt(e02, 'd'):>10} {fmt(s02, '.1f'):>7} {fmt(et, 'd'):>13} "
                f"{fmt(st, '.1f'):>9} {evals / seconds:>8.0f}",
                flush=True,
            )
            out.write(
                json.dumps(
                    {
                        "bench": "search_vs_evosax",
                        "method": name,
                        "best": best,
                        "evals_to_0.2": e02,
                        "s_to_0.2": s02,
                        "evals_to_target": et,
                        "s_to_target": st,
                        "evals": evals,
                        "seconds": seconds,
                        "pop": args.pop,
                        "seed": args.seed,
                        "machine": machine,
                    }
                )
                + "\n"
            )


if __name__ == "__main__":
    main()
