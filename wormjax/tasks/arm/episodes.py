"""Whole pick-and-place episodes of a policy in a batch of scenes, on MJX or MuJoCo's C engine.

:func:`run_episodes` is the one entry point for both simulators. MJX runs every scene in one jitted
:func:`wormjax.rollout.rollout`, batched by :func:`scene_batch`: ``vmap`` on an accelerator, but
``lax.map`` (one scene after another) on a CPU, where XLA's code for MJX's vmapped kinematics of
the arm's 11-body chain is about 100 times slower than one scene at a time (measured by
``benchmarks/arm_physics.py --impl both``; docs/mjx_arm.md). The C engine runs them with
:func:`wormjax.envs.mujoco_engine.host_episodes` with each scene's own model (mass, friction). Both
use the same :mod:`wormjax.tasks.arm.env` functions, so the only difference is the physics step.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import jax
import mujoco
import numpy as np

from wormjax.envs.mujoco_engine import host_episodes
from wormjax.rollout import Policy, Simulator, rollout
from wormjax.tasks.arm import env as E
from wormjax.tasks.arm.scenes import ArmScene

__all__ = ["SIMULATORS", "scene_batch", "run_episodes"]

SIMULATORS = ("mjx", "mujoco")
"""``--simulator`` values."""


def scene_batch(fn: Callable, scenes: Any) -> Any:
    """``fn`` over the leading axis of ``scenes``: ``vmap`` on a GPU or TPU, ``lax.map`` on a CPU
    (module docstring)."""
    if jax.default_backend() == "cpu":
        return jax.lax.map(fn, scenes)
    return jax.vmap(fn)(scenes)


def _record(state, c, obs, action):
    return {
        "obs": obs,
        "action": action,
        "grip": state.grip,
        "obj": state.obj,
        "held": state.held,
        "policy": c,
    }


@functools.lru_cache(maxsize=8)
def _mjx_runner(env: E.ArmEnv, policy: Policy, ticks: int, record: bool):
    sim = Simulator(reset=None, step=functools.partial(E.step, env))

    def one(scene):
        out = rollout(sim, policy, E.reset(env, scene), ticks, record=_record if record else None)
        return E.episode_metrics(env, out.state), out.record

    return jax.jit(lambda scenes: scene_batch(one, scenes))


def run_episodes(
    env: E.ArmEnv,
    policy: Policy,
    scenes: ArmScene,
    simulator: str = "mjx",
    ticks: int | None = None,
    record: bool = False,
    host_model: mujoco.MjModel | None = None,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray] | None]:
    """Run ``policy`` for ``ticks`` ticks (default: the episode) in each of the batched
    ``scenes`` on ``simulator``.

    ``host_model`` is the plain model of the C engine's episodes (default: the shipped MJCF;
    pass the one ``env`` was made from when it differs).

    Returns:
        ``(metrics, record)``: per-scene :func:`~wormjax.tasks.arm.env.episode_metrics` as numpy
        arrays, and with ``record`` the per-tick ``obs``, ``action``, true ``grip`` and ``obj``,
        ``held`` and the ``policy`` state (a circuit's potentials; any pytree), (scenes, ticks, ...).

    Raises:
        ValueError: An unknown ``simulator``, or ``ticks`` < 1.
    """
    if simulator not in SIMULATORS:
        raise ValueError(f"simulator must be one of {SIMULATORS}, got {simulator!r}")
    ticks = E.episode_ticks(env) if ticks is None else ticks
    if isinstance(ticks, bool) or not isinstance(ticks, int | np.integer) or ticks < 1:
        raise ValueError(f"ticks must be an int >= 1, got {ticks!r}")
    if simulator == "mjx":
        metrics, rec = _mjx_runner(env, policy, int(ticks), bool(record))(scenes)
    else:
        sim = E.host_simulator(env, host_model)
        metrics, rec = host_episodes(
            sim,
            policy,
            jax.vmap(functools.partial(E.start_qpos, env))(scenes),
            int(ticks),
            models=E.scene_models(env, scenes, sim.model),
            scenes=scenes,
            record=_record if record else None,
        )
    metrics = {k: np.asarray(v) for k, v in metrics.items()}
    rec = {k: jax.tree.map(np.asarray, v) for k, v in rec.items()} if record else None
    return metrics, rec
