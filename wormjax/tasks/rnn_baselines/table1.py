"""Table I: how closely each baseline reproduces the DO network's outputs on held-out episodes.

RMSD is computed per output over every tick of every held-out episode, in physical units (speed m/s,
turn rad/s), with each baseline free-running from the episode start on the recorded inputs (a NARX
feeds back its own outputs). The paper does not state its units; its values are of the order of
1e-3.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.tasks.rnn_baselines.dataset import ImitationData
from wormjax.tasks.rnn_baselines.models import PAPER_PARAMS, PAPER_RMSD, Baseline, count_params

__all__ = ["baseline_outputs", "rmsd_row", "do_row", "table1_markdown"]


def baseline_outputs(
    baseline: Baseline, params: Any, inputs_mv: np.ndarray, teacher: np.ndarray | None = None
) -> np.ndarray:
    """Outputs for every episode, (episodes, time, outputs), physical units: free-running, or
    with ``teacher`` (episodes, time, outputs) fed back (a NARX in series-parallel mode)."""
    if teacher is None:
        run = jax.jit(jax.vmap(lambda u: baseline.run(params, u)))
        return np.asarray(run(jnp.asarray(inputs_mv)))
    run = jax.jit(jax.vmap(lambda u, y: baseline.run(params, u, y)))
    return np.asarray(run(jnp.asarray(inputs_mv), jnp.asarray(teacher)))


def _rmsd(pred: np.ndarray, target: np.ndarray) -> np.ndarray:
    err = pred.astype(np.float64) - target.astype(np.float64)
    return np.sqrt(np.mean(err**2, axis=(0, 1)))


def rmsd_row(baseline: Baseline, params: Any, test: ImitationData) -> dict[str, Any]:
    """One JSON row of ``wormjax report table1``: model, layers, params, rmsd_v, rmsd_w, rmsd_e
    (free-running), and for a NARX also ``series_parallel_rmsd_v`` / ``_w``: the RMSD with the
    DO network's recorded outputs fed back instead of its own (how a NARX is trained, and how
    MATLAB's ``narxnet`` is evaluated by default)."""
    rmsd = _rmsd(baseline_outputs(baseline, params, test.inputs_mv), test.outputs)
    extra = {}
    if baseline.spec.kind == "NARX":
        sp = _rmsd(baseline_outputs(baseline, params, test.inputs_mv, test.outputs), test.outputs)
        extra = {"series_parallel_rmsd_v": float(sp[0]), "series_parallel_rmsd_w": float(sp[1])}
    return {
        "model": baseline.name,
        "layers": baseline.spec.layers(baseline.n_outputs),
        "params": count_params(params),
        "paper_params": PAPER_PARAMS.get(baseline.name),
        "rmsd_v": float(rmsd[0]),
        "rmsd_w": float(rmsd[1]),
        "rmsd_e": float(rmsd[2]) if rmsd.shape[0] > 2 else None,
        **extra,
    }


def do_row(n_neurons: int, n_trainable: int, n_synapses: int) -> dict[str, Any]:
    """The DO network's row: its size. Its RMSDs are null: its outputs are the targets."""
    return {
        "model": "DO",
        "layers": f"{n_neurons} neurons, {n_synapses} synapses",
        "params": n_trainable,
        "paper_params": None,
        "rmsd_v": None,
        "rmsd_w": None,
        "rmsd_e": None,
    }


def _num(x: float | None) -> str:
    return "-" if x is None else f"{x:.2e}"


def table1_markdown(rows: list[dict[str, Any]]) -> str:
    """Rows as a Markdown table beside the paper's numbers."""
    lines = [
        "| Model | Neurons per layer | Params | Paper params | v RMSD (m/s) | omega RMSD (rad/s) "
        "| E RMSD | Paper v / omega / E RMSD |",
        "|---|---|---:|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        paper = PAPER_RMSD.get(r["model"])
        paper_text = " / ".join(f"{x:.1e}" for x in paper) if paper else "-"
        pp = r.get("paper_params")
        lines.append(
            f"| {r['model']} | {r['layers']} | {r['params']} | {pp if pp else '-'} "
            f"| {_num(r['rmsd_v'])} | {_num(r['rmsd_w'])} | {_num(r['rmsd_e'])} | {paper_text} |"
        )
    for r in rows:
        if "series_parallel_rmsd_v" in r:
            lines.append(
                f"\n{r['model']} fed the DO network's recorded outputs instead of its own "
                f"(series-parallel, as trained): v RMSD {r['series_parallel_rmsd_v']:.2e} m/s, "
                f"omega RMSD {r['series_parallel_rmsd_w']:.2e} rad/s."
            )
    return "\n".join(lines) + "\n"
