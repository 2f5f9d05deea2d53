"""Particle-steps per second of the legacy parking closed loop: LTC network + kinematic rover + cost.

One particle-step is one 10 ms tick of one particle of the authors' ``opt_1.bnn`` in the authors'
closed loop (:func:`wormjax.tasks.legacy_parking.park_rollout`: the network step, the sensor and motor maps, the
delayed command queues, the kinematic rover and the Eq. 2 cost), 2,200 ticks an evaluation, every
particle with its own weights on the trailing axis, as the memetic search evaluates a population.

Variants, each measured in the same run:

* ``sigmoid``: ``per_synapse`` (the default solver) or ``per_neuron`` (one sigmoid per presynaptic
  neuron; the same numbers here, since the authors' mu and sigma are network-wide);
* ``chunk``: 0 evaluates the whole batch as one array; C > 0 evaluates it C particles at a time
  (``lax.map`` over chunks), so the working set stays in cache on a CPU
  (:func:`wormjax.optim.sharding.split_population`);
* ``devices``: the batch split over this many devices (on a CPU, one host device per core,
  :func:`wormjax.optim.sharding.one_cpu_device_per_core`: XLA runs each device's part on its own
  thread).

* ``rollout``: ``xla`` (the scan above) or ``pallas_fused``
  (:func:`wormjax.tasks.legacy_parking.fused.park_fused_costs`: all 2,200 ticks of a block of
  particles in one Pallas kernel, the state in registers; one device, whole batch, so no chunks or
  device splits); ``pallas_fused_fast_div`` the kernel with Triton's own division (within 2 ulp)
  instead of the IEEE division XLA performs. Every XLA variant must give the same costs bit for bit; the fused variant's
  largest relative difference from them is recorded (``max_rel_diff_vs_xla``). Default: both on a
  GPU, ``xla`` elsewhere; ``--interpret`` runs the fused variant through Pallas' interpreter (any
  backend, slow: for checking this script on a CPU at a small batch).

Usage: python benchmarks/legacy_closed_loop.py [--batch 256 1024 4096] [--chunk 0 256]
       [--sigmoid per_synapse per_neuron] [--devices 1 2] [--rollout xla pallas_fused]
       [--interpret] [--ticks T] [--json]

The GPU target of issue 20: ``pallas_fused`` at least 3e9 particle-steps/s at batch 262,144 on one
H100, beside ``xla`` in the same call:
``python benchmarks/legacy_closed_loop.py --batch 262144 --chunk 0 --devices 1``.

The authors' C++ on the 2-core dev machine (the speed issue's own measurement, not repeated here):
about 1 ms for one 2,200-step evaluation of opt_1 on one thread (1.9-2.3M particle-steps/s a core)
and about 4.6M particle-steps/s inside their 2-thread optimiser.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import NamedSharding, PartitionSpec
from timing import best_of

from wormjax.circuit import compile_circuit
from wormjax.data import authors_file, robot_trace_path
from wormjax.dynamics import Solver
from wormjax.io import read_bnn
from wormjax.optim.sharding import (
    PARTICLES,
    one_cpu_device_per_core,
    population_mesh,
    split_population,
)
from wormjax.tasks.legacy_parking import bind_park, park_rollout, park_schedule, read_trace
from wormjax.tasks.legacy_parking.fused import park_fused_costs

ROLLOUTS = ("xla", "pallas_fused", "pallas_fused_fast_div")


def rollout_fn(structure, params, schedule, solver: Solver, chunk: int, devices: int):
    """Jitted ``w (synapses, batch) -> costs (batch,)``, and the input sharding (or None)."""

    def costs(w):
        q = type(params)(**{**params.__dict__, "w": w})
        return park_rollout(structure, q, schedule, solver=solver)[0]

    mesh = population_mesh(devices) if devices > 1 else None
    fn = jax.jit(split_population(costs, mesh, chunk))
    if mesh is None:
        return fn, None
    return fn, NamedSharding(mesh, PartitionSpec(None, PARTICLES))


def fused_fn(structure, params, schedule, solver: Solver, interpret: bool, ieee: bool = True):
    """Jitted ``w (synapses, batch) -> costs (batch,)`` of the fused kernel (one device)."""

    def costs(w):
        q = type(params)(**{**params.__dict__, "w": w})
        return park_fused_costs(
            structure, q, schedule, solver=solver, interpret=interpret, ieee_division=ieee
        )

    return jax.jit(costs)


def max_rel_diff(a, b) -> float:
    """The largest |a - b| / |b| (0 where both are 0)."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-30), initial=0.0))


def variants(rollout: str, batch: int, chunks, device_counts):
    """The (chunk, devices) pairs measured for ``rollout`` at ``batch`` (the fused kernel: the
    whole batch on one device)."""
    if rollout != "xla":
        return [(0, 1)]
    return [
        (chunk, devices)
        for chunk in chunks
        for devices in device_counts
        if not (chunk and (chunk >= batch or batch % (chunk * devices)))
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, nargs="+", default=[256, 1024, 4096])
    parser.add_argument("--chunk", type=int, nargs="+", default=[0, 256])
    parser.add_argument(
        "--sigmoid",
        nargs="+",
        default=["per_synapse", "per_neuron"],
        choices=("per_synapse", "per_neuron"),
    )
    parser.add_argument("--devices", type=int, nargs="+", default=None,
                        help="device counts to compare (default: 1 and all)")  # fmt: skip
    parser.add_argument("--rollout", nargs="+", default=None, choices=ROLLOUTS,
                        help="default: both on a GPU, xla elsewhere")  # fmt: skip
    parser.add_argument("--interpret", action="store_true",
                        help="the fused variant through Pallas' interpreter (a CPU check)")  # fmt: skip
    parser.add_argument("--ticks", type=int, default=0,
                        help="ticks an evaluation (default: the whole trace, 2,200)")  # fmt: skip
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--out", default=str(Path(__file__).with_name("results.jsonl")))
    args = parser.parse_args()
    one_cpu_device_per_core()

    structure, params = compile_circuit(bind_park(read_bnn(authors_file("opt_1.bnn"))))
    schedule = park_schedule(read_trace(robot_trace_path()), args.ticks or None)
    ticks = schedule.n_steps
    dev = jax.devices()[0]
    on_gpu = dev.platform == "gpu"
    rollouts = args.rollout or (["xla", "pallas_fused"] if on_gpu or args.interpret else ["xla"])
    if "xla" not in rollouts:
        raise SystemExit("--rollout: the fused variant is checked against xla; name xla too")
    device = f"{dev.platform}:{getattr(dev, 'device_kind', '')} ({os.cpu_count()} cores)"
    device_counts = args.devices or sorted({1, jax.device_count()})
    if not args.json:
        print(f"legacy closed loop, opt_1, {ticks} ticks an evaluation; {device}, "
              f"{jax.device_count()} device(s), jax {jax.__version__}")  # fmt: skip
        print(f"{'batch':>6} {'rollout':>21} {'sigmoid':>12} {'chunk':>6} {'devices':>7} "
              f"{'particle-steps/s':>17} {'max rel diff':>12}")  # fmt: skip
    records = []
    for batch in args.batch:
        w = params.w[:, None] * jax.random.uniform(
            jax.random.key(batch), (params.w.shape[0], batch), minval=0.9, maxval=1.1
        )
        reference = None
        for rollout in rollouts:
            for sigmoid in args.sigmoid:
                for chunk, devices in variants(rollout, batch, args.chunk, device_counts):
                    solver = Solver(sigmoid=sigmoid)
                    if rollout == "xla":
                        fn, sharding = rollout_fn(
                            structure, params, schedule, solver, chunk, devices
                        )
                    else:
                        ieee = rollout == "pallas_fused"
                        fn = fused_fn(structure, params, schedule, solver, args.interpret, ieee)
                        sharding = None
                    x = w if sharding is None else jax.device_put(w, sharding)
                    run = lambda f=fn, a=x: jax.block_until_ready(f(a))  # noqa: E731
                    cost, _, best = best_of(run, args.repeats)
                    diff = None
                    if reference is None:
                        reference = cost
                    elif rollout == "xla" and not bool(jnp.all(cost == reference)):
                        raise RuntimeError(f"batch {batch}: {sigmoid}/{chunk}/{devices} differs")
                    else:
                        diff = max_rel_diff(cost, reference)
                    rate = batch * ticks / best
                    records.append(
                        {"benchmark": "legacy_closed_loop", "network": "opt_1", "batch": batch,
                         "rollout": rollout, "sigmoid": sigmoid, "chunk": chunk,
                         "devices": devices, "ticks": ticks, "seconds": best,
                         "particle_steps_per_s": rate, "max_rel_diff_vs_xla": diff,
                         "interpret": rollout != "xla" and args.interpret,
                         "device": device, "jax": jax.__version__}
                    )  # fmt: skip
                    if not args.json:
                        shown = "-" if diff is None else f"{diff:.3g}"
                        print(f"{batch:>6} {rollout:>21} {sigmoid:>12} {chunk:>6} {devices:>7} "
                              f"{rate:>17.4g} {shown:>12}", flush=True)  # fmt: skip
    with open(args.out, "a", encoding="utf-8") as f:
        for r in records:
            f.write(json.dumps(r) + "\n")
    if args.json:
        for r in records:
            print(json.dumps(r))


if __name__ == "__main__":
    main()
