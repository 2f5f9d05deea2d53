"""Particle-steps per second of the LTC step for the authors' opt_1 network.

A particle-step is one 10 ms tick of one particle (one set of synaptic weights). Every particle has
its own weights (``w`` and ``gap_w``, the trainable parameters); the other parameters are shared.
Each measurement runs ``lax.scan`` over T ticks inside one jitted call and reports the best of
several repeats. Compared in the same run:

* ``trailing``    - wormjax's fast layout: particles on the trailing (minor) axis, per-neuron sums
                    added in insertion order over the static edge list ("ordered" aggregation);
* ``vmap``        - the same single-example step under ``jax.vmap`` (particles on the leading axis);
* ``segment_sum`` - trailing layout with ``jax.ops.segment_sum`` aggregation;
* ``vmap_segment``- ``jax.vmap`` of the segment_sum step (the layout a quick probe found 5-9x slower);
* ``dense``       - a dense N x N masked-matrix version of the same semi-implicit step, vmapped.

Usage: python benchmarks/ltc_step.py [--batches 1 256 4096 65536] [--out benchmarks/results.jsonl]
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.circuit import compile_circuit
from wormjax.data import authors_file
from wormjax.dynamics import Solver, ltc_step, reset_potentials
from wormjax.io import read_bnn
from wormjax.legacy import bind_park


def dense_step_factory(structure, params):
    """Semi-implicit step on dense (N, N) matrices: W[i, j] is the synapse j -> i (0 if none)."""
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
    inputs = np.asarray(structure.inputs)
    clamped = np.asarray(structure.clamped)
    clamp_mv = np.asarray(params.clamp_mv)

    def to_dense(w, gap_w):
        W = jnp.zeros((n, n), w.dtype).at[post, pre].set(w)
        G = jnp.zeros((n, n), w.dtype)
        G = G.at[np.asarray(structure.gap_b), np.asarray(structure.gap_a)].set(gap_w)
        G = G.at[np.asarray(structure.gap_a), np.asarray(structure.gap_b)].set(gap_w)
        return W, G

    def step(W, G, v, u, dt):
        v = v.at[inputs].set(u)
        wg = W / (1.0 + jnp.exp(-sigma * (v[None, :] - mu)))  # (post, pre)
        lhs = cm / dt + gleak + wg.sum(1) + G.sum(1)
        rhs = v * cm / dt + gleak * vleak + (wg * erev).sum(1) + G @ v
        return (rhs / lhs).at[clamped].set(clamp_mv)

    return to_dense, step


def time_call(fn, *args, repeats: int = 5) -> float:
    jax.block_until_ready(fn(*args))  # compile + warm up
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(*args))
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batches", type=int, nargs="+", default=[1, 256, 4096, 65536])
    parser.add_argument(
        "--variants",
        nargs="+",
        default=["trailing", "vmap", "segment_sum", "vmap_segment", "dense"],
    )
    parser.add_argument("--out", default=str(Path(__file__).with_name("results.jsonl")))
    parser.add_argument(
        "--label", default="", help="free text stored with the results (e.g. the card)"
    )
    args = parser.parse_args()

    circuit = bind_park(read_bnn(authors_file("opt_1.bnn")))
    st, p = compile_circuit(circuit)
    v0 = reset_potentials(st, p)
    u = jnp.full((st.n_inputs,), -70.0)
    dt = 0.01
    to_dense, dense_step = dense_step_factory(st, p)
    device = jax.devices()[0]
    cpu = platform.processor() or platform.machine()
    kind = getattr(device, "device_kind", "")
    machine = f"{device.platform}:{kind} ({cpu}, {jax.local_device_count()} device(s), jax {jax.__version__})"
    print(
        f"LTC step, opt_1 ({st.n_neurons} neurons, {st.n_synapses} chemical synapses, "
        f"{st.n_gap_junctions} gap junctions), semi-implicit, 1 unfold, float32; {machine}"
    )
    print(
        f"{'batch':>7} {'T':>5} "
        + " ".join(f"{v:>14}" for v in args.variants)
        + "   (particle-steps/s)"
    )

    def sparse_rollout(aggregation, trailing):
        solver = Solver("semi_implicit", 1, aggregation)

        def one(w, gap_w, v, T):
            q = type(p)(**{**p.__dict__, "w": w, "gap_w": gap_w})
            body = lambda x, _: (ltc_step(st, q, x, u, dt, solver), None)  # noqa: E731
            return jax.lax.scan(body, v, None, length=T)[0]

        if trailing:  # the step itself handles (items, batch) arrays
            return jax.jit(one, static_argnums=3)
        return jax.jit(jax.vmap(one, in_axes=(0, 0, 0, None)), static_argnums=3)

    def dense_rollout():
        def one(w, gap_w, v, T):
            W, G = to_dense(w, gap_w)
            body = lambda x, _: (dense_step(W, G, x, u, dt), None)  # noqa: E731
            return jax.lax.scan(body, v, None, length=T)[0]

        return jax.jit(jax.vmap(one, in_axes=(0, 0, 0, None)), static_argnums=3)

    fns = {
        "trailing": sparse_rollout("ordered", True),
        "vmap": sparse_rollout("ordered", False),
        "segment_sum": sparse_rollout("segment_sum", True),
        "vmap_segment": sparse_rollout("segment_sum", False),
        "dense": dense_rollout(),
    }
    records = []
    for batch in args.batches:
        T = int(max(20, min(2000, 2**21 // batch)))
        key = jax.random.key(batch)
        w = p.w * jax.random.uniform(key, (batch,) + p.w.shape, minval=0.9, maxval=1.1)
        gw = jnp.broadcast_to(p.gap_w, (batch,) + p.gap_w.shape)
        v = jnp.broadcast_to(v0, (batch,) + v0.shape)
        rates = {}
        for name in args.variants:
            trailing = name in ("trailing", "segment_sum")
            a = (w.T, gw.T, v.T) if trailing else (w, gw, v)
            seconds = time_call(fns[name], *a, T)
            rates[name] = batch * T / seconds
            records.append(
                {
                    "bench": "ltc_step",
                    "net": "opt_1",
                    "variant": name,
                    "batch": batch,
                    "ticks": T,
                    "seconds": seconds,
                    "particle_steps_per_s": rates[name],
                    "machine": machine,
                    "label": args.label,
                }
            )
        ratio = ""
        if "trailing" in rates and "dense" in rates:
            ratio = f"   trailing/dense = {rates['trailing'] / rates['dense']:.1f}x"
        print(f"{batch:>7} {T:>5} " + " ".join(f"{rates[v]:>14.4g}" for v in args.variants) + ratio)
    with open(args.out, "a") as f:
        for r in records:
            f.write(json.dumps(r) + "\n")
    print(f"appended {len(records)} records to {args.out}")


if __name__ == "__main__":
    main()
