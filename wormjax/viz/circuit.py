"""Draw a circuit as a layered graph (Fig. 3B / 4B style) and neuron traces grouped by role.

Layers run top to bottom: inputs (sensory, parameter, pulse), upper interneurons (and unlabelled
neurons), command, motor. Excitatory synapses are green arrows, inhibitory ones red with a bar head,
gap junctions dashed blue lines; with ``operator_labels`` each synapse made by a design operator carries
the operator's abbreviation. Functions return a ``matplotlib.figure.Figure`` (no pyplot state) and
save it when given a path (PNG or SVG by suffix).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import FancyArrowPatch

from wormjax.circuit.circuit import Circuit, Role, SynapseType
from wormjax.design.rules import LAYERS

__all__ = ["ROLE_COLORS", "draw_circuit", "plot_traces", "save_figure"]

ROLE_COLORS = {
    Role.SENSORY: "#4c9be8",
    Role.CONSTANT: "#b0b0b0",
    Role.PULSE: "#9b6ad6",
    Role.INTER: "#f2c14e",
    Role.HIDDEN: "#e0e0e0",
    Role.COMMAND: "#f28e2b",
    Role.MOTOR: "#59a14f",
}
_KIND_STYLE = {
    SynapseType.EXCITATORY: dict(color="#2e8b57", arrowstyle="-|>", linestyle="-"),
    SynapseType.INHIBITORY: dict(color="#c0392b", arrowstyle="-[", linestyle="-"),
    SynapseType.GAP_JUNCTION: dict(color="#2c6fbb", arrowstyle="-", linestyle="--"),
}
_OPERATOR_ABBREV = {
    "excitation": "ex", "inhibition": "inh", "coupling": "cp", "sequencing": "seq",
    "conservation": "cons", "selection": "sel", "self_conservation": "self",
}  # fmt: skip
_LAYER_NAMES = ("inputs", "upper interneurons", "command", "motor")


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Save ``fig`` to ``path`` (PNG or SVG by suffix); returns the path."""
    path = Path(path)
    if path.suffix.lower() not in (".png", ".svg", ".pdf"):
        raise ValueError(f"{path}: figures are written as .png, .svg or .pdf")
    fig.savefig(path, dpi=150, bbox_inches="tight")
    return path


def _positions(circuit: Circuit) -> dict[int, tuple[float, float]]:
    rows: list[list[int]] = [[] for _ in LAYERS]
    for i, n in enumerate(circuit.neurons):
        rows[next(k for k, roles in enumerate(LAYERS) if n.role in roles)].append(i)
    width = max(len(r) for r in rows) or 1
    pos = {}
    for k, row in enumerate(rows):
        for j, i in enumerate(row):
            x = (j + 0.5) * width / len(row)
            pos[i] = (x, -float(k))
    return pos


def draw_circuit(
    circuit: Circuit,
    path: str | Path | None = None,
    operator_labels: bool = True,
    title: str | None = None,
) -> Figure:
    """A layered drawing of ``circuit``; saved to ``path`` if given."""
    pos = _positions(circuit)
    width = max((x for x, _ in pos.values()), default=1.0) + 0.5
    fig = Figure(figsize=(max(6.0, 0.9 * width + 2), 6.5))
    ax = fig.add_subplot()
    for s in circuit.synapses:
        (x0, y0), (x1, y1) = pos[s.pre], pos[s.post]
        style = _KIND_STYLE[s.kind]
        if s.pre == s.post:  # self-synapse: a loop above the neuron
            arrow = FancyArrowPatch(
                (x0 - 0.12, y0 + 0.1),
                (x0 + 0.12, y0 + 0.1),
                connectionstyle="arc3,rad=-1.8",
                mutation_scale=10,
                lw=1.0,
                **style,
            )
            label_xy = (x0, y0 + 0.38)
        else:
            same_row = abs(y0 - y1) < 1e-9
            rad = 0.35 if same_row else 0.08
            arrow = FancyArrowPatch(
                (x0, y0),
                (x1, y1),
                connectionstyle=f"arc3,rad={rad}",
                shrinkA=11,
                shrinkB=11,
                mutation_scale=10,
                lw=1.0,
                alpha=0.8,
                **style,
            )
            label_xy = ((x0 + x1) / 2, (y0 + y1) / 2 + (0.22 if same_row else 0.0))
        ax.add_patch(arrow)
        if operator_labels and s.operator:
            ax.text(
                *label_xy,
                _OPERATOR_ABBREV.get(s.operator, s.operator),
                fontsize=5.5,
                color=style["color"],
                ha="center",
                va="center",
                alpha=0.9,
            )
    for i, n in enumerate(circuit.neurons):
        x, y = pos[i]
        ax.scatter([x], [y], s=380, color=ROLE_COLORS[n.role], edgecolors="black", zorder=3)
        ax.text(x, y - 0.3, n.name, fontsize=6.5, ha="center", va="top", zorder=4)
    for k, name in enumerate(_LAYER_NAMES):
        ax.text(-0.35, -k, name, fontsize=8, ha="right", va="center", style="italic")
    handles = [
        ax.plot([], [], color=st["color"], linestyle=st["linestyle"], label=kind.value)[0]
        for kind, st in _KIND_STYLE.items()
    ]
    handles += [
        ax.scatter([], [], color=ROLE_COLORS[r], edgecolors="black", label=r.value)
        for r in Role
        if circuit.neurons_with_role(r)
    ]
    ax.legend(
        handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7, frameon=False
    )
    ax.set_xlim(-2.2, width)
    ax.set_ylim(-len(LAYERS) + 0.4, 0.8)
    ax.axis("off")
    ax.set_title(title or circuit.name or "circuit", fontsize=10)
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_traces(
    circuit: Circuit,
    v_mv: np.ndarray,
    dt_s: float = 0.01,
    path: str | Path | None = None,
    title: str | None = None,
) -> Figure:
    """Potentials ``v_mv`` (shape (time, neurons), mV) in one panel per role present."""
    v_mv = np.asarray(v_mv)
    if v_mv.ndim != 2 or v_mv.shape[1] != circuit.n_neurons:
        raise ValueError(f"v_mv has shape {v_mv.shape}; expected (time, {circuit.n_neurons}).")
    roles = [r for r in Role if circuit.neurons_with_role(r)]
    fig = Figure(figsize=(9, 1.8 * len(roles) + 0.6))
    t = np.arange(v_mv.shape[0]) * dt_s
    axes = fig.subplots(len(roles), 1, sharex=True, squeeze=False)[:, 0]
    for ax, role in zip(axes, roles, strict=True):
        for i in circuit.neurons_with_role(role):
            ax.plot(t, v_mv[:, i], lw=0.9, label=circuit.neurons[i].name)
        ax.set_ylabel(f"{role.value}\nmV", fontsize=8)
        if len(circuit.neurons_with_role(role)) <= 12:
            ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(title or f"{circuit.name}: activity by role", fontsize=10)
    if path is not None:
        save_figure(fig, path)
    return fig
