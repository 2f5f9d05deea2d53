"""Figures of the baseline comparison: training losses, and the noise experiments (Fig. 3F-K)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from wormjax.viz.circuit import save_figure

__all__ = ["plot_losses", "plot_output_noise", "plot_layer_noise", "plot_noisy_outputs"]


def _done(fig: Figure, path) -> Figure:
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_losses(metrics_path: str | Path, path: str | Path | None = None) -> Figure:
    """Training loss (normalized MSE) of every model against the step, log scale."""
    curves: dict[str, list[tuple[int, float]]] = {}
    for line in Path(metrics_path).read_text(encoding="utf-8").splitlines():
        row = json.loads(line)
        curves.setdefault(row["model"], []).append((row["step"], row["loss"]))
    fig = Figure(figsize=(6.5, 4))
    ax = fig.subplots()
    for name, points in curves.items():
        steps, losses = zip(*sorted(points), strict=True)
        ax.semilogy(steps, losses, label=name, lw=1.2)
    ax.set_xlabel("Adam step")
    ax.set_ylabel("training loss (normalized MSE)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return _done(fig, path)


def plot_output_noise(rows: list[dict], path: str | Path | None = None) -> Figure:
    """Fig. 3H/I and the closed loop: output error variance and parking cost against input noise.

    ``rows``: the JSON rows of ``wormjax report noise`` (model, noise_std_mV, err_var_v, err_var_w,
    cost_median).
    """
    models = list(dict.fromkeys(r["model"] for r in rows))
    fig = Figure(figsize=(14, 4.2))
    axes = fig.subplots(1, 3)
    for m in models:
        mine = [r for r in rows if r["model"] == m and r["noise_std_mV"] > 0]
        var_in = np.array([r["noise_std_mV"] ** 2 for r in mine])
        style = dict(lw=2.4, color="black") if m == "DO" else dict(lw=1.1)
        axes[0].loglog(var_in, [r["err_var_v"] for r in mine], marker="o", ms=3, label=m, **style)
        axes[1].loglog(var_in, [r["err_var_w"] for r in mine], marker="o", ms=3, label=m, **style)
        every = [r for r in rows if r["model"] == m]
        axes[2].semilogy(
            [r["noise_std_mV"] for r in every],
            [r["cost_median"] for r in every],
            marker="o",
            ms=3,
            label=m,
            **style,
        )
    axes[0].set_title("(H) linear velocity", fontsize=9)
    axes[1].set_title("(I) angular velocity", fontsize=9)
    axes[0].set_ylabel("output error variance ((m/s)^2)")
    axes[1].set_ylabel("output error variance ((rad/s)^2)")
    for ax in axes[:2]:
        ax.set_xlabel("input noise variance (mV^2)")
        ax.grid(alpha=0.3, which="both")
    axes[2].set_title("closed-loop parking, authors' start", fontsize=9)
    axes[2].set_xlabel("input noise std (mV)")
    axes[2].set_ylabel("Eq. 2 cost (median over seeds)")
    axes[2].grid(alpha=0.3, which="both")
    axes[2].legend(fontsize=7)
    return _done(fig, path)


def plot_layer_noise(
    stds_mv, variance_by_layer: dict[str, np.ndarray], path: str | Path | None = None
) -> Figure:
    """Fig. 3F/J: how the deviation's variance changes from the sensory to the motor layer.

    Args:
        stds_mv: Noise levels, mV (S,).
        variance_by_layer: Layer label -> mean deviation variance, mV^2, shape (S,), in layer order.
    """
    fig = Figure(figsize=(6.5, 4))
    ax = fig.subplots()
    labels = list(variance_by_layer)
    for s, std in enumerate(stds_mv):
        if std <= 0:
            continue
        ax.semilogy(
            range(len(labels)),
            [variance_by_layer[k][s] for k in labels],
            marker="o",
            label=f"input noise std {std:g} mV",
        )
    ax.set_xticks(range(len(labels)), labels, fontsize=8)
    ax.set_ylabel("variance of the potential's deviation (mV^2)")
    ax.set_title("noise from the sensory layer to the motor layer (open loop)", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    return _done(fig, path)


def plot_noisy_outputs(
    t_s: np.ndarray,
    outputs: dict[str, tuple[np.ndarray, np.ndarray]],
    std_mv: float,
    path: str | Path | None = None,
) -> Figure:
    """Fig. 3J/K: speed and turn outputs of some models without and with input noise.

    ``outputs``: model -> (clean (time, 2), noisy (time, 2)).
    """
    fig = Figure(figsize=(11, 2.3 * len(outputs)))
    axes = fig.subplots(len(outputs), 2, squeeze=False, sharex=True)
    for row, (name, (clean, noisy)) in enumerate(outputs.items()):
        for col, unit in enumerate(("v (m/s)", "omega (rad/s)")):
            ax = axes[row, col]
            ax.plot(t_s, noisy[:, col], lw=0.7, color="C3", label=f"noise {std_mv:g} mV")
            ax.plot(t_s, clean[:, col], lw=1.2, color="black", label="no noise")
            ax.set_ylabel(f"{name}\n{unit}" if col == 0 else unit, fontsize=8)
    axes[0, 0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    return _done(fig, path)
