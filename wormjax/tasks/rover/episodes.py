"""Whole parking episodes of a policy in a batch of scenes, on MJX or MuJoCo's C engine, and the
figures ``evaluate`` reports of them.

:func:`run_episodes` is the one entry point for both simulators: MJX runs every scene in one
jitted, vmapped :func:`wormjax.rollout.rollout`; the C engine runs them with
:func:`wormjax.envs.mujoco_engine.host_rollout`, one ``mujoco.rollout`` call a tick for all
scenes, with each scene's own model (friction, mass). Both use the same
:mod:`wormjax.tasks.rover.env` functions, so the only difference is the physics step.
"""

from __future__ import annotations

import functools
from typing import Any

import jax
import numpy as np

from wormjax.envs.mujoco_engine import full_state, host_rollout
from wormjax.rollout import Policy, Simulator, rollout
from wormjax.tasks.evaluation import wilson_interval
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.street import Scene, SceneRanges

__all__ = ["SIMULATORS", "EPISODE_TICKS", "run_episodes", "summary"]

SIMULATORS = ("mjx", "mujoco")
"""``--simulator`` values."""
EPISODE_TICKS = 2000
"""Ticks of a whole episode (20 s: search, then parking)."""


def _record(state, c, obs, action):
    return {"pose": state.pose, "obs": obs, "action": action, "policy": c}


@functools.lru_cache(maxsize=8)
def _mjx_runner(env: rv.RoverEnv, policy: Policy, ticks: int, record: bool):
    sim = Simulator(reset=None, step=functools.partial(rv.step, env))

    def one(scene):
        out = rollout(sim, policy, rv.reset(env, scene), ticks, record=_record if record else None)
        return rv.episode_metrics(out.state), out.record

    return jax.jit(jax.vmap(one))


def run_episodes(
    env: rv.RoverEnv,
    policy: Policy,
    scenes: Scene,
    simulator: str = "mjx",
    ticks: int = EPISODE_TICKS,
    record: bool = False,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray] | None]:
    """Run ``policy`` for ``ticks`` ticks in each of the batched ``scenes`` on ``simulator``.

    Returns:
        ``(metrics, record)``: per-scene :func:`~wormjax.tasks.rover.env.episode_metrics` as numpy
        arrays, and with ``record`` the per-tick true ``pose``, ``obs``, ``action`` and policy
        state, (scenes, ticks, ...).

    Raises:
        ValueError: An unknown ``simulator``, or ``ticks`` < 1.
    """
    if simulator not in SIMULATORS:
        raise ValueError(f"simulator must be one of {SIMULATORS}, got {simulator!r}")
    if isinstance(ticks, bool) or not isinstance(ticks, int | np.integer) or ticks < 1:
        raise ValueError(f"ticks must be an int >= 1, got {ticks!r}")
    if simulator == "mjx":
        metrics, rec = _mjx_runner(env, policy, int(ticks), bool(record))(scenes)
    else:
        sim = _host_simulator(env)
        qpos = np.asarray(jax.vmap(functools.partial(rv.start_qpos, env))(scenes))
        out = host_rollout(
            sim,
            policy,
            full_state(sim.model, qpos),
            int(ticks),
            models=rv.scene_models(env, scenes, sim.model),
            init_args=scenes,
            record=_record if record else None,
        )
        metrics, rec = jax.vmap(rv.episode_metrics)(out.state), out.record
    metrics = {k: np.asarray(v) for k, v in metrics.items()}
    rec = {k: np.asarray(v) for k, v in rec.items()} if record else None
    return metrics, rec


@functools.lru_cache(maxsize=4)
def _host_simulator(env: rv.RoverEnv):
    return rv.host_simulator(env)


def summary(metrics: dict[str, np.ndarray], ranges: SceneRanges) -> dict[str, Any]:
    """The figures of a batch of parking episodes: ``success_rate`` with ``success_ci95`` (Wilson),
    ``collision_rate``, mean final errors, ``flagged_rate``, ``min_clearance_m`` (over all scenes
    and ticks, m) and the ``scene_ranges`` the scenes were drawn from."""
    n = int(metrics["parked"].shape[0])
    k = int(metrics["parked"].sum())
    return {
        "scenes": n,
        "success_rate": k / n,
        "success_ci95": list(wilson_interval(k, n)),
        "collision_rate": float(metrics["contact"].mean()),
        "mean_position_error_m": float(metrics["position_error_m"].mean()),
        "mean_heading_error_deg": float(metrics["heading_error_deg"].mean()),
        "flagged_rate": float(metrics["flagged"].mean()),
        "corners_in_spot_rate": float(metrics["corners_in_spot"].mean()),
        "min_clearance_m": float(metrics["min_clearance_m"].min()),
        "mean_odometry_error_m": float(metrics["odometry_error_m"].mean()),
        "scene_ranges": ranges.as_dict(),
    }
