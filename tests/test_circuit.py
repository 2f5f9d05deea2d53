import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wormjax.circuit import (
    Circuit,
    Role,
    SynapseType,
    compile_circuit,
    count_trainable,
    params_to_circuit,
    ravel_trainable,
    trainable_mask,
    unravel_trainable,
)


def small_circuit() -> Circuit:
    c = Circuit(name="toy")
    c = c.add_neuron("s", Role.SENSORY)
    c = c.add_neuron("a", Role.INTER, trainable={"cm"})
    c = c.add_neuron("b", Role.COMMAND)
    c = c.add_neuron("m", Role.MOTOR)
    c = c.add_neuron("k", Role.CONSTANT, clamp_mv=-20.0)
    c = c.add_synapse("s", "a", SynapseType.GAP_JUNCTION, 0.5, origin="coupling (rule 4)")
    c = c.add_synapse("a", "b", "excitatory", 1.0, origin="excitation (rule 2)")
    c = c.add_synapse("b", "m", "inhibitory", 0.7, trainable={"w", "mu"})
    c = c.add_synapse("k", "b", "excitatory", 0.2)
    return c


def test_build_and_lookups():
    c = small_circuit()
    assert c.n_neurons == 5 and c.n_synapses == 4
    assert c.index("b") == 2
    assert c.neurons_with_role("constant") == (4,)
    assert c.why("a", "b", "excitatory") == "excitation (rule 2)"
    assert c.why("a", "s", SynapseType.GAP_JUNCTION) == "coupling (rule 4)"  # ends unordered
    assert c.synapses[2].erev_mv == -90.0 and c.synapses[1].erev_mv == 0.0
    assert c.sparsity() == pytest.approx(1 - 3 / 25)
    with pytest.raises(KeyError, match="known"):
        c.index("nope")


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda c: c.add_neuron("a"), "used twice"),
        (lambda c: c.add_synapse("a", "b", "excitatory", 0.3), "duplicates"),
        (lambda c: c.add_synapse("a", "s", "gap_junction", 0.3), "duplicates"),
        (lambda c: c.add_synapse("a", "b", "excitatory", -1.0), ">= 0"),
        (lambda c: c.add_synapse("a", "a", "gap_junction", 1.0), "two different"),
        (lambda c: c.add_neuron("z", "constant"), "clamp_mv"),
        (lambda c: c.add_neuron("z", cm=0.0), "cm must be > 0"),
        (lambda c: c.add_neuron("z", trainable={"w"}), "unknown trainable"),
        (lambda c: c.add_neuron("z", role="dancer"), "dancer"),
    ],
)
def test_invalid_edits_raise(edit, match):
    with pytest.raises(ValueError, match=match):
        edit(small_circuit())


def test_inhibitory_and_gap_junction_between_same_pair_are_distinct():
    c = (
        small_circuit()
        .add_synapse("a", "b", "inhibitory", 0.1)
        .add_synapse("a", "b", "gap_junction", 0.1)
    )
    assert c.n_synapses == 6


def test_compile_structure_and_params():
    c = small_circuit()
    st, p = compile_circuit(c)
    assert st.n_neurons == 5
    assert (st.syn_pre, st.syn_post) == ((1, 2, 4), (2, 3, 2))
    assert (st.gap_a, st.gap_b) == ((0,), (1,))
    assert st.clamped == (4,) and st.inputs == (0,) and st.motor == (3,)
    hash(st)  # static argument under jit
    assert p.w.shape == (3,) and p.gap_w.shape == (1,) and p.cm.shape == (5,)
    assert p.w.dtype == jnp.float32
    np.testing.assert_array_equal(p.erev_mv, [0.0, -90.0, 0.0])
    # b hears a (chem 0), then k (chem 2); a hears s through the junction (edge S + 0).
    assert st.incoming[2] == (0, 2) and st.incoming[1] == (3,) and st.incoming[0] == (4,)


def test_trainable_mask_flatten_roundtrip():
    c = small_circuit()
    _, p = compile_circuit(c)
    mask = trainable_mask(c)
    # w of 3 chemical + 1 gap, mu of one synapse, cm of neuron a
    assert count_trainable(mask) == 6
    vec = ravel_trainable(p, mask)
    assert vec.shape == (6,)
    new = unravel_trainable(vec + 1.0, p, mask)
    np.testing.assert_allclose(new.w, p.w + 1.0)
    np.testing.assert_allclose(new.mu_mv, p.mu_mv.at[1].add(1.0))
    np.testing.assert_allclose(new.cm, p.cm.at[1].add(1.0))
    np.testing.assert_array_equal(new.sigma_per_mv, p.sigma_per_mv)
    # jit and vmap
    batch = jnp.stack([vec, vec * 2])
    out = jax.jit(jax.vmap(lambda v: unravel_trainable(v, p, mask)))(batch)
    assert out.w.shape == (2, 3)
    with pytest.raises(ValueError, match="selects 6"):
        unravel_trainable(jnp.zeros(5), p, mask)


def test_params_to_circuit_writes_back():
    c = small_circuit()
    st, p = compile_circuit(c)
    p2 = unravel_trainable(ravel_trainable(p, trainable_mask(c)) * 0.5, p, trainable_mask(c))
    c2 = params_to_circuit(c, p2)
    assert c2.synapses[1].w == pytest.approx(0.5)
    assert c2.neurons[1].cm == pytest.approx(0.025)
    assert c2.synapses[1].origin == c.synapses[1].origin
    _, p3 = compile_circuit(c2)
    for a, b in zip(jax.tree_util.tree_leaves(p2), jax.tree_util.tree_leaves(p3)):
        np.testing.assert_allclose(a, b)


def test_shape_synapse_sets_one_sigmoid_and_names_a_missing_synapse():
    c = Circuit(name="two").add_neuron("a").add_neuron("b")
    c = c.add_synapse("a", "b", SynapseType.EXCITATORY, 1.0)
    c = c.add_synapse("b", "a", SynapseType.INHIBITORY, 1.0)
    shaped = c.shape_synapse("a", "b", SynapseType.EXCITATORY, -30.0, 0.2)
    assert (shaped.synapses[0].mu_mv, shaped.synapses[0].sigma_per_mv) == (-30.0, 0.2)
    assert shaped.synapses[1] == c.synapses[1]
    with pytest.raises(KeyError, match="No inhibitory synapse a->b in 'two'"):
        c.shape_synapse("a", "b", SynapseType.INHIBITORY, -30.0, 0.2)


def test_transfer_params_carries_a_trained_set_over_to_a_design_that_adds_to_it():
    from wormjax.circuit.compiled import transfer_params

    c = small_circuit()
    _, p = compile_circuit(c)
    mask = trainable_mask(c)
    trained = unravel_trainable(ravel_trainable(p, mask) * 0.5 + 0.25, p, mask)
    # a new synapse between old neurons, a new neuron, a synapse into it
    bigger = c.add_synapse("a", "m", "excitatory", 0.9).add_neuron("n", Role.INTER)
    bigger = bigger.add_synapse("b", "n", "inhibitory", 0.3)
    _, q = compile_circuit(bigger)
    out = transfer_params(c, trained, bigger, q)
    # everything the small circuit has, from its trained set; the additions keep their values
    np.testing.assert_allclose(np.asarray(out.w)[:3], np.asarray(trained.w))
    np.testing.assert_allclose(np.asarray(out.w)[3:], [0.9, 0.3])
    np.testing.assert_allclose(np.asarray(out.mu_mv)[:3], np.asarray(trained.mu_mv))
    np.testing.assert_allclose(np.asarray(out.gap_w), np.asarray(trained.gap_w))
    np.testing.assert_allclose(np.asarray(out.cm)[:5], np.asarray(trained.cm))
    assert float(out.cm[5]) == float(q.cm[5])
    # and back: what only the bigger design has is dropped
    back = transfer_params(bigger, out, c, p)
    for a, b in zip(jax.tree_util.tree_leaves(back), jax.tree_util.tree_leaves(trained)):
        np.testing.assert_allclose(a, b)
