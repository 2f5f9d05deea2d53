"""Figures of the operator and bifurcation analyses (paper Fig. 2)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from wormjax.analysis.fixed_points import (
    NeuronConstants,
    conservation_fixed_points,
    conservation_nullclines,
    self_conservation_bifurcations,
    self_conservation_fixed_points,
)
from wormjax.analysis.operators import OperatorAnalysis
from wormjax.viz.circuit import save_figure

__all__ = ["plot_operator_analysis", "plot_bifurcation"]


def plot_operator_analysis(
    results: dict[str, OperatorAnalysis], path: str | Path | None = None, window_s: float = 10.0
) -> Figure:
    """One row per operator: example traces of X and Y (left) and the cross-correlation (right)."""
    names = list(results)
    fig = Figure(figsize=(11, 1.7 * len(names) + 0.8))
    axes = fig.subplots(len(names), 2, squeeze=False, gridspec_kw={"width_ratios": [2.2, 1]})
    for row, name in enumerate(names):
        r = results[name]
        sel = r.t_s <= window_s
        ax = axes[row, 0]
        on_x = r.drive_mv[sel, 0] > -70
        ax.fill_between(r.t_s[sel], -92, -88, where=on_x, color="#2e8b57", step="mid", lw=0)
        ax.fill_between(
            r.t_s[sel], -97, -93, where=r.drive_mv[sel, 1] > -70, color="#c0392b", step="mid", lw=0
        )
        ax.plot(r.t_s[sel], r.x_mv[sel], lw=0.9, label="X")
        ax.plot(r.t_s[sel], r.y_mv[sel], lw=0.9, label="Y")
        ax.set_ylabel(f"{name}\nmV", fontsize=8)
        ax.set_ylim(-100, -10)
        if row == 0:
            ax.legend(fontsize=7, loc="upper right", ncol=2, frameon=False)
            ax.set_title("X, Y potentials; bars: X's on (green) / off (red) pulses", fontsize=9)
        ax = axes[row, 1]
        ax.axhline(0, color="gray", lw=0.5)
        ax.axvline(0, color="gray", lw=0.5)
        ax.plot(r.lags_s, r.xcorr, color="black", lw=1.0)
        ax.set_ylim(-1, 1)
        if row == 0:
            ax.set_title("corr(X(t), Y(t + lag))", fontsize=9)
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 1].set_xlabel("lag (s)")
    fig.suptitle(
        "Design operators under independent random pulse drive (cf. paper Fig. 2A-J)", fontsize=10
    )
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_bifurcation(
    constants: NeuronConstants = NeuronConstants(),
    path: str | Path | None = None,
    weights: np.ndarray | None = None,
    strong_w: float = 2.0,
    weak_w: float = 0.3,
) -> Figure:
    """Self-conservation fixed points against the weight (cf. Fig. 2K) and the nullclines of a strong
    and a weak conservation pair with their intersections (cf. Fig. 2L, 2M)."""
    bif = self_conservation_bifurcations(constants)
    weights = np.linspace(0.05, 4.0, 160) if weights is None else np.asarray(weights)
    fig = Figure(figsize=(13, 4.2))
    ax0, ax1, ax2 = fig.subplots(1, 3)
    for w in weights:
        for fp in self_conservation_fixed_points(float(w), constants):
            ax0.scatter([w], [fp.v_mv[0]], s=5, color="#2c6fbb" if fp.stable else "#c0392b")
    ax0.axvline(bif["w_lower"], color="gray", lw=0.8, ls=":")
    ax0.text(bif["w_lower"], -55, f" w* = {bif['w_lower']:.4f}", fontsize=8, va="center")
    ax0.scatter([], [], color="#2c6fbb", label="stable")
    ax0.scatter([], [], color="#c0392b", label="unstable")
    ax0.legend(fontsize=8, loc="center right")
    ax0.set_xlabel("self-synapse weight w")
    ax0.set_ylabel("fixed point V (mV)")
    ax0.set_title("self-conservation (cf. Fig. 2K)", fontsize=9)
    v = np.linspace(-75.0, 0.0, 600)
    for ax, w, label in ((ax1, strong_w, "strong"), (ax2, weak_w, "weak")):
        fx, fy = conservation_nullclines(w, v, constants)
        ax.plot(fx, v, label="dX/dt = 0")
        ax.plot(v, fy, label="dY/dt = 0")
        for fp in conservation_fixed_points(w, constants):
            ax.scatter(
                [fp.v_mv[0]],
                [fp.v_mv[1]],
                s=40,
                zorder=3,
                color="#2c6fbb" if fp.stable else "#c0392b",
                edgecolors="black",
            )
        ax.set_xlabel("X (mV)")
        ax.set_ylabel("Y (mV)")
        ax.set_title(
            f"conservation, {label} w = {w:g} (cf. Fig. 2{'L' if label == 'strong' else 'M'})",
            fontsize=9,
        )
        ax.legend(fontsize=8, loc="upper left")
    fig.suptitle("Fixed points of the memory operators (authors' constants)", fontsize=10)
    if path is not None:
        save_figure(fig, path)
    return fig
