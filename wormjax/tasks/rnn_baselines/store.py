"""Saving and loading trained baselines: ``<name>.msgpack`` (flax parameters) + ``<name>.json``.

The JSON sidecar holds what rebuilds the model: the architecture name, the input/output layout, the
normalizer, and the training record (parameter count, losses, seed).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import flax.serialization
import jax

from wormjax.tasks.rnn_baselines.models import Baseline, BaselineSpec, Normalizer, count_params
from wormjax.tasks.rnn_baselines.train import TrainResult

__all__ = ["save_baseline", "load_baseline", "load_baselines"]


def save_baseline(result: TrainResult, folder: str | Path, **record: Any) -> Path:
    """Write ``result`` to ``folder/<name>.msgpack`` and ``.json`` (``record``: extra JSON keys).

    The parameters are written first and the JSON last, so a model counts as saved only when both
    are complete.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    b = result.baseline
    blob = folder / f"{b.name}.msgpack"
    tmp = blob.with_suffix(".msgpack.tmp")
    tmp.write_bytes(flax.serialization.to_bytes(result.params))
    tmp.replace(blob)
    meta = {
        "model": b.name,
        "n_inputs": b.n_inputs,
        "n_outputs": b.n_outputs,
        "layers": b.spec.layers(b.n_outputs),
        "params": count_params(result.params),
        "normalizer": None if b.normalizer is None else vars(b.normalizer),
        "losses": result.losses.tolist(),
        **record,
    }
    side = folder / f"{b.name}.json"
    side.with_suffix(".json.tmp").write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
    side.with_suffix(".json.tmp").replace(side)
    return side


def load_baseline(path: str | Path) -> tuple[Baseline, Any, dict[str, Any]]:
    """``(baseline, params, record)`` from a model's ``.json`` (its ``.msgpack`` beside it).

    Raises:
        FileNotFoundError: If either file is missing.
        ValueError: Naming the file, if it does not describe a baseline.
    """
    side = Path(path)
    blob = side.with_suffix(".msgpack")
    if not side.is_file() or not blob.is_file():
        raise FileNotFoundError(f"no saved baseline at {side} (needs {side.name} and {blob.name})")
    try:
        meta = json.loads(side.read_text(encoding="utf-8"))
        norm = meta["normalizer"]
        baseline = Baseline(
            BaselineSpec.parse(meta["model"]),
            int(meta["n_inputs"]),
            int(meta["n_outputs"]),
            None if norm is None else Normalizer(**{k: tuple(v) for k, v in norm.items()}),
        )
    except (KeyError, TypeError, ValueError, json.JSONDecodeError) as exc:
        raise ValueError(f"{side}: not a saved baseline ({exc})") from None
    template = baseline.init_params(jax.random.key(0))
    try:
        params = flax.serialization.from_bytes(template, blob.read_bytes())
    except (ValueError, KeyError) as exc:
        raise ValueError(f"{blob}: parameters do not fit {baseline.name} ({exc})") from None
    return baseline, params, meta


def load_baselines(folder: str | Path, names: tuple[str, ...] | None = None):
    """Every saved baseline in ``folder`` (or those of ``names``, in that order)."""
    folder = Path(folder)
    if names is None:
        paths = sorted(folder.glob("*.json"))
    else:
        paths = [folder / f"{n}.json" for n in names]
    return [load_baseline(p) for p in paths]
