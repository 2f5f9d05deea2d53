"""Circuit file formats: the authors' ``.bnn`` and the lossless native JSON."""

from wormjax.io.bnn import bnn_incompatibilities, format_bnn, parse_bnn, read_bnn, write_bnn
from wormjax.io.errors import MAX_NEURONS, MAX_SYNAPSES, CircuitFileError, CircuitFileWarning
from wormjax.io.native import (
    circuit_from_dict,
    circuit_to_dict,
    load_circuit,
    read_circuit_json,
    save_circuit,
    write_circuit_json,
)

__all__ = [
    "MAX_NEURONS",
    "MAX_SYNAPSES",
    "CircuitFileError",
    "CircuitFileWarning",
    "bnn_incompatibilities",
    "circuit_from_dict",
    "circuit_to_dict",
    "format_bnn",
    "load_circuit",
    "parse_bnn",
    "read_bnn",
    "read_circuit_json",
    "save_circuit",
    "write_bnn",
    "write_circuit_json",
]
