"""Evaluations to a target cost in the legacy parking experiment, many seeds at once (a tuning tool).

Each variant (a set of ``--set``-style overrides of ``experiments/legacy_parking.toml``, or of
``--config``) runs the
config's optimiser stages (memetic or ``evosax.<Strategy>``, or a ``+``-joined chain of them: as in the
runner, each stage after the first starts from the best vector so far, its key split off the driver
key, once the stage before has run its budget of rounds, ``memetic.max_rounds`` or
``evosax.max_rounds``; the last stage runs on) for every seed; all seeds, and all
variants that share the optimiser's static structure (differing only in its hyper-parameters, e.g.
``memetic.step_size``), run in one vmapped, jitted computation, from the start state the experiment runner would make for that seed and
with the runner's key for every round (``experiment.seed=S`` of ``wormjax run`` draws the same
numbers; the float results may differ in the last bits from a run's, since the particles of all the
seeds are evaluated together). The measure is load-independent: the evaluations spent until the
best cost first reached the target, at round granularity:

* ``evals_to_target``: the optimiser's evaluation count after the round whose best first reached the
  target (what ``benchmarks/legacy_parking.py`` reads from ``metrics.jsonl``), and
* ``evals_to_target_min``: the count before that round (a lower bound: the target was met by an
  evaluation of that round).

Runs until every seed has reached the target or spent ``--max-evals`` evaluations. Prints a line a
seed and a summary a variant; appends one JSON line a variant (``bench: legacy_parking_evals``) with
the device, versions, command and commit (``--out``, default ``benchmarks/results.jsonl``).

Usage: python benchmarks/legacy_parking_evals.py [--config experiments/legacy_parking.toml]
       --seeds 0 1 2 3 4 5 6 7 8 9 [--max-evals 500000]
       [--variant "name=memetic.pop_size=128,memetic.local_steps=20" ...] [--set key=value ...]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.experiments.config import load_config
from wormjax.experiments.runner import _root_keys, _stage, _start_state, build_task
from wormjax.optim.registry import stage_names

sys.path.insert(0, str(Path(__file__).parent))
from records import append_record, provenance  # noqa: E402

CONFIG = Path(__file__).parent.parent / "experiments" / "legacy_parking.toml"


def finite_or_none(x) -> float | None:
    """``x`` as a float, or None where it is not finite (a missed seed; JSON has no infinity)."""
    return float(x) if np.isfinite(x) else None


def _stages_of(overrides: list[str], task=None, path: Path = CONFIG):
    """``(config, task, stages)`` of one variant of the config at ``path`` (every stage of its
    ``optimizer.name``)."""
    config = load_config(path, overrides)
    task = task if task is not None else build_task(config)
    return config, task, [_stage(name, task, config) for name in stage_names(config.optimizer.name)]


def _group_key(config, stages) -> tuple:
    """Variants of one group share their compiled steps: the optimisers, their static parts and
    every stage's budget but the last's."""
    key = []
    for k, stage in enumerate(stages):
        name = stage.optimizer.name
        static = config.memetic.structure() if name == "memetic" else config.evosax
        key.append((name, static, stage.budget if k < len(stages) - 1 else None))
    return tuple(key)


def run_group(
    variants: list[tuple[str, list[str]]],
    seeds: list[int],
    target: float,
    max_evals: int,
    chunk_evals: int,
    task=None,
    path: Path = CONFIG,
) -> list[dict]:
    """Every seed of every variant of one group (one static structure; their hyper-parameters may
    differ), all in one vmapped computation: one ``{per_seed: [...], median, ...}`` a variant
    (evaluations; see the module docstring)."""
    starts, drivers, hypers = [], [], []
    for _, overrides in variants:
        for seed in seeds:
            cfg, task, stages = _stages_of(overrides + [f"experiment.seed={seed}"], task, path)
            key_start, key_run = _root_keys(cfg)
            starts.append(_start_state(stages[0].optimizer, task, cfg, key_start))
            drivers.append(key_run)
            hypers.append([stage.optimizer.default_hyper for stage in stages])

    def stack(*xs):
        return jnp.stack([jnp.asarray(x) for x in xs])

    state = jax.tree.map(stack, *starts)
    keys = jnp.stack(drivers)
    n = len(starts)
    hit = np.full(n, -1, np.int64)
    hit_min = np.full(n, -1, np.int64)
    best_hist, evals_hist = [], []
    offset = jnp.zeros((n,), jnp.int32)  # the evaluations of the stages before
    compile_s, search_s, evals_round = 0.0, 0.0, None
    for k, stage in enumerate(stages):
        optimizer = stage.optimizer
        hyper = jax.tree.map(stack, *[h[k] for h in hypers])
        last = k == len(stages) - 1
        if k:  # as the runner: the stage starts from the best so far, its key split off the driver
            previous = stages[k - 1].optimizer
            offset = evals_hist[-1][-1]
            split = jax.vmap(jax.random.split)(keys)
            keys, key_init = split[:, 0], split[:, 1]
            best_x = jax.vmap(lambda s, p=previous: p.best(s)[0])(state)
            state = jax.vmap(optimizer.init)(key_init, best_x, hyper)
        step = jax.vmap(stage.step)
        counts = jax.vmap(optimizer.counts)

        def one_round(carry, _, step=step, counts=counts, hyper=hyper, offset=offset):
            state, keys = carry
            split = jax.vmap(jax.random.split)(keys)
            state, metrics = step(split[:, 1], state, hyper)
            evals = counts(state)["evaluations"] + offset
            return (state, split[:, 0]), (metrics["best_cost"], evals)

        t0 = time.perf_counter()
        (state, keys), (best1, evals1) = jax.jit(lambda c, f=one_round: f(c, None))((state, keys))
        jax.block_until_ready(best1)
        compile_s += time.perf_counter() - t0
        stage_round = int(np.asarray(evals1)[0] - np.asarray(offset)[0])
        evals_round = evals_round or stage_round
        chunk = max(1, chunk_evals // stage_round)
        if not last:
            chunk = min(chunk, stage.budget - 1) or 1
        run_chunk = jax.jit(lambda c, f=one_round, m=chunk: jax.lax.scan(f, c, None, length=m))
        best_hist.append(np.asarray(best1)[None])
        evals_hist.append(np.asarray(evals1)[None])
        rounds = 1
        t_search = time.perf_counter()
        while True:
            best_all = np.concatenate(best_hist)
            evals_all = np.concatenate(evals_hist)
            for i in range(n):
                if hit[i] < 0:
                    rows = np.nonzero(best_all[:, i] <= target)[0]
                    if rows.size:
                        r = rows[0]
                        hit[i] = evals_all[r, i]
                        hit_min[i] = evals_all[r - 1, i] if r else 0
            per_variant = hit.reshape(len(variants), len(seeds)) >= 0
            print(
                f"  {optimizer.name}: {int(evals_all[-1].min())} evaluations a run; at the "
                "target: "
                + ", ".join(
                    f"{name} {h.sum()}/{h.size}" for (name, _), h in zip(variants, per_variant)
                ),
                file=sys.stderr,
                flush=True,
            )
            if (hit >= 0).all() or evals_all[-1].min() >= max_evals:
                break
            if not last and rounds >= stage.budget:
                break
            if not last and rounds + chunk > stage.budget:  # the stage's last rounds, exactly
                run_chunk = jax.jit(
                    lambda c, f=one_round, m=stage.budget - rounds: jax.lax.scan(
                        f, c, None, length=m
                    )
                )
            (state, keys), (b, e) = run_chunk((state, keys))
            rounds += b.shape[0]
            best_hist.append(np.asarray(b))
            evals_hist.append(np.asarray(e))
        search_s += time.perf_counter() - t_search
        if (hit >= 0).all() or evals_all[-1].min() >= max_evals:
            break
    rate = float(evals_all[-1].sum()) / search_s if search_s > 0 else None
    results = []
    for v in range(len(variants)):
        per_seed = []
        for j, seed in enumerate(seeds):
            i = v * len(seeds) + j
            per_seed.append(
                {
                    "seed": seed,
                    "evals_to_target": int(hit[i]) if hit[i] >= 0 else None,
                    "evals_to_target_min": int(hit_min[i]) if hit[i] >= 0 else None,
                    "best_at_end": float(best_all[:, i].min()),
                    "evals_at_end": int(evals_all[-1, i]),
                }
            )
        found = [p["evals_to_target"] for p in per_seed]
        padded = [f if f is not None else np.inf for f in found]
        results.append(
            {
                "per_seed": per_seed,
                "median_evals_to_target": finite_or_none(np.median(padded)),
                "max_evals_to_target": finite_or_none(np.max(padded)),
                "missed": sum(f is None for f in found),
                "evals_per_round": evals_round,
                "compile_s": compile_s,
                "search_s": search_s,
                "runs_together": n,
                "evals_per_s_all_runs": rate,
            }
        )
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=CONFIG, help="the experiment config")
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(10)))
    parser.add_argument("--max-evals", type=int, default=500_000)
    parser.add_argument("--target", type=float, default=0.0845)
    parser.add_argument("--set", action="append", default=[], help="overrides of every variant")
    parser.add_argument(
        "--variant",
        action="append",
        default=[],
        help='"name=key=value,key=value" (comma-separated overrides); default: the config as is',
    )
    parser.add_argument(
        "--chunk-evals", type=int, default=50_000, help="evaluations a seed between host checks"
    )
    parser.add_argument("--out", default=str(Path(__file__).with_name("results.jsonl")))
    parser.add_argument("--label", default="")
    args = parser.parse_args()
    env = provenance(("jax", "jaxlib", "numpy", "evosax"))
    print(f"legacy parking, evaluations to {args.target}, {env}", flush=True)
    groups: dict[tuple, list[tuple[str, list[str]]]] = {}
    task = None
    for spec in args.variant or ["config="]:
        name, _, rest = spec.partition("=")
        overrides = args.set + [s for s in rest.split(",") if s]
        config, task, stages = _stages_of(overrides, task, args.config)
        groups.setdefault(_group_key(config, stages), []).append((name, overrides))
    for variants in groups.values():
        found_all = run_group(
            variants, args.seeds, args.target, args.max_evals, args.chunk_evals, task, args.config
        )
        for (name, overrides), found in zip(variants, found_all):
            cells = " ".join(
                f"{p['seed']}:{p['evals_to_target'] or '-'}" for p in found["per_seed"]
            )
            print(
                f"{name}: median {found['median_evals_to_target']} max "
                f"{found['max_evals_to_target']} missed {found['missed']} "
                f"(round {found['evals_per_round']} evals, compile {found['compile_s']:.1f} s, "
                f"search {found['search_s']:.1f} s, {found['runs_together']} runs together) | "
                f"{cells}",
                flush=True,
            )
            append_record(
                args.out,
                {
                    "bench": "legacy_parking_evals",
                    "variant": name,
                    "overrides": overrides,
                    "target": args.target,
                    "max_evals": args.max_evals,
                    **found,
                    **env,
                    "label": args.label,
                },
            )


if __name__ == "__main__":
    main()
