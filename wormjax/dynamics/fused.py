"""A fused multi-tick LTC kernel (Pallas): a population's potentials stay on chip for all ticks.

:func:`~wormjax.dynamics.ltc_step` under ``lax.scan`` is one XLA kernel a tick: every tick reads the
potentials and weights from device memory and writes the potentials back. On a GPU that traffic, not
the arithmetic, bounds the step (BENCHMARKS.md). :func:`fused_simulate` runs all ``n_ticks`` ticks of
the semi-implicit solver inside one Pallas kernel instead: each GPU thread holds one particle's
potentials and weights in registers from the first tick to the last, and only the final potentials
are written back.

Scope. The per-particle values are the chemical and gap-junction weights (``w`` (synapses, batch),
``gap_w`` (gaps, batch)) and the start potentials (neurons, batch); everything else (capacitances,
leaks, mu, sigma, reversal potentials, clamp values) and the forced input potentials are the same for
every particle and every tick, and are compiled into the kernel as constants, so they must be
concrete (not traced). The solver is ``"semi_implicit"``, with any number of unfolds and either
sigmoid mode; the sums follow ``structure.incoming``, the order of the ``"ordered"`` aggregation.
That is the LTC step benchmark's workload (a free-running population under constant input), and the
response of a population to a held input; closed loops with an environment still go through
:func:`~wormjax.dynamics.ltc_step`.

It agrees with :func:`~wormjax.dynamics.ltc_step` to float32 rounding (the exponential of the kernel
compiler may differ from XLA's in the last bit). ``interpret=True`` runs the kernel through Pallas'
interpreter (any backend, slow: for tests on a CPU).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.circuit.compiled import CircuitParams, CircuitStructure
from wormjax.dynamics.ltc import Solver, _sigmoid_sources, sigmoid_conductance

__all__ = ["fused_simulate"]


def _pow2(n: int) -> int:
    return 1 << max(0, int(n - 1).bit_length())


def _constants(structure: CircuitStructure, params: CircuitParams, inputs_mv, dt: float, solver):
    """The kernel's compile-time constants as float32 NumPy values."""

    def f32(x):
        try:
            return np.asarray(x, np.float32)
        except jax.errors.TracerArrayConversionError:
            raise ValueError(
                "fused_simulate: every parameter but w and gap_w must be concrete (it is compiled "
                "into the kernel); pass them as arrays, not traced values."
            ) from None

    c = {k: f32(getattr(params, k)) for k in ("cm", "gleak", "vleak_mv", "mu_mv", "sigma_per_mv")}
    c["erev_mv"], c["clamp_mv"] = f32(params.erev_mv), f32(params.clamp_mv)
    for k, x in c.items():
        if x.ndim != 1:
            raise ValueError(
                f"fused_simulate: params.{k} must be shared, shape (items,); got {x.shape}"
            )
    u = f32(np.zeros(0) if inputs_mv is None else inputs_mv)
    if u.shape not in ((0,), (structure.n_inputs,)):
        raise ValueError(f"fused_simulate: inputs_mv must have shape ({structure.n_inputs},)")
    h = np.float32(dt) / np.float32(solver.unfolds)
    return c, u, h


def fused_simulate(
    structure: CircuitStructure,
    params: CircuitParams,
    v0: jax.Array,
    inputs_mv,
    dt: float,
    n_ticks: int,
    solver: Solver = Solver(),
    block: int = 128,
    interpret: bool = False,
) -> jax.Array:
    """The potentials after ``n_ticks`` ticks of Eq. 1, all ticks in one kernel.

    Args:
        structure: Static wiring.
        params: Parameters; ``w`` (synapses, batch) and ``gap_w`` (gaps, batch) per particle (or
            unbatched, then broadcast), every other leaf shared and concrete.
        v0: Start potentials, mV, shape (neurons, batch).
        inputs_mv: Potentials forced on ``structure.inputs`` before every tick, mV, shape
            (inputs,) (the same for every particle and tick), concrete; None forces nothing.
        dt: Tick length, s.
        n_ticks: Number of ticks (static).
        solver: ``method`` must be ``"semi_implicit"``; ``unfolds`` and ``sigmoid`` are honoured.
        block: Particles per kernel program (a power of 2); the batch is padded to a multiple.
        interpret: Run through Pallas' interpreter (e.g. on a CPU).

    Returns:
        Potentials, mV, shape (neurons, batch), float32.
    """
    if solver.method != "semi_implicit":
        raise ValueError(f"fused_simulate supports the semi_implicit solver, not {solver.method!r}")
    if v0.ndim != 2 or v0.shape[0] != structure.n_neurons:
        raise ValueError(f"v0 has shape {v0.shape}; expected ({structure.n_neurons}, batch)")
    if block < 1 or block & (block - 1):
        raise ValueError(f"block must be a power of 2, got {block}")
    consts, u, h = _constants(structure, params, inputs_mv, dt, solver)
    n, batch = v0.shape
    n_syn, n_gap = structure.n_synapses, structure.n_gap_junctions
    padded = -(-batch // block) * block

    def rows(x, count):  # (count, batch) -> (pow2 >= count, padded), zero padding
        x = jnp.broadcast_to(jnp.asarray(x, jnp.float32).reshape(count, -1), (count, batch))
        return jnp.pad(x, ((0, _pow2(max(count, 1)) - count), (0, padded - batch)))

    w = rows(params.w, n_syn)
    gap_w = rows(params.gap_w, n_gap)
    v = rows(v0, n)
    kernel = functools.partial(
        _kernel, structure=structure, consts=consts, u=u, h=h, n_ticks=n_ticks, solver=solver
    )
    from jax.experimental import pallas as pl

    spec = lambda a: pl.BlockSpec((a.shape[0], block), lambda i: (0, i))  # noqa: E731
    out = pl.pallas_call(
        kernel,
        out_shape=jax.ShapeDtypeStruct(v.shape, jnp.float32),
        grid=(padded // block,),
        in_specs=[spec(w), spec(gap_w), spec(v)],
        out_specs=spec(v),
        interpret=interpret,
    )(w, gap_w, v)
    return out[:n, :batch]


def _kernel(w_ref, gap_w_ref, v_ref, out_ref, *, structure, consts, u, h, n_ticks, solver):
    """One block of particles: every row a (block,) vector, the edge lists unrolled."""
    n, n_syn, n_gap = structure.n_neurons, structure.n_synapses, structure.n_gap_junctions
    f = np.float32
    w = [w_ref[k, :] for k in range(n_syn)]
    gap_w = [gap_w_ref[k, :] for k in range(n_gap)]
    pre, erev = structure.syn_pre, consts["erev_mv"]
    mu, sigma = consts["mu_mv"], consts["sigma_per_mv"]
    cm, gleak, vleak = consts["cm"], consts["gleak"], consts["vleak_mv"]
    cm_h = [f(cm[i]) / h for i in range(n)]
    leak_drive = [f(gleak[i] * vleak[i]) for i in range(n)]
    clamped = dict(zip(structure.clamped, consts["clamp_mv"], strict=True))
    forced = dict(zip(structure.inputs, u, strict=False)) if len(u) else {}
    if solver.sigmoid == "per_neuron":
        sources, first, _ = _sigmoid_sources(structure.syn_pre)
        shape = {int(j): (f(mu[k]), f(sigma[k])) for j, k in zip(sources, first, strict=True)}
    else:
        shape = None

    def substep(v):
        if shape is not None:
            g_of = {j: sigmoid_conductance(v[j], *ms) for j, ms in shape.items()}
            g = [g_of[pre[k]] for k in range(n_syn)]
        else:
            g = [sigmoid_conductance(v[pre[k]], f(mu[k]), f(sigma[k])) for k in range(n_syn)]
        wg = [w[k] * g[k] for k in range(n_syn)]
        cond = wg + gap_w + gap_w
        drive = [wg[k] * f(erev[k]) for k in range(n_syn)]
        drive += [gap_w[k] * v[structure.gap_a[k]] for k in range(n_gap)]
        drive += [gap_w[k] * v[structure.gap_b[k]] for k in range(n_gap)]
        new = []
        for i in range(n):
            if i in clamped:
                new.append(jnp.full_like(v[i], f(clamped[i])))
                continue
            lhs = jnp.full_like(v[i], cm_h[i] + f(gleak[i]))
            rhs = v[i] * f(cm[i]) / h + leak_drive[i]
            for e in structure.incoming[i]:
                lhs = lhs + cond[e]
                rhs = rhs + drive[e]
            new.append(rhs / lhs)
        return new

    def tick(_, v):
        v = [jnp.full_like(v[i], f(forced[i])) if i in forced else v[i] for i in range(n)]
        for _ in range(solver.unfolds):
            v = substep(v)
        return tuple(v)

    v = jax.lax.fori_loop(0, n_ticks, tick, tuple(v_ref[i, :] for i in range(n)))
    for i in range(n):
        out_ref[i, :] = v[i]
