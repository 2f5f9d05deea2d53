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
response of a population to a held input. One closed loop has a kernel of its own built from the
same pieces (:func:`network_tick`, :func:`kernel_constants`, :func:`particle_rows`): the authors'
legacy parking loop, :func:`wormjax.tasks.legacy_parking.fused.park_fused_costs` (network, maps,
command queues, rover and cost in registers for all ticks); every other closed loop still goes
through :func:`~wormjax.dynamics.ltc_step`.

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
from wormjax.dynamics.ltc import Solver, _divide, _sigmoid_sources, sigmoid_conductance

__all__ = [
    "fused_simulate",
    "ieee_divide",
    "kernel_constants",
    "network_tick",
    "particle_rows",
    "check_block",
    "triton_params",
]


def _pow2(n: int) -> int:
    return 1 << max(0, int(n - 1).bit_length())


def kernel_constants(
    structure: CircuitStructure, params: CircuitParams, dt: float, solver: Solver, who: str
) -> tuple[dict[str, np.ndarray], np.float32]:
    """The network's compile-time constants as float32 NumPy values, and the sub-step h, s.

    Args:
        structure, params: The circuit; every leaf of ``params`` but ``w`` and ``gap_w`` shared
            (shape (items,)) and concrete.
        dt: Tick length, s.
        solver: Its ``unfolds`` give h = dt / unfolds (in float32, as :func:`ltc_step` forms it).
        who: The calling function's name, for the error messages.

    Raises:
        ValueError: a shared leaf is traced or batched, or the solver is not semi-implicit.
    """
    if solver.method != "semi_implicit":
        raise ValueError(f"{who} supports the semi_implicit solver, not {solver.method!r}")

    def f32(x):
        try:
            return np.asarray(x, np.float32)
        except jax.errors.TracerArrayConversionError:
            raise ValueError(
                f"{who}: every parameter but w and gap_w must be concrete (it is compiled "
                "into the kernel); pass them as arrays, not traced values."
            ) from None

    keys = ("cm", "gleak", "vleak_mv", "mu_mv", "sigma_per_mv", "erev_mv", "clamp_mv")
    c = {k: f32(getattr(params, k)) for k in keys}
    for k, x in c.items():
        if x.ndim != 1:
            raise ValueError(f"{who}: params.{k} must be shared, shape (items,); got {x.shape}")
    return c, np.float32(dt) / np.float32(solver.unfolds)


def particle_rows(x, count: int, batch: int, padded: int) -> jax.Array:
    """A per-particle (or shared, then broadcast) leaf as float32 rows for the kernels: shape
    (power of 2 >= count, padded), zero padding below and to the right."""
    x = jnp.broadcast_to(jnp.asarray(x, jnp.float32).reshape(count, -1), (count, batch))
    return jnp.pad(x, ((0, _pow2(max(count, 1)) - count), (0, padded - batch)))


def check_block(block: int) -> None:
    """Particles per kernel program must be a power of 2."""
    if block < 1 or block & (block - 1):
        raise ValueError(f"block must be a power of 2, got {block}")


def network_tick(
    structure: CircuitStructure,
    consts: dict[str, np.ndarray],
    h: np.float32,
    solver: Solver,
    w: list[jax.Array],
    gap_w: list[jax.Array],
    divide=None,
):
    """One tick of the semi-implicit solver on a block of particles, inside a kernel.

    Every neuron's potential is a (block,) row; the edge lists are unrolled at trace time and each
    neuron's terms added in ``structure.incoming`` order, as :func:`~wormjax.dynamics.ltc_step`'s
    ``"ordered"`` aggregation does.

    Args:
        structure: Static wiring.
        consts: From :func:`kernel_constants`.
        h: Sub-step, s.
        solver: ``unfolds`` and ``sigmoid`` are honoured.
        w, gap_w: The block's weights, one (block,) row per synapse / gap junction.
        divide: ``divide(x, y)`` of two (block,) rows, for every division of the tick (the
            sigmoid's, the one by h and the solver's); default ``x / y`` (on a GPU Triton's
            division, within 2 ulp; :func:`ieee_divide` rounds as XLA's does).

    Returns:
        ``tick(v, forced) -> v``: ``v`` a list of (block,) rows, mV; ``forced`` maps input neurons
        to the (block,) potentials, mV, set before the tick (as :func:`force_inputs`).
    """
    n, n_syn, n_gap = structure.n_neurons, structure.n_synapses, structure.n_gap_junctions
    f = np.float32
    pre, erev = structure.syn_pre, consts["erev_mv"]
    mu, sigma = consts["mu_mv"], consts["sigma_per_mv"]
    cm, gleak, vleak = consts["cm"], consts["gleak"], consts["vleak_mv"]
    cm_h = [f(cm[i]) / h for i in range(n)]
    leak_drive = [f(gleak[i] * vleak[i]) for i in range(n)]
    clamped = dict(zip(structure.clamped, consts["clamp_mv"], strict=True))
    if solver.sigmoid == "per_neuron":
        sources, first, _ = _sigmoid_sources(structure.syn_pre)
        shape = {int(j): (f(mu[k]), f(sigma[k])) for j, k in zip(sources, first, strict=True)}
    else:
        shape = None

    if divide is None:
        sigmoid, div = sigmoid_conductance, _divide
    else:

        def sigmoid(x, m, s):  # sigmoid_conductance's formula, its division through `divide`
            one = jnp.ones_like(x)
            return divide(one, one + jnp.exp(-(s * (x - m))))

        def div(x, y):
            return divide(x, jnp.full_like(x, y))

    def substep(v):
        if shape is not None:
            g_of = {j: sigmoid(v[j], *ms) for j, ms in shape.items()}
            g = [g_of[pre[k]] for k in range(n_syn)]
        else:
            g = [sigmoid(v[pre[k]], f(mu[k]), f(sigma[k])) for k in range(n_syn)]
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
            # a true division by h, as ltc_step's (XLA would multiply by 1/h: an ulp off)
            rhs = div(v[i] * f(cm[i]), h) + leak_drive[i]
            for e in structure.incoming[i]:
                lhs = lhs + cond[e]
                rhs = rhs + drive[e]
            new.append(rhs / lhs if divide is None else divide(rhs, lhs))
        return new

    def tick(v, forced):
        v = [forced[i] if i in forced else v[i] for i in range(n)]
        for _ in range(solver.unfolds):
            v = substep(v)
        return v

    return tick


def triton_params(block: int):
    """Triton's compiler parameters for a block of ``block`` particles, one thread each (a warp of
    32 threads for every 32 particles). Named explicitly: jax's default GPU backend for Pallas is
    Mosaic GPU, which cannot lower these kernels (the sigmoid's custom derivative)."""
    from jax.experimental.pallas import triton as pltriton

    return pltriton.CompilerParams(num_warps=max(1, block // 32), num_stages=1)


def ieee_divide(x: jax.Array, y: jax.Array) -> jax.Array:
    """``x / y`` rounded to nearest (PTX ``div.rn.f32``, what XLA emits for a float32 division on
    a GPU), for :func:`network_tick` inside a Triton kernel; Triton's own ``/`` is
    ``div.full.f32``, within 2 ulp."""
    from jax.experimental.pallas import triton as pltriton

    [out] = pltriton.elementwise_inline_asm(
        "div.rn.f32 $0, $1, $2;",
        args=[x, y],
        constraints="=f,f,f",
        pack=1,
        result_shape_dtypes=[jax.ShapeDtypeStruct(x.shape, x.dtype)],
    )
    return out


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
    if v0.ndim != 2 or v0.shape[0] != structure.n_neurons:
        raise ValueError(f"v0 has shape {v0.shape}; expected ({structure.n_neurons}, batch)")
    check_block(block)
    consts, h = kernel_constants(structure, params, dt, solver, "fused_simulate")
    u = np.asarray(np.zeros(0) if inputs_mv is None else inputs_mv, np.float32)
    if u.shape not in ((0,), (structure.n_inputs,)):
        raise ValueError(f"fused_simulate: inputs_mv must have shape ({structure.n_inputs},)")
    n, batch = v0.shape
    padded = -(-batch // block) * block
    w = particle_rows(params.w, structure.n_synapses, batch, padded)
    gap_w = particle_rows(params.gap_w, structure.n_gap_junctions, batch, padded)
    v = particle_rows(v0, n, batch, padded)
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
        compiler_params=None if interpret else triton_params(block),
    )(w, gap_w, v)
    return out[:n, :batch]


def _kernel(w_ref, gap_w_ref, v_ref, out_ref, *, structure, consts, u, h, n_ticks, solver):
    """One block of particles: every row a (block,) vector, the edge lists unrolled."""
    n = structure.n_neurons
    w = [w_ref[k, :] for k in range(structure.n_synapses)]
    gap_w = [gap_w_ref[k, :] for k in range(structure.n_gap_junctions)]
    step = network_tick(structure, consts, h, solver, w, gap_w)
    v0 = [v_ref[i, :] for i in range(n)]
    forced = dict(zip(structure.inputs, u, strict=False)) if len(u) else {}
    held = {i: jnp.full_like(v0[0], np.float32(x)) for i, x in forced.items()}

    def tick(_, v):
        return tuple(step(list(v), held))

    v = jax.lax.fori_loop(0, n_ticks, tick, tuple(v0))
    for i in range(n):
        out_ref[i, :] = v[i]
