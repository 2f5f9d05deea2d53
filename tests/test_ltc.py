import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wormjax.circuit import Circuit, Role, compile_circuit
from wormjax.data import authors_file
from wormjax.dynamics import (
    Solver,
    ltc_step,
    reset_potentials,
    simulate,
    vector_field,
)
from wormjax.io import read_bnn

SOLVERS = [Solver("semi_implicit"), Solver("euler", 4), Solver("rk4", 2)]


def chain(w: float = 1.0) -> Circuit:
    c = Circuit(name="chain")
    for name, role in [
        ("s", Role.SENSORY),
        ("a", Role.INTER),
        ("b", Role.COMMAND),
        ("m", Role.MOTOR),
    ]:
        c = c.add_neuron(name, role)
    c = c.add_neuron("k", Role.CONSTANT, clamp_mv=-20.0)
    c = c.add_synapse("s", "a", "gap_junction", w)
    c = c.add_synapse("a", "b", "excitatory", w)
    c = c.add_synapse("b", "m", "inhibitory", w)
    c = c.add_synapse("k", "a", "excitatory", 0.3 * w)
    c = c.add_synapse("b", "b", "excitatory", 0.5 * w)
    return c


@pytest.fixture(scope="module")
def opt1():
    return compile_circuit(read_bnn(authors_file("opt_1.bnn")))


@pytest.mark.parametrize("solver", SOLVERS, ids=lambda s: s.method)
def test_zero_weights_relax_monotonically_to_leak(solver):
    st, p = compile_circuit(chain(w=0.0))
    v = jnp.array([-20.0, 10.0, -90.0, -50.0, -20.0])
    prev = np.abs(np.asarray(v) + 70.0)
    for _ in range(20):
        v = ltc_step(st, p, v, jnp.array([-20.0]), 0.01, solver)
        dist = np.abs(np.asarray(v) + 70.0)
        free = [1, 2, 3]  # not forced, not clamped
        assert np.all(dist[free] <= prev[free] + 1e-6)
        prev = dist
    assert np.asarray(v)[4] == -20.0  # constant stays clamped


def test_solvers_agree_for_small_steps():
    st, p = compile_circuit(chain())
    v0 = reset_potentials(st, p)
    u = jnp.full((200, 1), -30.0)
    ref = simulate(st, p, v0, u, 0.01, Solver("rk4", 4))
    for solver in (Solver("semi_implicit", 400), Solver("euler", 400)):  # first order: O(h)
        out = simulate(st, p, v0, u, 0.01, solver)
        np.testing.assert_allclose(out, ref, atol=0.05)
    coarse = simulate(st, p, v0, u, 0.01, Solver("semi_implicit", 1))
    assert np.abs(coarse - ref).max() > np.abs(out - ref).max()  # refining helps
    rk = simulate(st, p, v0, u, 0.01, Solver("rk4", 1))
    np.testing.assert_allclose(rk, ref, atol=0.1)  # 4th order: 0.035 mV off at h = 10 ms


def test_vector_field_matches_eq1_by_hand():
    st, p = compile_circuit(chain())
    v = jnp.array([-30.0, -50.0, -35.0, -60.0, -20.0])
    g = lambda x: 1 / (1 + np.exp(-0.5 * (x + 40)))  # noqa: E731
    vn = np.asarray(v, np.float64)
    i_leak = 1.0 * (-70.0 - vn)
    i = i_leak.copy()
    i[1] += 1.0 * (vn[0] - vn[1]) + 0.3 * g(vn[4]) * (0.0 - vn[1])
    i[0] += 1.0 * (vn[1] - vn[0])
    i[2] += 1.0 * g(vn[1]) * (0.0 - vn[2]) + 0.5 * g(vn[2]) * (0.0 - vn[2])
    i[3] += 1.0 * g(vn[2]) * (-90.0 - vn[3])
    np.testing.assert_allclose(vector_field(st, p, v), i / 0.05, rtol=1e-5)


def test_forced_inputs_and_shape_errors():
    st, p = compile_circuit(chain())
    v = ltc_step(st, p, reset_potentials(st, p), jnp.array([-10.0]), 0.01)
    assert v.shape == (5,)
    with pytest.raises(ValueError, match="input neurons"):
        ltc_step(st, p, reset_potentials(st, p), jnp.array([-10.0, 1.0]), 0.01)
    with pytest.raises(ValueError, match="Unknown solver"):
        Solver("midpoint")
    with pytest.raises(ValueError, match="unfolds"):
        Solver("euler", 0)


def test_jit_equals_eager_and_vmap_equals_stack(opt1):
    st, p = opt1
    keys = jax.random.split(jax.random.key(0), 8)
    ps = jax.vmap(
        lambda k: jax.tree_util.tree_map(lambda x: x * (1 + 0.1 * jax.random.normal(k, x.shape)), p)
    )(keys)
    v0 = reset_potentials(st, p)
    batched = jax.vmap(lambda q: simulate(st, q, v0, None, 0.01, n_steps=50))(ps)
    for i in range(8):
        q = jax.tree_util.tree_map(lambda x: x[i], ps)
        single = simulate(st, q, v0, None, 0.01, n_steps=50)
        np.testing.assert_allclose(batched[i], single, atol=1e-4)
    with jax.disable_jit():
        eager = simulate(st, p, v0, None, 0.01, n_steps=5)
    np.testing.assert_allclose(eager, simulate(st, p, v0, None, 0.01, n_steps=5), atol=1e-4)


def test_segment_sum_aggregation_matches_ordered(opt1):
    st, p = opt1
    v0 = reset_potentials(st, p)
    for method in ("semi_implicit", "rk4"):
        a = simulate(st, p, v0, None, 0.01, Solver(method, 2, "ordered"), n_steps=300)
        b = simulate(st, p, v0, None, 0.01, Solver(method, 2, "segment_sum"), n_steps=300)
        np.testing.assert_allclose(a, b, atol=1e-3)


def test_float64_when_x64_enabled():
    enable_x64 = getattr(jax, "enable_x64", None)
    if enable_x64 is None:  # older jax
        from jax.experimental import enable_x64
    with enable_x64(True):
        st, p = compile_circuit(chain())
        assert p.w.dtype == jnp.float64
        v = ltc_step(st, p, reset_potentials(st, p), jnp.array([-10.0]), 0.01)
        assert v.dtype == jnp.float64


@pytest.mark.parametrize(
    "solver",
    SOLVERS + [Solver("semi_implicit", 1, "segment_sum")],
    ids=lambda s: f"{s.method}-{s.aggregation}",
)
def test_particles_on_trailing_axis_equal_vmap_and_single(opt1, solver):
    st, p = opt1
    n = 6
    keys = jax.random.split(jax.random.key(3), n)
    w = jax.vmap(lambda k: p.w * jax.random.uniform(k, p.w.shape, minval=0.8, maxval=1.2))(keys)
    v0 = reset_potentials(st, p)
    # trailing layout: w (synapses, n), v (neurons, n)
    trailing = type(p)(**{**p.__dict__, "w": w.T})
    v_tr = reset_potentials(st, trailing)
    assert v_tr.shape == (st.n_neurons, n)
    out_tr = simulate(st, trailing, v_tr, None, 0.01, solver, n_steps=100)
    assert out_tr.shape == (101, st.n_neurons, n)
    one = lambda wi: simulate(
        st,
        type(p)(**{**p.__dict__, "w": wi}),
        v0,
        None,
        0.01,
        solver,  # noqa: E731
        n_steps=100,
    )
    out_vm = jax.vmap(one)(w)
    np.testing.assert_array_equal(np.moveaxis(np.asarray(out_tr), -1, 0), np.asarray(out_vm))
    np.testing.assert_array_equal(np.asarray(out_vm[2]), np.asarray(one(w[2])))


def test_wrong_state_shape_is_a_clear_error(opt1):
    st, p = opt1
    with pytest.raises(ValueError, match="28 neurons"):
        ltc_step(st, p, jnp.zeros(27), None, 0.01)


def test_per_neuron_sigmoid_is_bit_identical_when_mu_and_sigma_are_shared():
    from wormjax.dynamics import shared_sigmoid_problems

    st, p = compile_circuit(read_bnn(authors_file("opt_1.bnn")))
    assert shared_sigmoid_problems(st, p) == []
    w = p.w[:, None] * jnp.linspace(0.5, 1.5, 7)[None, :]
    q = type(p)(**{**p.__dict__, "w": w})
    v = jnp.full((st.n_neurons, 7), -35.0)  # near mu, where the sigmoids are not ~0
    u = jnp.full((st.n_inputs, 7), -30.0)
    for unfolds in (1, 6):
        a = ltc_step(st, q, v, u, 0.01, Solver(unfolds=unfolds))
        b = ltc_step(st, q, v, u, 0.01, Solver(unfolds=unfolds, sigmoid="per_neuron"))
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    # A neuron whose outgoing synapses differ in mu is reported (by name), and the results differ.
    pre = np.asarray(st.syn_pre)
    neuron = int(pre[np.argmax([np.sum(pre == n) for n in pre])])  # one with several synapses
    last = int(np.flatnonzero(pre == neuron)[-1])
    r = type(p)(**{**q.__dict__, "mu_mv": q.mu_mv.at[last].set(-30.0)})
    assert shared_sigmoid_problems(st, r) == [
        f"{st.names[neuron]}: its outgoing synapses differ in mu_mv"
    ]
    a = ltc_step(st, r, v, u, 0.01, Solver())
    b = ltc_step(st, r, v, u, 0.01, Solver(sigmoid="per_neuron"))
    assert not np.array_equal(np.asarray(a), np.asarray(b))


def test_solver_rejects_an_unknown_sigmoid():
    with pytest.raises(ValueError, match="sigmoid"):
        Solver(sigmoid="per_axon")


def test_sigmoid_conductance_gradient_is_finite_where_exp_overflows():
    """A slope of 2 /mV 60 mV under the threshold makes exp(-x) overflow float32: the value is the
    formula's (0), and the derivative g (1 - g) is 0, not inf / inf = NaN (which poisoned whole
    back-propagated arm episodes)."""
    from wormjax.dynamics.ltc import sigmoid_conductance

    v = jnp.array([-70.0, -45.0, -40.0, 10.0], jnp.float32)
    mu, sigma = jnp.float32(-10.0), jnp.float32(2.0)
    g = sigmoid_conductance(v, mu, sigma)
    np.testing.assert_array_equal(
        np.asarray(g), np.asarray(1.0 / (1.0 + jnp.exp(-sigma * (v - mu))))
    )
    grad = jax.grad(lambda v: jnp.sum(sigmoid_conductance(v, mu, sigma)))(v)
    assert np.all(np.isfinite(np.asarray(grad)))
    assert float(grad[0]) == 0.0
    expected = sigma * g * (1.0 - g)
    np.testing.assert_allclose(np.asarray(grad), np.asarray(expected), rtol=1e-6)
