"""Supervised training of a baseline on imitation data (optax).

The loss is the mean squared error of the normalized outputs over whole episodes from their start
(back-propagation through the full episode, as the baselines are run from reset in closed loop). NARX
is trained series-parallel by default (the recorded outputs are fed back), or parallel.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optax

from wormjax.tasks.rnn_baselines.dataset import ImitationData
from wormjax.tasks.rnn_baselines.models import Baseline, BaselineSpec, Normalizer

__all__ = ["TrainConfig", "TrainResult", "normalized_mse", "train_baseline"]


@dataclass(frozen=True)
class TrainConfig:
    """Adam with a cosine-decayed learning rate and global-norm clipping.

    Attributes:
        steps: Optimizer steps.
        batch: Episodes per step (drawn without replacement each step).
        learning_rate: Peak learning rate (cosine decay to 1 % of it).
        clip_norm: Gradient clipping norm.
        log_every: Record (and show) the loss every this many steps.
        narx_series_parallel: Train a NARX with the recorded outputs fed back (series-parallel,
            the default); False: with its own outputs fed back (parallel: back-propagation through
            the feedback, slower, but what it meets when deployed).
    """

    steps: int = 1500
    batch: int = 16
    learning_rate: float = 3e-3
    clip_norm: float = 1.0
    log_every: int = 50
    narx_series_parallel: bool = True


@dataclass(frozen=True)
class TrainResult:
    """A trained baseline.

    Attributes:
        baseline: Architecture, layout and normalizer.
        params: Its flax parameters.
        losses: ``(step, loss)`` every ``log_every`` steps, shape (logs, 2).
    """

    baseline: Baseline
    params: Any
    losses: np.ndarray


def normalized_mse(
    baseline: Baseline, params: Any, inputs_mv: jax.Array, outputs: jax.Array, teacher: bool
) -> jax.Array:
    """Mean squared error in normalized output units over episodes (episodes, time, ...)."""
    run = lambda u, y: baseline.run(params, u, y if teacher else None)
    pred = jax.vmap(run)(inputs_mv, outputs)
    scale = jnp.asarray(baseline.normalizer.out_scale) if baseline.normalizer else 1.0
    return jnp.mean(((pred - outputs) / scale) ** 2)


def train_baseline(
    name: str,
    data: ImitationData,
    key: jax.Array,
    config: TrainConfig | None = None,
    progress: bool = True,
) -> TrainResult:
    """Train the baseline ``name`` (a Table I name, e.g. ``"LSTM-10-3"``) on ``data``.

    Args:
        name: Architecture (:meth:`BaselineSpec.parse`).
        data: Training episodes (the normalizer is fitted on them).
        key: Initialization and minibatch order.
        config: Optimizer settings (default ``TrainConfig()``).
        progress: Show a progress bar on stderr.
    """
    config = TrainConfig() if config is None else config
    if config.steps < 1 or config.batch < 1:
        raise ValueError("train_baseline: steps and batch must be >= 1")
    spec = BaselineSpec.parse(name)
    baseline = Baseline(
        spec,
        n_inputs=data.inputs_mv.shape[-1],
        n_outputs=data.outputs.shape[-1],
        normalizer=Normalizer.fit(data.inputs_mv, data.outputs),
    )
    key_init, key_batches = jax.random.split(key)
    params = baseline.init_params(key_init)
    schedule = optax.cosine_decay_schedule(config.learning_rate, config.steps, alpha=0.01)
    optimizer = optax.chain(optax.clip_by_global_norm(config.clip_norm), optax.adam(schedule))
    opt_state = optimizer.init(params)
    inputs = jnp.asarray(data.inputs_mv)
    outputs = jnp.asarray(data.outputs)
    batch = min(config.batch, data.n_episodes)
    teacher = spec.kind == "NARX" and config.narx_series_parallel

    @jax.jit
    def update(params, opt_state, k):
        pick = jax.random.permutation(k, data.n_episodes)[:batch]
        loss, grads = jax.value_and_grad(normalized_mse, argnums=1)(
            baseline, params, inputs[pick], outputs[pick], teacher
        )
        updates, opt_state = optimizer.update(grads, opt_state, params)
        return optax.apply_updates(params, updates), opt_state, loss

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=config.steps, desc=name, unit="step", file=sys.stderr, dynamic_ncols=True)
    losses = []
    for step in range(config.steps):
        params, opt_state, loss = update(params, opt_state, jax.random.fold_in(key_batches, step))
        if (step + 1) % config.log_every == 0 or step + 1 == config.steps:
            value = float(loss)
            losses.append((step + 1, value))
            if not np.isfinite(value):
                raise FloatingPointError(f"{name}: loss became {value} at step {step + 1}")
            if bar is not None:
                bar.set_postfix(loss=f"{value:.3g}")
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return TrainResult(baseline, params, np.asarray(losses, np.float64))
