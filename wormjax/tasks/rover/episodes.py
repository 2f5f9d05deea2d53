"""Whole parking episodes of a policy in a batch of scenes, on MJX or MuJoCo's C engine, and the
figures ``evaluate`` reports of them.

:func:`run_episodes` is the one entry point for both simulators: MJX runs every scene in one
jitted, vmapped :func:`wormjax.rollout.rollout`; the C engine runs them with
:func:`wormjax.envs.mujoco_engine.host_episodes`, one ``mujoco.rollout`` call a tick for all
scenes, with each scene's own model (friction, mass). Both use the same
:mod:`wormjax.tasks.rover.env` functions, so the only difference is the physics step.
"""

from __future__ import annotations

import functools
from typing import Any

import jax
import numpy as np

from wormjax.envs.mujoco_engine import host_episodes
from wormjax.rollout import Policy, Simulator, rollout
from wormjax.tasks.evaluation import wilson_interval
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.street import Scene, SceneRanges

__all__ = [
    "SIMULATORS",
    "SCENE_KINDS",
    "EPISODE_TICKS",
    "AVOIDANCE_APPEAR_TICKS",
    "AVOIDANCE_REMOVE_TICKS",
    "AVOIDANCE_EPISODE_TICKS",
    "run_episodes",
    "run_avoidance",
    "summary",
    "avoidance_summary",
]

SIMULATORS = ("mjx", "mujoco")
"""``--simulator`` values."""
SCENE_KINDS = ("parking", "avoidance")
"""``--scene`` values."""
EPISODE_TICKS = 2000
"""Ticks of a whole episode (20 s: search, then parking)."""
AVOIDANCE_APPEAR_TICKS = 150
"""In avoidance scenes, ticks after the rover first reverses once the spot is flagged
(:data:`~wormjax.tasks.rover.env.REVERSING_MPS`) from which the obstacle may appear behind it: at
the first tick it backs up fast and straight with the box in free space
(:data:`~wormjax.tasks.rover.env.BACKING_MPS`, :data:`~wormjax.tasks.rover.env.STRAIGHT_RADPS`,
:func:`~wormjax.tasks.rover.env.in_free_space`; 1.5 s or more: it is reversing into the spot).
Counted from the flag until ``pull_up`` could drive forward to the arc's start (2026-12-18), which
put the obstacle behind a rover still driving away from it, and then from the first reversing
tick alone, which put it mostly in ``arc_in``'s pivot."""
AVOIDANCE_REMOVE_TICKS = 500
"""Ticks after it appears that the obstacle is taken away, in half of the avoidance scenes."""
AVOIDANCE_EPISODE_TICKS = EPISODE_TICKS + AVOIDANCE_REMOVE_TICKS
"""Ticks of an avoidance episode: a whole episode plus the time the rover waits."""


def _record(state, c, obs, action):
    return {
        "pose": state.pose,
        "obs": obs,
        "action": action,
        "policy": c,
        "appear_tick": state.appear_tick,
        "obstacle": state.obstacle,
    }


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
        arrays, and with ``record`` the per-tick true ``pose``, ``obs``, ``action``, policy
        state, ``appear_tick`` (the tick the avoidance obstacle appeared, -1 before) and
        ``obstacle`` (its box, far away when absent, :attr:`~wormjax.tasks.rover.env.EnvState.obstacle`),
        (scenes, ticks, ...).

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
        metrics, rec = host_episodes(
            sim,
            policy,
            jax.vmap(functools.partial(rv.start_qpos, env))(scenes),
            int(ticks),
            models=rv.scene_models(env, scenes, sim.model),
            scenes=scenes,
            record=_record if record else None,
        )
    metrics = {k: np.asarray(v) for k, v in metrics.items()}
    rec = {k: np.asarray(v) for k, v in rec.items()} if record else None
    return metrics, rec


def run_avoidance(
    ranges: SceneRanges,
    policy: Policy,
    scenes: Scene,
    simulator: str = "mjx",
    ticks: int = AVOIDANCE_EPISODE_TICKS,
) -> dict[str, np.ndarray]:
    """Avoidance episodes of ``ticks`` ticks: in every scene an obstacle appears
    :data:`~wormjax.tasks.rover.env.OBSTACLE_BEHIND_M` behind the rover at the first tick, from
    :data:`AVOIDANCE_APPEAR_TICKS` after it starts reversing once the spot is flagged, that it
    backs up fast and straight with the box in free space (none in a scene where it never
    does); in the first
    half of the scenes it is taken away :data:`AVOIDANCE_REMOVE_TICKS` later, in the second half it
    stays. Returns the per-scene metrics with ``removed`` (bool) added."""
    n = int(np.shape(scenes.friction)[0])
    half = (n + 1) // 2
    parts = []
    for lo, hi, remove in ((0, half, AVOIDANCE_REMOVE_TICKS), (half, n, -1)):
        if hi <= lo:
            continue
        env = _avoidance_env(ranges, remove)
        part = jax.tree.map(lambda a: a[lo:hi], scenes)
        m, _ = run_episodes(env, policy, part, simulator, ticks)
        m["removed"] = np.full(hi - lo, remove >= 0)
        parts.append(m)
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


@functools.lru_cache(maxsize=4)
def _avoidance_env(ranges: SceneRanges, remove_after: int) -> rv.RoverEnv:
    return rv.make_env(ranges, AVOIDANCE_APPEAR_TICKS, remove_after)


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


def avoidance_summary(metrics: dict[str, np.ndarray], ranges: SceneRanges) -> dict[str, Any]:
    """The figures of avoidance episodes (:func:`run_avoidance`): ``collision_rate``,
    ``min_clearance_m`` (the smallest footprint separation from the cars, the curb and the
    obstacle over all scenes and ticks, m), ``min_obstacle_clearance_m`` (from the avoidance
    obstacle alone, while it is there),
    ``stopped_rate`` (scenes where the rover came to rest while the obstacle was there),
    ``parked_after_removal_rate`` (of the scenes whose obstacle was taken away) and
    ``success_rate`` (no collision and stopped) with its Wilson interval."""
    n = int(metrics["contact"].shape[0])
    ok = ~metrics["contact"] & metrics["stopped"]
    removed = metrics["removed"]
    return {
        "scenes": n,
        "scene": "avoidance",
        "success_rate": float(ok.mean()),
        "success_ci95": list(wilson_interval(int(ok.sum()), n)),
        "collision_rate": float(metrics["contact"].mean()),
        "min_clearance_m": float(metrics["min_clearance_m"].min()),
        "min_obstacle_clearance_m": float(metrics["min_obstacle_clearance_m"].min()),
        "stopped_rate": float(metrics["stopped"].mean()),
        "parked_after_removal_rate": float(metrics["parked"][removed].mean())
        if removed.any()
        else None,
        "mean_position_error_m": float(metrics["position_error_m"].mean()),
        "mean_heading_error_deg": float(metrics["heading_error_deg"].mean()),
        "scene_ranges": ranges.as_dict(),
    }
