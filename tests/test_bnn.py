import dataclasses

import pytest

from wormjax.circuit import Role, SynapseType
from wormjax.data import AUTHORS_NETWORKS, authors_file
from wormjax.io import (
    CircuitFileError,
    CircuitFileWarning,
    format_bnn,
    load_circuit,
    parse_bnn,
    read_bnn,
    read_circuit_json,
    save_circuit,
    write_bnn,
    write_circuit_json,
)

GOOD = """# a tiny network
size 4
cm 0 0.05
cm 1 0.1
const 3 -20
ex 0 1 0.5
inh 1 2 1.25
gj 2 0 0.3
"""


def test_parse_good_file():
    c = parse_bnn(GOOD, "tiny.bnn")
    assert c.name == "tiny" and c.n_neurons == 4
    assert c.neurons[1].cm == 0.1 and c.neurons[2].cm == 0.05
    assert c.neurons[3].role is Role.CONSTANT and c.neurons[3].clamp_mv == -20.0
    assert [s.kind for s in c.synapses] == [
        SynapseType.EXCITATORY,
        SynapseType.INHIBITORY,
        SynapseType.GAP_JUNCTION,
    ]
    assert c.synapses[1].erev_mv == -90.0
    assert c.why(0, 1, "excitatory") == "tiny.bnn:6"


def test_def_lines_stand_in_for_numbers():
    c = parse_bnn("def N 3\ndef W 0.7\nsize N\nex 0 2 W\n")
    assert c.n_neurons == 3 and c.synapses[0].w == 0.7


@pytest.mark.parametrize(
    "text, line, match",
    [
        ("size 3\nex 0 1\n", 2, "takes 3 value"),
        ("size 3\nfoo 0 1 2\n", 2, "unknown keyword 'foo'"),
        ("size 3\nex 0 3 1.0\n", 2, "out of range 0..2"),
        ("size 3\nex 0 1 1.0\nex 0 1 0.5\n", 3, "duplicate ex synapse 0 -> 1"),
        ("size 3\ngj 0 1 1.0\ngj 1 0 0.5\n", 3, "duplicate gj"),
        ("size 3\ngj 0 1 1.0\ngj 1 0 1.0\ngj 0 1 1.0\n", 4, "duplicate gj"),
        ("size 3\nex 0 x 1.0\n", 2, "not a number"),
        ("ex 0 1 1.0\nsize 3\n", 1, "before the 'size N'"),
        ("size 3\nsize 4\n", 2, "second 'size'"),
        ("size 3\ncm 1 0\n", 2, "capacitance must be > 0"),
        ("size 3\nex 0 1 -1\n", 2, ">= 0"),
        ("size 3\nex 0 1 nan\n", 2, "finite"),
        ("size 3\nex 0 1 1.0\nex 1 2 0.", 3, "no newline at its end"),  # cut mid-number
        ("size 3\nex 0 1 1.0\nex 1 2", 3, "truncated"),  # cut mid-line
        ("size 3\nex 1 2\n", 2, "takes 3 value"),
        ("size 3\nex 0 1 1e39\n", 2, "overflows float32"),
        ("size 3\ncm 0 1e-50\n", 2, "capacitance must be > 0 in float32"),
        ("size 100001\n", 1, "more than the 100,000 neurons"),
    ],
)
def test_strict_errors_name_file_and_line(text, line, match):
    with pytest.raises(CircuitFileError, match=match) as info:
        parse_bnn(text, "bad.bnn")
    assert info.value.line == line
    assert str(info.value).startswith(f"bad.bnn:{line}: ")


def test_lenient_mode_skips_with_warning_and_keeps_first_duplicate():
    text = "size 3\nex 0 1 1.0\nbogus line here\nex 0 1 0.5\nex 0 9 1.0\nex 1 2 0.25\n"
    with pytest.warns(CircuitFileWarning) as record:
        c = parse_bnn(text, "l.bnn", lenient=True)
    assert len(record) == 3
    assert [str(r.message).split(":")[1] for r in record] == ["3", "4", "5"]
    assert [(s.pre, s.post, s.w) for s in c.synapses] == [(0, 1, 1.0), (1, 2, 0.25)]


def test_gap_junction_listed_both_ways_is_one_junction():
    c = parse_bnn("size 4\ngj 3 1 0.6\nex 0 1 1\ngj 1 3 0.6\n")
    gaps = c.synapses_of_type("gap_junction")
    assert len(gaps) == 1 and (gaps[0].pre, gaps[0].post) == (3, 1)
    assert c.n_synapses == 2


@pytest.mark.parametrize(
    "content, match",
    [
        (b"", "empty"),
        (b"  \n\n", "empty"),
        (b"size 3\x00\x01\x02", "binary"),
        (b"\xff\xfe\x00s", "binary"),
        (b"# only a comment\n", "no 'size N'"),
        (b"size 3\n\xe9x 0 1 1\n", "not UTF-8"),
    ],
)
def test_empty_binary_truncated_files(tmp_path, content, match):
    path = tmp_path / "x.bnn"
    path.write_bytes(content)
    with pytest.raises(CircuitFileError, match=match) as info:
        read_bnn(path)
    assert str(path) in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(CircuitFileError, match="no such"):
        read_bnn(tmp_path / "nope.bnn")
    with pytest.raises(CircuitFileError, match="no such"):
        load_circuit(tmp_path / "nope.bnn")


def _same(a, b):
    strip = lambda c: [dataclasses.replace(x, origin="") for x in c]  # noqa: E731
    return strip(a.neurons) == strip(b.neurons) and strip(a.synapses) == strip(b.synapses)


@pytest.mark.parametrize("net", AUTHORS_NETWORKS)
@pytest.mark.parametrize("gaps", ["once", "both"])
def test_bnn_round_trip_of_every_shipped_network(net, gaps, tmp_path):
    lenient = net == "narm_release_8"
    with pytest.warns(CircuitFileWarning) if lenient else _no_warning():
        c = read_bnn(authors_file(f"{net}.bnn"), lenient=lenient)
    path = tmp_path / f"{net}.bnn"
    write_bnn(c, path, gap_junctions=gaps)
    again = read_bnn(path)  # strict: the writer's output, both-way junctions included, is valid
    assert _same(c, again)


def test_bnn_writer_refuses_circuits_outside_the_format():
    c = parse_bnn(GOOD).replace_neuron(1, gleak=2.0)
    c = c.replace_synapse(0, mu_mv=-30.0)
    with pytest.raises(ValueError, match="gleak=2.0.*\n.*mu_mv=-30.0"):
        format_bnn(c)


def test_native_round_trip_is_lossless(tmp_path):
    c = read_bnn(authors_file("opt_1.bnn"))
    c = c.replace_neuron(1, name="sense_x", role=Role.SENSORY, gleak=0.7, trainable={"cm"})
    c = c.replace_synapse(
        3,
        mu_mv=-35.5,
        sigma_per_mv=0.25,
        erev_mv=-80.0,
        trainable={"w", "sigma"},
        origin="sequencing (rule 1)",
    )
    path = tmp_path / "c.json"
    write_circuit_json(c, path)
    assert read_circuit_json(path) == c
    save_circuit(c, tmp_path / "c2.json")
    assert load_circuit(tmp_path / "c2.json") == c
    with pytest.raises(ValueError, match="fit the .bnn"):
        save_circuit(c, tmp_path / "c.bnn")


@pytest.mark.parametrize(
    "text, match",
    [
        (
            '{"format": "wormjax-circuit", "version": 1, "neurons": [], "synapses": [], "x": 1}',
            r"unknown key\(s\) \['x'\]",
        ),
        (
            '{"format": "wormjax-circuit", "version": 1, "neurons": [{"name": "a", "colour": 1}],'
            ' "synapses": []}',
            r"neurons\[0\]: unknown key",
        ),
        (
            '{"format": "wormjax-circuit", "version": 1, "neurons": [{"name": "a"}], "synapses":'
            ' [{"pre": "a", "post": "b", "kind": "excitatory", "w": 1}]}',
            r"synapses\[0\]: post names unknown neuron 'b'",
        ),
        (
            '{"format": "wormjax-circuit", "version": 1, "neurons": [{"name": "a"}, {"name": "b"}],'
            ' "synapses": [{"pre": "a", "post": "b", "kind": "electric", "w": 1}]}',
            r"synapses\[0\]: 'electric'",
        ),
        ('{"format": "other", "version": 1, "neurons": [], "synapses": []}', "expected 'wormjax"),
        (
            '{"format": "wormjax-circuit",\n "version": 1,\n "neurons": [}',
            r"c.json:3: invalid JSON",
        ),
    ],
)
def test_native_errors_name_the_entry(tmp_path, text, match):
    path = tmp_path / "c.json"
    path.write_text(text)
    with pytest.raises(CircuitFileError, match=match):
        read_circuit_json(path)


class _no_warning:
    def __enter__(self):
        import warnings

        self._cm = warnings.catch_warnings()
        self._cm.__enter__()
        warnings.simplefilter("error", CircuitFileWarning)

    def __exit__(self, *exc):
        return self._cm.__exit__(*exc)
