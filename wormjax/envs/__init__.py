"""Task-independent pieces for simulated environments: where the MJCF models are, Brax's ``Env``
interface over a functional ``reset``/``step``, and MuJoCo's C engine as a closed-loop simulator
behind the same task functions as MJX (:mod:`wormjax.envs.mujoco_engine`). Each robot task keeps
its own environment in its package under :mod:`wormjax.tasks`.

The engine's names are imported on first use, so ``import wormjax.envs`` stays free of MuJoCo and
JAX (the configs and the registry import it)."""

from __future__ import annotations

from typing import Any

from wormjax.envs.mjcf import robots_dir

_ENGINE = (
    "Physics",
    "physics_of",
    "HostSimulator",
    "HostRollout",
    "state_slices",
    "full_state",
    "physics_from_state",
    "host_rollout",
)

__all__ = ["robots_dir", *_ENGINE]


def __getattr__(name: str) -> Any:
    if name in _ENGINE:
        from wormjax.envs import mujoco_engine

        return getattr(mujoco_engine, name)
    raise AttributeError(f"module 'wormjax.envs' has no attribute {name!r}")
