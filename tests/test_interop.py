import numpy as np
import pytest
from conftest import PARKING_DESIGN

from wormjax.circuit import Role
from wormjax.design import build_circuit, load_task
from wormjax.interop import from_ncps_wiring, to_ncps_wiring

wirings = pytest.importorskip("ncps.wirings")  # in the test extras; skipped only without it


def test_ncps_ncp_round_trip():
    w = wirings.NCP(
        inter_neurons=6,
        command_neurons=4,
        motor_neurons=2,
        sensory_fanout=3,
        inter_fanout=2,
        recurrent_command_synapses=3,
        motor_fanin=3,
        seed=5,
    )
    w.build(4)
    c = from_ncps_wiring(w)
    assert [
        len(c.neurons_with_role(r)) for r in (Role.SENSORY, Role.INTER, Role.COMMAND, Role.MOTOR)
    ] == [4, 6, 4, 2]
    n_syn = np.count_nonzero(w.adjacency_matrix) + np.count_nonzero(w.sensory_adjacency_matrix)
    assert c.n_synapses == n_syn
    back = to_ncps_wiring(c)
    np.testing.assert_array_equal(back.wiring.adjacency_matrix, w.adjacency_matrix)
    np.testing.assert_array_equal(back.wiring.sensory_adjacency_matrix, w.sensory_adjacency_matrix)
    assert back.wiring.output_dim == 2 and back.unit_names[:2] == ("u0", "u1")


def test_export_design_with_gap_junctions():
    c = build_circuit(load_task(PARKING_DESIGN))
    with pytest.raises(ValueError, match="13 gap junction"):
        to_ncps_wiring(c)
    e = to_ncps_wiring(c, gap_junctions="excitatory")
    assert e.input_names[:3] == ("x", "y", "theta") and e.wiring.input_dim == 10
    assert e.unit_names[:3] == ("backward", "turn_right", "turn_left")
    chem = sum(s.kind.is_chemical for s in c.synapses)
    assert np.count_nonzero(e.wiring.adjacency_matrix) == chem  # inter-unit chemical synapses
    # 13 junctions, each from an input to a trigger
    assert np.count_nonzero(e.wiring.sensory_adjacency_matrix) == 13
    dropped = to_ncps_wiring(c, gap_junctions="drop")
    assert np.count_nonzero(dropped.wiring.sensory_adjacency_matrix) == 0


def test_unbuilt_wiring_is_an_error():
    with pytest.raises(ValueError, match="not built"):
        from_ncps_wiring(wirings.Wiring(3))
