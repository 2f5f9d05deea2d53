import dataclasses
import textwrap

import pytest
from conftest import PARKING_DESIGN

from wormjax.circuit import Circuit, Role, SynapseType, compile_circuit
from wormjax.design import (
    Action,
    Observation,
    Relation,
    TaskDescription,
    TaskError,
    Trigger,
    apply_operator,
    build_circuit,
    design_sparsity,
    load_task,
    primitive_order,
    task_from_dict,
)
from wormjax.io import read_circuit_json, write_circuit_json

PARKING = PARKING_DESIGN


def pair() -> Circuit:
    return Circuit(name="pair").add_neuron("X", Role.INTER).add_neuron("Y", Role.INTER)


EXPECTED = {
    "excitation": [("X", "Y", "excitatory")],
    "inhibition": [("X", "Y", "inhibitory")],
    "coupling": [("X", "Y", "gap_junction")],
    "sequencing": [("X", "Y", "excitatory"), ("Y", "X", "inhibitory")],
    "conservation": [("X", "Y", "excitatory"), ("Y", "X", "excitatory")],
    "selection": [("X", "Y", "inhibitory"), ("Y", "X", "inhibitory")],
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_operator_structure_and_provenance(name):
    c = apply_operator(pair(), name, "X", "Y", rule=1, reason="because")
    got = [(c.neurons[s.pre].name, c.neurons[s.post].name, s.kind.value) for s in c.synapses]
    assert got == EXPECTED[name]
    for pre, post, kind in EXPECTED[name]:
        assert c.why(pre, post, kind) == f"{name} operator (rule 1): because"
    assert all(s.operator == name and s.rule == 1 for s in c.synapses)


def test_self_conservation_and_unknown_operator():
    c = apply_operator(pair(), "self_conservation", "X", 1.5)
    assert [(s.pre, s.post, s.kind, s.w) for s in c.synapses] == [
        (0, 0, SynapseType.EXCITATORY, 1.5)
    ]
    with pytest.raises(ValueError, match="known: .*sequencing"):
        apply_operator(pair(), "seqencing", "X", "Y")


def test_sequencing_back_weight():
    c = apply_operator(pair(), "sequencing", "X", "Y", 2.0, 4.0)
    assert [s.w for s in c.synapses] == [2.0, 4.0]


@pytest.fixture(scope="module")
def parking():
    return build_circuit(load_task(PARKING))


def test_parking_task_is_built_by_the_rules(parking):
    c = parking
    roles = {r: [c.neurons[i].name for i in c.neurons_with_role(r)] for r in Role}
    assert roles[Role.COMMAND] == [
        "back_up",
        "reverse_right",
        "back_straight",
        "reverse_left",
        "align",
        "stop",
    ]
    assert roles[Role.SENSORY] == ["x", "y", "theta"]
    assert roles[Role.MOTOR] == ["backward", "turn_right", "turn_left"]
    assert len(roles[Role.INTER]) == 6 and len(roles[Role.CONSTANT]) == 6
    # Rule 1: a sequencing chain, stop persists
    for a, b in zip(roles[Role.COMMAND], roles[Role.COMMAND][1:]):
        assert c.why(a, b, "excitatory").startswith("sequencing operator (rule 1)")
        assert c.why(b, a, "inhibitory").startswith("sequencing operator (rule 1)")
    assert c.why("stop", "stop", "excitatory").startswith("self_conservation operator (rule 1)")
    # Rule 2, 3, 4, 5
    assert c.why("t_level", "reverse_right", "excitatory").startswith(
        "excitation operator (rule 2)"
    )
    assert c.why("p_turn_in", "t_level", "gap_junction").startswith("coupling operator (rule 3)")
    assert c.why("theta", "t_turned_in", "gap_junction").startswith("coupling operator (rule 4)")
    assert c.find_synapse("theta", "t_level", "gap_junction") is None  # theta feeds turns only
    assert c.why("reverse_right", "turn_right", "excitatory").startswith(
        "excitation operator (rule 5)"
    )
    assert c.why("stop", "backward", "inhibitory").startswith("inhibition operator (rule 5)")
    # each sensory neuron only couples to interneurons
    for s in c.synapses:
        if c.neurons[s.pre].role is Role.SENSORY:
            assert s.kind is SynapseType.GAP_JUNCTION and c.neurons[s.post].role is Role.INTER
    assert all(n.rule in (1, 2, 3, 4, 5) for n in c.neurons)
    compile_circuit(c)


def test_sparsity_report(parking):
    sp = design_sparsity(parking)
    assert sp["synapses"] == 48 and sp["neurons"] == 25
    assert sp["all_pairs"] == pytest.approx(1 - 48 / 625)
    # 10 inputs x 6 triggers + 6 x 6 + 6 x 6 + 6 x 3 = 150
    assert sp["layered_dense_synapses"] == 150
    assert sp["layered"] == pytest.approx(1 - 48 / 150)
    assert "layered" in sp["definition"]


def test_native_format_keeps_operators_and_rules(parking, tmp_path):
    write_circuit_json(parking, tmp_path / "p.json")
    back = read_circuit_json(tmp_path / "p.json")
    assert back == parking
    assert back.why("x", "t_level", "gap_junction") == parking.why("x", "t_level", "gap_junction")


def test_python_dataclass_equals_toml(parking):
    t = load_task(PARKING)
    again = dataclasses.replace(t, source="")
    assert build_circuit(again) == parking
    assert primitive_order(t)[0] == "back_up"


def _task(**changes) -> TaskDescription:
    base = TaskDescription(
        name="t",
        primitives=("a", "b"),
        relations=(Relation("temporal", "a", "b"),),
        triggers=(Trigger("ta", "a"), Trigger("tb", "b")),
        observations=(Observation("s", ("ta",)),),
        actions=(Action("m", excited_by=("a",), inhibited_by=("b",)),),
    )
    return dataclasses.replace(base, **changes)


@pytest.mark.parametrize(
    "changes, match",
    [
        (
            {"relations": (Relation("temporal", "a", "c"),)},
            r"relations\[0\].second: unknown primitive 'c'",
        ),
        ({"relations": (Relation("before", "a", "b"),)}, r"relations\[0\].kind"),
        (
            {"observations": (Observation("s", ()),)},
            r"observations\[0\] \('s'\): a sensor with no pathway",
        ),
        (
            {"observations": (Observation("s", ("tx",)),)},
            r"observations\[0\].pathways\[0\]: unknown trigger 'tx'",
        ),
        (
            {"relations": (Relation("temporal", "a", "b"), Relation("temporal", "b", "a"))},
            r"cycle .*relations\[0\] \(a -> b\), relations\[1\] \(b -> a\)",
        ),
        ({"actions": (Action("a"),)}, r"actions\[0\]: name 'a' is already used by primitives\[0\]"),
        ({"triggers": (Trigger("ta", "a"),)}, r"no trigger"),
        (
            {"actions": (Action("m", excited_by=("a",), inhibited_by=("a",)),)},
            "both excite and inhibit",
        ),
        (
            {"triggers": (Trigger("ta", "a", ("nope",)), Trigger("tb", "b"))},
            r"triggers\[0\].signals\[0\]: unknown parameter or pulse 'nope'",
        ),
    ],
)
def test_bad_task_descriptions_name_the_entry(changes, match):
    with pytest.raises(TaskError, match=match):
        build_circuit(_task(**changes))


def test_bad_toml_names_the_key(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(
        textwrap.dedent("""
        name = "x"
        primitives = ["a"]
        [[triggers]]
        name = "ta"
        primitve = "a"
    """)
    )
    with pytest.raises(
        TaskError, match=r"bad.toml: triggers\[0\].primitve: unknown key. Did you mean 'primitive'"
    ):
        load_task(path)
    path.write_text('name = "x"\nprimitives = ["a"]\ncolour = 3\n')
    with pytest.raises(TaskError, match="colour: unknown key"):
        load_task(path)
    path.write_text('name = "x"\nprimitives = [\n')
    with pytest.raises(TaskError, match="invalid TOML"):
        load_task(path)
    with pytest.raises(TaskError, match="no such task file"):
        load_task(tmp_path / "missing.toml")
    assert task_from_dict({"name": "y", "primitives": ["a"]}).primitives == ("a",)


def test_latched_sequence_builds_latches_ended_by_successors():
    from wormjax.design import latched_sequence

    c = Circuit(name="seq")
    for n in ("t_a", "t_b", "t_c"):
        c = c.add_neuron(n, Role.INTER)
    for n in ("a", "b", "c"):
        c = c.add_neuron(n, Role.COMMAND)
    c = latched_sequence(c, ("a", "b", "c"), ("t_a", "t_b", "t_c"), w_back=3.0)
    exc, inh = SynapseType.EXCITATORY, SynapseType.INHIBITORY
    # 2 x 2 sequencing + 3 self + 1 late-ends-early + 3 triggers
    assert c.n_synapses == 11
    assert c.synapses[c.find_synapse("b", "a", inh)].w == 3.0
    assert c.synapses[c.find_synapse("c", "a", inh)].w == 2.0  # a later one ends an early one
    assert c.find_synapse("c", "b", inh) is not None and c.find_synapse("a", "a", exc) is not None
    assert c.synapses[c.find_synapse("t_a", "a", exc)].w == 0.6
    assert c.synapses[c.find_synapse("t_c", "c", exc)].w == 0.3
    assert all(s.rule in (1, 2) and s.origin for s in c.synapses)
    with pytest.raises(ValueError, match="3 primitives but 2 triggers"):
        latched_sequence(c, ("a", "b", "c"), ("t_a", "t_b"))
