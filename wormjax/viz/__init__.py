"""Figures: circuit drawings, traces by role, and the Fig. 2 analyses (matplotlib, no pyplot)."""

from wormjax.viz.analysis import plot_bifurcation, plot_operator_analysis
from wormjax.viz.circuit import ROLE_COLORS, draw_circuit, plot_traces, save_figure

__all__ = [
    "ROLE_COLORS",
    "draw_circuit",
    "plot_bifurcation",
    "plot_operator_analysis",
    "plot_traces",
    "save_figure",
]
