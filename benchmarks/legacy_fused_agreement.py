"""How closely the fused legacy closed loop (one Pallas kernel) gives the XLA path's costs.

Cases (issue 20's): the authors' ``opt_1.bnn`` and ``npark.bnn`` with their own weights, and
``--batch`` (default 4,096) random particles on the opt_1 topology, every weight and gap-junction
weight uniform in [0, 2] (the legacy search's start, ``--seed``). For each: the largest relative
difference |fused - xla| / |xla| of the Eq. 2 costs
(:func:`wormjax.tasks.legacy_parking.fused.park_fused_costs` against
:func:`wormjax.tasks.legacy_parking.park_rollout`, both float32), the number of particles beyond
1e-5, and the worst particle's two costs.

On a GPU both run compiled; elsewhere the kernel runs through Pallas' interpreter (``--interpret``
forces it on a GPU too). On the CPU, run it as the tests do (``XLA_FLAGS=--xla_cpu_max_isa=AVX``,
no fused multiply-add) to compare like with like; with FMA, XLA fuses the two paths differently.

Usage: python benchmarks/legacy_fused_agreement.py [--batch 4096] [--ticks T] [--interpret]
       [--fast-division] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import jax
import numpy as np

from wormjax.circuit import compile_circuit
from wormjax.data import authors_file, robot_trace_path
from wormjax.io import read_bnn
from wormjax.tasks.legacy_parking import bind_park, park_rollout, park_schedule, read_trace
from wormjax.tasks.legacy_parking.fused import park_fused_costs

LIMIT = 1e-5


def compare(structure, params, schedule, interpret: bool | None, ieee: bool = True) -> dict:
    """Both paths' costs of ``params`` (one particle or a population) and how they differ."""

    def with_weights(w, gap_w):  # the weights traced, every other leaf a constant of the kernel
        return type(params)(**{**params.__dict__, "w": w, "gap_w": gap_w})

    xla = jax.jit(lambda w, g: park_rollout(structure, with_weights(w, g), schedule)[0])
    fused = jax.jit(
        lambda w, g: park_fused_costs(
            structure, with_weights(w, g), schedule, interpret=interpret, ieee_division=ieee
        )
    )
    t0 = time.perf_counter()
    a = np.atleast_1d(np.asarray(xla(params.w, params.gap_w), np.float64))
    t1 = time.perf_counter()
    b = np.atleast_1d(np.asarray(fused(params.w, params.gap_w), np.float64))
    t2 = time.perf_counter()
    rel = np.abs(b - a) / np.maximum(np.abs(a), 1e-30)
    worst = int(np.argmax(rel))
    return {
        "particles": int(a.size),
        "max_rel_diff": float(rel[worst]),
        "beyond_1e-5": int(np.sum(rel > LIMIT)),
        "equal": int(np.sum(a == b)),
        "worst_xla": float(a[worst]),
        "worst_fused": float(b[worst]),
        "xla_s": t1 - t0,
        "fused_s": t2 - t1,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=4096)
    parser.add_argument("--ticks", type=int, default=0, help="default: the whole trace (2,200)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--interpret", action="store_true")
    parser.add_argument("--fast-division", action="store_true",
                        help="the kernel with Triton's own division (GPU), not IEEE's")  # fmt: skip
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--out", default=str(Path(__file__).with_name("results.jsonl")))
    args = parser.parse_args()
    interpret = True if args.interpret else None
    ieee = not args.fast_division
    schedule = park_schedule(read_trace(robot_trace_path()), args.ticks or None)
    dev = jax.devices()[0]
    device = f"{dev.platform}:{getattr(dev, 'device_kind', '')} ({os.cpu_count()} cores)"
    records = []
    for name in ("opt_1", "npark"):
        structure, params = compile_circuit(bind_park(read_bnn(authors_file(f"{name}.bnn"))))
        records.append({"case": name, **compare(structure, params, schedule, interpret, ieee)})
        if name == "opt_1":
            k_w, k_g = jax.random.split(jax.random.key(args.seed))
            w = jax.random.uniform(k_w, (structure.n_synapses, args.batch), maxval=2.0)
            g = jax.random.uniform(k_g, (structure.n_gap_junctions, args.batch), maxval=2.0)
            q = type(params)(**{**params.__dict__, "w": w, "gap_w": g})
            random = compare(structure, q, schedule, interpret, ieee)
    records.append({"case": f"random_{args.batch}", **random})
    flags = os.environ.get("XLA_FLAGS", "")
    for r in records:
        r.update(benchmark="legacy_fused_agreement", ticks=schedule.n_steps, seed=args.seed,
                 ieee_division=ieee,
                 interpret=bool(args.interpret or dev.platform != "gpu"), device=device,
                 xla_flags=flags, jax=jax.__version__)  # fmt: skip
        if args.json:
            print(json.dumps(r))
        else:
            print(f"{r['case']:>12}: max rel diff {r['max_rel_diff']:.3g}, "
                  f"{r['beyond_1e-5']} of {r['particles']} beyond 1e-5, {r['equal']} equal; "
                  f"worst xla {r['worst_xla']:.9g} fused {r['worst_fused']:.9g}; "
                  f"{r['xla_s']:.1f} s / {r['fused_s']:.1f} s", flush=True)  # fmt: skip
    with open(args.out, "a", encoding="utf-8") as f:
        for r in records:
            f.write(json.dumps(r) + "\n")


if __name__ == "__main__":
    main()
