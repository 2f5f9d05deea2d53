"""``wormjax report``: Table I and the noise experiments of an ``rnn_baselines`` run, computed now
from its saved models, as JSON rows, Markdown and figures.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jax
import numpy as np

from wormjax.tasks.rnn_baselines.models import BaselineParkPolicy
from wormjax.tasks.rnn_baselines.run import (
    MODELS_DIR,
    build_do_task,
    load_data,
    model_names,
    table1_rows,
)
from wormjax.tasks.rnn_baselines.store import load_baselines

__all__ = [
    "NoiseResult",
    "noise_experiments",
    "noise_markdown",
    "write_noise_figures",
    "write_report",
    "EXAMPLE_MODEL",
]

EXAMPLE_MODEL = "TDNN-10D-100-100-3"
"""The baseline whose noisy outputs the paper shows (Fig. 3K)."""


@dataclass(frozen=True)
class NoiseResult:
    """The three noise measurements (see :mod:`wormjax.tasks.rnn_baselines.noise`).

    Attributes:
        rows: One per model and noise level: model, noise_std_mV, err_var_v ((m/s)^2), err_var_w
            ((rad/s)^2), cost_mean, cost_median, cost_max (closed-loop Eq. 2 cost over seeds).
        stds_mv: The noise levels, mV.
        layers: DO-network layer label -> mean deviation variance, mV^2, per noise level.
        layer_sizes: Neurons in each layer.
        example: Model -> (clean, noisy) outputs (time, 2) of one held-out episode at
            ``example_std_mv``; ``t_s`` their times.
        settings: Seeds and sizes used.
    """

    rows: list[dict[str, Any]]
    stds_mv: tuple[float, ...]
    layers: dict[str, np.ndarray]
    layer_sizes: dict[str, int]
    example: dict[str, tuple[np.ndarray, np.ndarray]]
    example_std_mv: float
    t_s: np.ndarray
    settings: dict[str, Any]


def noise_experiments(config: Any, run_dir: str | Path, progress: bool = False) -> NoiseResult:
    """Run the noise sweep of ``config.task`` (an ``rnn_baselines`` experiment config) on the saved
    models of ``run_dir``.

    The noise key is derived from ``experiment.seed``; every model sees the same noise draws.
    """
    from wormjax.tasks.legacy_parking.loop import LTCParkPolicy, park_open_loop
    from wormjax.tasks.legacy_parking.schedule import DT_S
    from wormjax.tasks.rnn_baselines.noise import (
        closed_loop_costs,
        layer_deviation_variance,
        layer_means,
        noise_keys,
        output_error_variance,
    )

    b = config.task
    _, test = load_data(run_dir)
    base = test.inputs_mv[: b.noise_episodes]
    task = build_do_task(config)
    do_policy = LTCParkPolicy(task.structure, task.params)
    policies = {"DO": do_policy}
    for baseline, params, _ in load_baselines(Path(run_dir) / MODELS_DIR, model_names(config)):
        policies[baseline.name] = BaselineParkPolicy(baseline, params)
    key = jax.random.fold_in(jax.random.key(config.experiment.seed), 7)
    stds = tuple(float(s) for s in b.noise_stds_mv)
    rows = []
    items = list(policies.items())
    if progress:
        from tqdm import tqdm

        items = tqdm(items, desc="noise sweep", unit="model")
    for name, policy in items:
        var = output_error_variance(policy, base, stds, key, b.noise_seeds)
        costs = closed_loop_costs(policy, task.schedule, stds, key, b.noise_seeds)
        for s, std in enumerate(stds):
            finite = costs[s][np.isfinite(costs[s])]
            rows.append(
                {
                    "model": name,
                    "noise_std_mV": std,
                    "err_var_v": float(var[s, 0]),
                    "err_var_w": float(var[s, 1]),
                    "cost_mean": float(finite.mean()) if finite.size else None,
                    "cost_median": float(np.median(costs[s])),
                    "cost_max": float(np.max(costs[s])),
                }
            )
    deviation = layer_deviation_variance(do_policy, base, stds, key, b.noise_seeds)
    layers, layer_sizes = layer_means(deviation, task.circuit)
    example_std = max(stds)
    example = {}
    u = jax.numpy.asarray(base[0])
    k0 = noise_keys(key, b.noise_seeds, 1)[0, 0]  # seed 0, episode 0 of the sweep
    for name in ("DO", EXAMPLE_MODEL, "LSTM-100-80-3"):
        if name in policies:
            clean = np.asarray(park_open_loop(policies[name], u)[0])
            noisy = np.asarray(park_open_loop(policies[name], u, k0, example_std)[0])
            example[name] = (clean, noisy)
    settings = {
        "seed": config.experiment.seed,
        "noise_seeds": b.noise_seeds,
        "noise_episodes": b.noise_episodes,
        "episode_ticks": int(base.shape[1]),
        "record_noise_mv": b.record_noise_mv,
    }
    t_s = (np.arange(base.shape[1]) + 1) * DT_S
    return NoiseResult(
        rows,
        stds,
        layers,
        layer_sizes,
        example,
        example_std,
        t_s,
        settings,
    )


def noise_markdown(result: NoiseResult, figures: dict[str, str] | None = None) -> str:
    """The noise experiments as Markdown (tables; figure links when ``figures`` names them)."""
    s = result.settings
    out = [
        f"White Gaussian noise on the three sensory potentials at every 10 ms tick; "
        f"{s['noise_seeds']} noise seeds x {s['noise_episodes']} held-out episodes "
        f"({s['episode_ticks']} ticks each) per level, seed {s['seed']}. Output error = output "
        "with noise minus the same model's output without noise, on the same recorded inputs "
        "(open loop); its variance over time, averaged. Closed loop: the Eq. 2 cost from the "
        f"authors' start over {s['noise_seeds']} seeds.",
        "",
    ]
    if figures:
        out += [f"![{k}]({v})" for k, v in figures.items()] + [""]
    out += [
        "| Model | noise std (mV) | err var v ((m/s)^2) | err var omega ((rad/s)^2) "
        "| cost median | cost max |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in result.rows:
        out.append(
            f"| {r['model']} | {r['noise_std_mV']:g} | {r['err_var_v']:.3e} | "
            f"{r['err_var_w']:.3e} | {r['cost_median']:.4g} | {r['cost_max']:.4g} |"
        )
    out += [
        "",
        "DO network, open loop: variance (mV^2) of each layer's deviation from its noiseless "
        "potential (mean over the layer's neurons; layer = synaptic distance from the sensors).",
        "",
        "| noise std (mV) | "
        + " | ".join(f"{k} ({result.layer_sizes[k]})" for k in result.layers)
        + " |",
        "|---:|" + "---:|" * len(result.layers),
    ]
    for i, std in enumerate(result.stds_mv):
        out.append(
            f"| {std:g} | " + " | ".join(f"{v[i]:.3g}" for v in result.layers.values()) + " |"
        )
    return "\n".join(out) + "\n"


def write_noise_figures(
    noise: NoiseResult, out_dir: str | Path, example: bool = True
) -> dict[str, str]:
    """Draw the noise figures into ``out_dir``; returns caption -> file name (for Markdown)."""
    from wormjax.tasks.rnn_baselines.viz import (
        plot_layer_noise,
        plot_noisy_outputs,
        plot_output_noise,
    )

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    plot_output_noise(noise.rows, out_dir / "noise_outputs.png")
    plot_layer_noise(noise.stds_mv, noise.layers, out_dir / "noise_layers.png")
    figures = {
        "output noise (Fig. 3H/I) and closed-loop cost": "noise_outputs.png",
        "noise through the DO network's layers (Fig. 3F/J)": "noise_layers.png",
    }
    if example:
        plot_noisy_outputs(
            noise.t_s, noise.example, noise.example_std_mv, out_dir / "noise_example.png"
        )
        caption = f"outputs with {noise.example_std_mv:g} mV input noise (Fig. 3J/K)"
        figures[caption] = "noise_example.png"
    return figures


def write_report(
    config: Any, run_dir: str | Path, out_dir: str | Path, progress: bool = False
) -> Path:
    """Table I and the noise experiments of ``run_dir`` (run with the experiment config ``config``)
    as ``out_dir/report.md`` with figures."""
    from wormjax.tasks.rnn_baselines.table1 import table1_markdown
    from wormjax.tasks.rnn_baselines.viz import plot_losses

    out_dir = Path(out_dir)
    rows = table1_rows(config, run_dir)
    noise = noise_experiments(config, run_dir, progress=progress)
    figures = write_noise_figures(noise, out_dir)
    metrics = Path(run_dir) / "metrics.jsonl"
    loss = ""
    if metrics.is_file():
        plot_losses(metrics, out_dir / "loss.png")
        loss = "\n![training loss](loss.png)\n"
    b = config.task
    text = [
        f"# wormjax report: {config.experiment.name}",
        "",
        f"Run folder `{run_dir}`; DO network `{config.task.network}`; seed {config.experiment.seed}.",
        f"Imitation data: {b.train_episodes} training and {b.test_episodes} held-out closed-loop "
        f"episodes of the DO network, starts jittered by up to {b.start_xy_m} m and "
        f"{b.start_theta_rad} rad, {b.record_noise_mv} mV sensor noise while recording; "
        f"{noise.settings['episode_ticks']} ticks of 10 ms each. Training: {b.steps} Adam steps of "
        f"{b.batch} episodes, learning rate {b.learning_rate}.",
        "",
        "## Table I (held-out episodes)",
        "",
        table1_markdown(rows),
        loss,
        "## Noise resilience (Fig. 3F-K)",
        "",
        noise_markdown(noise, figures),
    ]
    path = out_dir / "report.md"
    path.write_text("\n".join(text), encoding="utf-8")
    return path
