"""Robustness of a trained cart-pole controller to its weights: held-out success of perturbed copies.

``python -m wormjax.tasks.cartpole.report --params DIR --std 0.001`` prints one JSON line: the
success rate on ``--scenes`` held-out start states (drawn from ``--seed``) of the trained vector
and of ``--draws`` copies with Gaussian noise of std ``--std`` added to every weight (clipped at
0: a conductance is never negative), with the device and the package versions. This module's
:func:`main` is a command-line edge (it reads files and prints); the rest is pure.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.tasks.base import load_params_vector
from wormjax.tasks.cartpole.task import SIMULATORS, CartpoleTask, run_record, wilson_interval

__all__ = ["perturbed_vectors", "weight_noise", "main"]


def perturbed_vectors(key: jax.Array, x: jax.Array, std: float, draws: int) -> jax.Array:
    """``draws`` copies of ``x`` (shape (dim,)) with N(0, ``std``^2) added to every entry, clipped
    at 0; shape (draws, dim)."""
    noise = std * jax.random.normal(key, (draws,) + x.shape, x.dtype)
    return jnp.maximum(x[None] + noise, 0.0)


def weight_noise(
    task: CartpoleTask,
    x: Any,
    std: float,
    draws: int,
    scenes: int,
    seed: int,
    noise_seed: int = 0,
    simulator: str = "mjx",
) -> dict[str, Any]:
    """Held-out success (:meth:`CartpoleTask.scene_metrics`, ``scenes`` start states from
    ``seed``) of ``x`` and of ``draws`` perturbed copies (:func:`perturbed_vectors`, from
    ``noise_seed``), on ``simulator`` (``mjx`` or ``mujoco``). JSON-ready: ``success_rate`` (of ``x``), ``noisy_success_rates`` (one a
    copy), their ``min`` and ``mean``, ``noisy_lost_scenes`` (held-out scenes that ``x`` balances
    and some copy does not), the device and versions."""
    x = jnp.asarray(np.asarray(x), task.params.w.dtype)
    base = ~task.scene_metrics(x, scenes, seed, simulator)["failed"]
    copies = perturbed_vectors(jax.random.key(noise_seed), x, std, draws)
    ok = np.stack([~task.scene_metrics(c, scenes, seed, simulator)["failed"] for c in copies])
    rates = ok.mean(axis=1)
    lo, hi = wilson_interval(int(base.sum()), scenes)
    return {
        "task": "cartpole",
        "check": "weight_noise",
        "simulator": simulator,
        "scenes": int(scenes),
        "seed": int(seed),
        "noise_std": float(std),
        "draws": int(draws),
        "noise_seed": int(noise_seed),
        "success_rate": float(base.mean()),
        "success_ci95": [round(lo, 4), round(hi, 4)],
        "noisy_success_rates": [float(r) for r in rates],
        "noisy_success_min": float(rates.min()),
        "noisy_success_mean": float(rates.mean()),
        "noisy_lost_scenes": int((base & ~ok.all(axis=0)).sum()),
        **run_record(),
    }


def main(argv: list[str] | None = None) -> int:
    """``python -m wormjax.tasks.cartpole.report`` (module docstring)."""
    p = argparse.ArgumentParser(prog="python -m wormjax.tasks.cartpole.report", description=__doc__)
    p.add_argument("--params", required=True, help="a results folder with best.npy, or a .npy")
    p.add_argument("--scenes", type=int, default=100)
    p.add_argument("--seed", type=int, required=True, help="seed of the held-out start states")
    p.add_argument("--std", type=float, required=True, help="std of the weight noise")
    p.add_argument("--draws", type=int, default=20, help="perturbed copies")
    p.add_argument("--noise-seed", type=int, default=0)
    p.add_argument("--simulator", choices=SIMULATORS, default="mjx", help="default mjx")
    args = p.parse_args(argv)
    if args.scenes < 1 or args.draws < 1 or args.std < 0:
        p.error(
            f"--scenes {args.scenes} and --draws {args.draws} must be >= 1, --std {args.std} >= 0"
        )
    task = CartpoleTask.build()
    x = load_params_vector(args.params)
    if x.shape != (task.dim,):
        p.error(f"{args.params}: vector of shape {x.shape}; the controller has {task.dim}")
    result = weight_noise(
        task,
        x,
        args.std,
        args.draws,
        args.scenes,
        args.seed,
        noise_seed=args.noise_seed,
        simulator=args.simulator,
    )
    print(json.dumps(result, separators=(",", ":")))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
