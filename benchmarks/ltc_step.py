"""Particle-steps per second of one LTC step: wormjax's sparse step, a dense JAX step, ncps' LTCCell.

A particle-step is one 10 ms tick of one particle, all of its ODE unfolds included. Networks:

* ``opt_1``: the authors' parking network (28 neurons, 40 chemical synapses, 10 gap junctions);
* ``do39``: a 39-neuron network built by the five design rules from ``benchmarks/networks/do39.toml``
  (47 chemical synapses, 22 gap junctions).

Implementations, the same semi-implicit step (``--unfolds`` sub-steps a tick), float32:

* ``sparse`` - wormjax's step (:func:`wormjax.dynamics.ltc_step`): particles on the trailing axis,
  sums over the static edge list in insertion order; every particle has its own weights (``w``,
  ``gap_w``), as in a memetic population. Evaluated as the library evaluates a population
  (:func:`wormjax.optim.sharding.split_population`): on a CPU split over one host device per core
  and 256 particles at a time on each (cache-sized), on a GPU whole;
* ``dense``  - the same step on dense N x N masked matrices in JAX, vmapped; per-particle weights;
* ``ncps``   - ``ncps.torch.LTCCell`` (PyTorch) with the same neurons, synapses and unfolds: the
  externally set neurons (sensory, pulse, constant) are its inputs, the others its units, each gap
  junction two excitatory synapses (:func:`wormjax.interop.to_ncps_wiring`); one weight set for the
  whole batch (an ``LTCCell`` holds one), ``torch.inference_mode``, on the device JAX uses;
* ``fused`` (GPU only, not run by default) - :func:`wormjax.dynamics.fused_simulate`: all T ticks in
  one Pallas kernel, each particle's potentials and weights in registers throughout;
  ``fused_per_neuron`` the same with one sigmoid per presynaptic neuron;
* studies (not run by default): ``sparse_single`` (``sparse`` on one device, the whole batch at
  once), ``sparse_per_neuron`` (``sparse`` with one sigmoid per presynaptic
  neuron, ``Solver(sigmoid="per_neuron")``: the same numbers when, as in both networks here, every
  synapse leaving a neuron has the same mu and sigma), ``vmap`` (the sparse step of one particle
  under ``jax.vmap``), ``segment_sum`` (trailing layout, ``jax.ops.segment_sum`` sums),
  ``vmap_segment``.

JAX sides run T ticks in one jitted ``lax.scan``; ncps runs T calls of the cell in a Python loop
(how it is used). Each figure is the best of ``--repeats`` timed calls after a warm-up call. Before
timing, ``dense`` is checked against ``sparse`` (same final potentials to 1e-3 mV).

Usage:
  python benchmarks/ltc_step.py --batch 4096 [--impl sparse dense ncps] [--network opt_1 do39]
         [--unfolds 6] [--json] [--out benchmarks/results.jsonl]

Prints a table (or, with ``--json``, one JSON line per measurement: ``impl``, ``network``,
``batch``, ``particle_steps_per_s``, ``device``, ...) and appends the JSON lines to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from timing import best_of

from wormjax.circuit import Circuit, compile_circuit
from wormjax.dynamics import Solver, ltc_step, reset_potentials, shared_sigmoid_problems
from wormjax.optim.sharding import one_cpu_device_per_core, population_mesh, split_population

DT_S = 0.01
DEFAULT_IMPLS = ("sparse", "dense", "ncps")
STUDY_IMPLS = (
    "sparse_single",
    "fused",
    "fused_per_neuron",
    "sparse_per_neuron",
    "vmap",
    "segment_sum",
    "vmap_segment",
)


def load_network(name: str) -> Circuit:
    """The benchmark network ``name``: ``opt_1`` or ``do39``."""
    if name == "opt_1":
        from wormjax.data import authors_file
        from wormjax.io import read_bnn
        from wormjax.tasks.legacy_parking import bind_park

        return bind_park(read_bnn(authors_file("opt_1.bnn")))
    if name == "do39":
        from wormjax.design import build_circuit, load_task

        return build_circuit(load_task(Path(__file__).with_name("networks") / "do39.toml"))
    raise ValueError(f"unknown network {name!r}; choose opt_1 or do39")


def dense_step_factory(structure, params, solver: Solver):
    """The semi-implicit step on dense (N, N) matrices, W[i, j] the synapse j -> i (0 if none).

    Returns ``(to_dense, step)``: ``to_dense(w, gap_w)`` gives one particle's (W, G) and
    ``step(W, G, v, u, dt)`` one tick of it (``solver.unfolds`` sub-steps)."""
    n = structure.n_neurons
    pre = np.asarray(structure.syn_pre)
    post = np.asarray(structure.syn_post)
    mu = np.zeros((n, n), np.float32)
    sigma = np.zeros((n, n), np.float32)
    erev = np.zeros((n, n), np.float32)
    mu[post, pre] = np.asarray(params.mu_mv)
    sigma[post, pre] = np.asarray(params.sigma_per_mv)
    erev[post, pre] = np.asarray(params.erev_mv)
    cm, gleak, vleak = (np.asarray(x) for x in (params.cm, params.gleak, params.vleak_mv))
    inputs = np.asarray(structure.inputs, np.int32)
    clamped = np.asarray(structure.clamped, np.int32)
    clamp_mv = np.asarray(params.clamp_mv)
    gap_a, gap_b = np.asarray(structure.gap_a), np.asarray(structure.gap_b)

    def to_dense(w, gap_w):
        W = jnp.zeros((n, n), w.dtype).at[post, pre].set(w)
        G = jnp.zeros((n, n), w.dtype).at[gap_b, gap_a].set(gap_w).at[gap_a, gap_b].set(gap_w)
        return W, G

    def step(W, G, v, u, dt):
        h = dt / solver.unfolds
        v = v.at[inputs].set(u)
        gsum = G.sum(1)
        for _ in range(solver.unfolds):
            wg = W / (1.0 + jnp.exp(-sigma * (v[None, :] - mu)))  # (post, pre)
            lhs = cm / h + gleak + wg.sum(1) + gsum
            rhs = v * cm / h + gleak * vleak + (wg * erev).sum(1) + G @ v
            v = (rhs / lhs).at[clamped].set(clamp_mv)
        return v

    return to_dense, step


CPU_CHUNK = 256
"""Particles a CPU device evaluates at a time in ``sparse`` (fits the 2-core dev machine's cache)."""


def population_plan(batch: int) -> tuple[int, int]:
    """(devices, chunk) ``sparse`` uses for ``batch``: every device when the batch splits evenly,
    and on a CPU chunks of :data:`CPU_CHUNK` where they split evenly."""
    n = jax.device_count()
    devices = n if batch % n == 0 else 1
    per_device = batch // devices
    cpu = jax.default_backend() == "cpu"
    chunk = CPU_CHUNK if cpu and per_device > CPU_CHUNK and per_device % CPU_CHUNK == 0 else 0
    return devices, chunk


def jax_rollouts(structure, params, solver: Solver, u: jax.Array):
    """``{impl: jitted fn(w, gap_w, v, T)}`` of the JAX implementations; ``w``, ``gap_w`` and ``v``
    are (items, batch) for the trailing-axis impls and (batch, items) for the vmapped ones."""
    to_dense, dense_step = dense_step_factory(structure, params, solver)

    def sparse(aggregation: str, trailing: bool, sigmoid: str = "per_synapse", split=False):
        s = Solver(solver.method, solver.unfolds, aggregation, sigmoid)

        def one(w, gap_w, v, T):
            q = type(params)(**{**params.__dict__, "w": w, "gap_w": gap_w})
            body = lambda x, _: (ltc_step(structure, q, x, u, DT_S, s), None)  # noqa: E731
            return jax.lax.scan(body, v, None, length=T)[0]

        def population(w, gap_w, v, T):
            devices, chunk = population_plan(w.shape[-1])
            mesh = population_mesh(devices) if devices > 1 else None
            rollout = lambda *a: one(*a, T)  # noqa: E731
            return split_population(rollout, mesh, chunk)(w, gap_w, v)

        if split:
            return jax.jit(population, static_argnums=3)
        if trailing:  # the step itself handles (items, batch) arrays
            return jax.jit(one, static_argnums=3)
        return jax.jit(jax.vmap(one, in_axes=(0, 0, 0, None)), static_argnums=3)

    def dense_one(w, gap_w, v, T):
        W, G = to_dense(w, gap_w)
        body = lambda x, _: (dense_step(W, G, x, u, DT_S), None)  # noqa: E731
        return jax.lax.scan(body, v, None, length=T)[0]

    def fused(sigmoid: str):
        from wormjax.dynamics.fused import fused_simulate

        s = Solver(solver.method, solver.unfolds, solver.aggregation, sigmoid)

        def run(w, gap_w, v, T):
            q = type(params)(**{**params.__dict__, "w": w, "gap_w": gap_w})
            return fused_simulate(structure, q, v, np.asarray(u), DT_S, T, s)

        return jax.jit(run, static_argnums=3)

    return {
        "fused": fused("per_synapse"),
        "fused_per_neuron": fused("per_neuron"),
        "sparse": sparse("ordered", True, split=True),
        "sparse_single": sparse("ordered", True),
        "sparse_per_neuron": sparse("ordered", True, "per_neuron", split=True),
        "vmap": sparse("ordered", False),
        "segment_sum": sparse("segment_sum", True),
        "vmap_segment": sparse("segment_sum", False),
        "dense": jax.jit(jax.vmap(dense_one, in_axes=(0, 0, 0, None)), static_argnums=3),
    }


TRAILING = (
    "sparse",
    "sparse_single",
    "sparse_per_neuron",
    "segment_sum",
    "fused",
    "fused_per_neuron",
)


def ncps_rate(circuit: Circuit, batch: int, unfolds: int, repeats: int, ticks: int):
    """(particle-steps/s, ticks, torch version, device) of ncps' ``LTCCell`` on ``circuit``'s wiring,
    on the GPU when JAX has one (and torch sees CUDA), else the CPU."""
    import torch
    from ncps.torch import LTCCell

    from wormjax.interop import to_ncps_wiring

    export = to_ncps_wiring(circuit, gap_junctions="excitatory")
    use_gpu = jax.default_backend() == "gpu" and torch.cuda.is_available()
    dev = torch.device("cuda" if use_gpu else "cpu")
    cell = LTCCell(export.wiring, ode_unfolds=unfolds).to(dev)
    x = torch.full((batch, export.wiring.input_dim), -0.5, device=dev)
    h0 = torch.zeros((batch, export.wiring.units), device=dev)

    def run():
        h = h0
        with torch.inference_mode():
            for _ in range(ticks):
                _, h = cell(x, h)
        if use_gpu:
            torch.cuda.synchronize()
        return h

    best = best_of(run, repeats)[2]
    name = f"gpu:{torch.cuda.get_device_name(dev)}" if use_gpu else f"cpu:{_cpu_name()}"
    threads = "" if use_gpu else f", {torch.get_num_threads()} torch threads"
    return batch * ticks / best, ticks, f"torch {torch.__version__}{threads}", name


def _cpu_name() -> str:
    return f"{platform.processor() or platform.machine()} ({os.cpu_count()} cores)"


def jax_device_name() -> str:
    d = jax.devices()[0]
    return f"gpu:{d.device_kind}" if d.platform == "gpu" else f"{d.platform}:{_cpu_name()}"


def measure(network: str, batches, impls, unfolds: int, repeats: int, stream=None) -> list[dict]:
    """One record per (batch, impl) for ``network``; ``stream(record)`` is called on each."""
    circuit = load_network(network)
    structure, params = compile_circuit(circuit)
    solver = Solver("semi_implicit", unfolds)
    v0 = reset_potentials(structure, params)
    u = jnp.full((structure.n_inputs,), -50.0, jnp.float32)
    if any(i.startswith("fused") for i in impls) and jax.default_backend() != "gpu":
        raise ValueError("the fused impls need a GPU (on a CPU Pallas only interprets)")
    if any(i.endswith("per_neuron") for i in impls) and shared_sigmoid_problems(structure, params):
        raise ValueError(f"{network}: {shared_sigmoid_problems(structure, params)}")
    fns = jax_rollouts(structure, params, solver, u)
    common = {
        "benchmark": "ltc_step",
        "network": network,
        "neurons": structure.n_neurons,
        "synapses": structure.n_synapses,
        "gap_junctions": structure.n_gap_junctions,
        "unfolds": unfolds,
    }
    records = []
    for batch in batches:
        ticks = int(max(20, min(2000, 2**21 // (batch * unfolds))))
        w = params.w * jax.random.uniform(
            jax.random.key(batch), (batch,) + params.w.shape, minval=0.9, maxval=1.1
        )
        gw = jnp.broadcast_to(params.gap_w, (batch,) + params.gap_w.shape)
        v = jnp.broadcast_to(v0, (batch,) + v0.shape)
        if "dense" in impls and "sparse" in impls:
            check = min(batch, 64)
            a = fns["sparse"](w[:check].T, gw[:check].T, v[:check].T, 5).T
            b = fns["dense"](w[:check], gw[:check], v[:check], 5)
            err = float(jnp.max(jnp.abs(a - b)))
            if not err < 1e-3:
                raise RuntimeError(f"{network}: dense and sparse steps differ by {err} mV")
        for impl in (i for i in impls if i.startswith("fused")):
            a = fns["sparse"](w.T, gw.T, v.T, 1)
            err = float(jnp.max(jnp.abs(fns[impl](w.T, gw.T, v.T, 1) - a)))
            if not err < 1e-3:
                raise RuntimeError(f"{network}: {impl} and sparse steps differ by {err} mV")
        for impl in impls:
            if impl == "ncps":
                ncps_ticks = int(max(5, min(200, 2**17 // batch)))
                rate, t, extra, device = ncps_rate(circuit, batch, unfolds, repeats, ncps_ticks)
                rec = {"ticks": t, "weights": "shared", "software": extra}
            else:
                args = (w.T, gw.T, v.T) if impl in TRAILING else (w, gw, v)
                run = lambda f=fns[impl], a=args: jax.block_until_ready(f(*a, ticks))  # noqa: E731
                seconds = best_of(run, repeats)[2]
                rate, device = batch * ticks / seconds, jax_device_name()
                rec = {
                    "ticks": ticks,
                    "weights": "per_particle",
                    "software": f"jax {jax.__version__}",
                }
            records.append(
                {**common, "impl": impl, "batch": batch, "particle_steps_per_s": rate,
                 "device": device, **rec}
            )  # fmt: skip
            if stream is not None:  # each record as it is measured: nothing lost on a timeout
                stream(records[-1])
    return records


def print_table(records: list[dict], impls) -> None:
    """One row per (network, batch): each impl's rate and sparse's ratio to the others."""
    rows: dict = {}
    for r in records:
        rows.setdefault((r["network"], r["batch"]), {})[r["impl"]] = r["particle_steps_per_s"]
    ratios = [i for i in impls if i != "sparse"] if "sparse" in impls else []
    print(
        f"{'network':>8} {'batch':>7} "
        + " ".join(f"{i:>12}" for i in impls)
        + "".join(f" {'sparse/' + i:>15}" for i in ratios)
        + "   (particle-steps/s)"
    )
    for (net, batch), rate in rows.items():
        line = f"{net:>8} {batch:>7} " + " ".join(f"{rate[i]:>12.4g}" for i in impls)
        line += "".join(f" {rate['sparse'] / rate[i]:>14.1f}x" for i in ratios)
        print(line, flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, nargs="+", default=[1, 256, 4096, 65536])
    parser.add_argument(
        "--impl", nargs="+", default=list(DEFAULT_IMPLS), choices=DEFAULT_IMPLS + STUDY_IMPLS
    )
    parser.add_argument("--network", nargs="+", default=["opt_1"], choices=("opt_1", "do39"))
    parser.add_argument("--unfolds", type=int, default=6, help="ODE unfolds a tick (ncps: 6)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", action="store_true", help="print only the JSON lines")
    parser.add_argument("--out", default=str(Path(__file__).with_name("results.jsonl")))
    args = parser.parse_args()
    one_cpu_device_per_core()  # CPU: one device per core, for sparse's split evaluation
    records = []

    def stream(record):
        with open(args.out, "a", encoding="utf-8") as f:
            f.write(json.dumps(record) + "\n")
        if args.json:
            print(json.dumps(record), flush=True)
        else:
            print(f"  {record['network']} batch {record['batch']} {record['impl']}: "
                  f"{record['particle_steps_per_s']:.4g}", file=sys.stderr, flush=True)  # fmt: skip

    for network in args.network:
        records += measure(network, args.batch, args.impl, args.unfolds, args.repeats, stream)
    if args.json:
        return
    print(f"LTC step, semi-implicit, {args.unfolds} unfold(s) a tick, float32; {jax_device_name()}")
    print_table(records, args.impl)
    print(f"appended {len(records)} records to {args.out}")


if __name__ == "__main__":
    main()
