"""The fused multi-tick Pallas kernel (run through Pallas' interpreter on the CPU) against the
scanned ltc_step."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wormjax.circuit import compile_circuit
from wormjax.data import authors_file
from wormjax.dynamics import Solver, fused_simulate, ltc_step, reset_potentials
from wormjax.io import read_bnn
from wormjax.tasks.legacy_parking import bind_park


@pytest.fixture(scope="module")
def population():
    st, p = compile_circuit(bind_park(read_bnn(authors_file("opt_1.bnn"))))
    batch = 70  # not a multiple of the block: the padding is cut off
    scale = jax.random.uniform(jax.random.key(0), (p.w.shape[0], batch), minval=0.5, maxval=1.5)
    q = type(p)(**{**p.__dict__, "w": p.w[:, None] * scale})
    u = np.linspace(-60.0, -20.0, st.n_inputs).astype(np.float32)
    return st, q, reset_potentials(st, q), u


@pytest.mark.parametrize("solver", [Solver(unfolds=6), Solver(unfolds=2, sigmoid="per_neuron")])
def test_fused_kernel_matches_the_scanned_step(population, solver):
    st, q, v0, u = population
    ticks = 5

    def tick(v, _):
        return ltc_step(st, q, v, jnp.asarray(u), 0.01, solver), None

    expected = jax.lax.scan(tick, v0, None, length=ticks)[0]
    got = fused_simulate(st, q, v0, u, 0.01, ticks, solver, block=32, interpret=True)
    assert got.shape == expected.shape == (st.n_neurons, 70)
    # float32 rounding only (the order of operations is the same; fusion may differ by an ulp).
    np.testing.assert_allclose(np.asarray(got), np.asarray(expected), atol=2e-3, rtol=0)
    assert float(jnp.max(jnp.abs(got - v0))) > 1.0  # it moved


def test_fused_kernel_rejects_what_it_cannot_compile(population):
    st, q, v0, u = population
    with pytest.raises(ValueError, match="semi_implicit"):
        fused_simulate(st, q, v0, u, 0.01, 2, Solver("euler"), interpret=True)
    with pytest.raises(ValueError, match="power of 2"):
        fused_simulate(st, q, v0, u, 0.01, 2, block=48, interpret=True)
    with pytest.raises(ValueError, match="inputs_mv"):
        fused_simulate(st, q, v0, u[:2], 0.01, 2, interpret=True)
    traced_cm = jax.jit(
        lambda cm: fused_simulate(st, type(q)(**{**q.__dict__, "cm": cm}), v0, u, 0.01, 2)
    )
    with pytest.raises(ValueError, match="concrete"):
        traced_cm(q.cm)


def test_network_tick_with_its_own_division_is_the_same_tick(population):
    """network_tick's ``divide`` (the GPU kernels' IEEE division) computes the same numbers as its
    default where the division is XLA's (here: plain JAX on the CPU, no kernel)."""
    from wormjax.dynamics.fused import kernel_constants, network_tick

    st, q, v0, u = population
    solver = Solver(unfolds=2)
    consts, h = kernel_constants(st, q, 0.01, solver, "test")
    w, gap_w = list(q.w), list(jnp.broadcast_to(q.gap_w[:, None], (st.n_gap_junctions, 70)))
    forced = {i: jnp.full((70,), x) for i, x in zip(st.inputs, u, strict=True)}
    rows = list(v0)
    plain = network_tick(st, consts, h, solver, w, gap_w)(rows, forced)
    own = network_tick(st, consts, h, solver, w, gap_w, lambda x, y: x / y)(rows, forced)
    np.testing.assert_array_equal(np.stack(own), np.stack(plain))
    expected = ltc_step(st, q, v0, jnp.asarray(u), 0.01, solver)
    np.testing.assert_allclose(np.stack(plain), np.asarray(expected), atol=1e-4, rtol=0)
