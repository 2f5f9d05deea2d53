"""The MJX parking street behind Brax's environment interface (``brax.envs.base.Env``), so Brax's
wrappers (``EpisodeWrapper``, ``VmapWrapper``, ``AutoResetWrapper``) and training agents (ES, ARS, PPO)
run on it unchanged.

``State.pipeline_state`` is the whole :class:`wormjax.envs.parking.EnvState` (the MJX data, the scene,
the spot filter, the running cost), so Brax's auto-reset restores all of it. Actions are in [-1, 1]
(what Brax's policies emit) and scaled to (v, w) = (``V_SCALE_MPS`` a0, ``W_SCALE_RADPS`` a1). The
reward of a step is minus the increase of the Eq. 2 cost (plus collision cost) in that step, so an
episode's return is minus the cost :mod:`wormjax.envs.parking` scores. ``done`` stays 0: episodes end
by Brax's ``EpisodeWrapper`` (``episode_length``).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from brax.envs.base import Env, State

from wormjax.envs.parking import ParkingConfig, episode_metrics, make_task, reset, step

__all__ = ["V_SCALE_MPS", "W_SCALE_RADPS", "BraxParkingEnv", "register"]

V_SCALE_MPS = 0.3
W_SCALE_RADPS = 0.6


class BraxParkingEnv(Env):
    """Brax ``Env`` over the MJX parking street (module docstring)."""

    def __init__(self, config: ParkingConfig = ParkingConfig(), **kwargs) -> None:
        if kwargs:
            config = ParkingConfig(**{**config.__dict__, **kwargs})
        self.task = make_task(config)

    def _metrics(self, s) -> dict:
        m = episode_metrics(self.task, s)
        return {k: jnp.asarray(v, jnp.float32) for k, v in m.items()}

    def reset(self, rng: jax.Array) -> State:
        s = reset(self.task, rng)
        zero = jnp.zeros((), jnp.float32)
        return State(s, s.obs, zero, zero, self._metrics(s), {})

    def step(self, state: State, action: jax.Array) -> State:
        a = jnp.clip(action, -1.0, 1.0)
        command = jnp.stack([V_SCALE_MPS * a[0], W_SCALE_RADPS * a[1]])
        s = step(self.task, state.pipeline_state, command)
        reward = (state.pipeline_state.cost - s.cost).astype(jnp.float32)
        # keep keys that Brax's wrappers added to the metrics (e.g. the evaluator's "reward")
        metrics = {**state.metrics, **self._metrics(s)}
        return state.replace(pipeline_state=s, obs=s.obs, reward=reward, metrics=metrics)

    @property
    def observation_size(self) -> int:
        return 17

    @property
    def action_size(self) -> int:
        return 2

    @property
    def backend(self) -> str:
        return "mjx"


def register(name: str = "wormjax_parking") -> str:
    """Register :class:`BraxParkingEnv` with ``brax.envs`` (then ``brax.envs.get_environment(name)``)."""
    from brax import envs

    envs.register_environment(name, BraxParkingEnv)
    return name
