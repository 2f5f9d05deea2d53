"""Design operators (paper Sec. IV), the five design rules (Sec. V) and task descriptions."""

from wormjax.design.compose import compose
from wormjax.design.operators import (
    OPERATORS,
    apply_operator,
    conservation,
    coupling,
    excitation,
    inhibition,
    selection,
    self_conservation,
    sequencing,
)
from wormjax.design.rules import LAYERS, build_circuit, design_sparsity
from wormjax.design.task import (
    RELATION_KINDS,
    Action,
    Observation,
    Parameter,
    Pulse,
    Relation,
    TaskDescription,
    TaskError,
    Trigger,
    load_task,
    primitive_order,
    task_from_dict,
    validate_task,
)

__all__ = [
    "LAYERS",
    "OPERATORS",
    "RELATION_KINDS",
    "Action",
    "Observation",
    "Parameter",
    "Pulse",
    "Relation",
    "TaskDescription",
    "TaskError",
    "Trigger",
    "apply_operator",
    "build_circuit",
    "compose",
    "conservation",
    "coupling",
    "design_sparsity",
    "excitation",
    "inhibition",
    "load_task",
    "primitive_order",
    "selection",
    "self_conservation",
    "sequencing",
    "task_from_dict",
    "validate_task",
]
