"""The MJX parking street behind Brax's environment interface (``brax.envs.base.Env``), so Brax's
wrappers (``EpisodeWrapper``, ``VmapWrapper``, ``AutoResetWrapper``) and training agents (ES, ARS, PPO)
run on it unchanged.

``State.pipeline_state`` is the whole :class:`wormjax.tasks.parking.env.EnvState` (the MJX data, the scene,
the spot filter, the running cost). Actions are in [-1, 1] (what Brax's policies emit) and scaled to
(v, w) = (``V_SCALE_MPS`` a0, ``W_SCALE_RADPS`` a1). The reward of a step is minus the increase of the
Eq. 2 cost (plus collision cost), so an episode's return is minus the cost
:mod:`wormjax.tasks.parking.env` scores (:class:`wormjax.envs.brax_env.FunctionalBraxEnv`).

:class:`BraxSurrogateParkingEnv` is the kinematic surrogate (:mod:`wormjax.tasks.parking.surrogate`)
behind the same interface, actions and rewards: the cheap stage-1 task, for comparing optimisers on
a CPU.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp

from wormjax.envs.brax_env import FunctionalBraxEnv
from wormjax.rollout import Simulator
from wormjax.tasks.parking.env import (
    ParkingConfig,
    episode_metrics,
    make_task,
    relative_pose,
    reset,
    step,
)
from wormjax.tasks.parking.observations import OBS_SIZE
from wormjax.tasks.parking.surrogate import (
    SURROGATE_NOMINAL,
    surrogate_obs,
    surrogate_point_cost,
    surrogate_step,
)

__all__ = [
    "V_SCALE_MPS",
    "W_SCALE_RADPS",
    "command_from_action",
    "action_from_command",
    "BraxParkingEnv",
    "BraxSurrogateParkingEnv",
    "register",
]

V_SCALE_MPS = 0.3
W_SCALE_RADPS = 0.6


def command_from_action(action: jax.Array) -> jax.Array:
    """A Brax action (2,) in [-1, 1] (clipped) -> the rover command (v m/s, w rad/s)."""
    a = jnp.clip(action[:2], -1.0, 1.0)
    return jnp.stack([V_SCALE_MPS * a[0], W_SCALE_RADPS * a[1]])


def action_from_command(command: jax.Array) -> jax.Array:
    """The inverse of :func:`command_from_action` on its range: (v m/s, w rad/s) -> action (2,)."""
    return command / jnp.array([V_SCALE_MPS, W_SCALE_RADPS], command.dtype)


class BraxParkingEnv(FunctionalBraxEnv):
    """Brax ``Env`` over the MJX parking street (module docstring)."""

    def __init__(self, config: ParkingConfig | None = None, **kwargs) -> None:
        config = ParkingConfig() if config is None else config
        if kwargs:
            config = ParkingConfig(**{**config.__dict__, **kwargs})
        self.task = make_task(config)
        street = Simulator(
            functools.partial(reset, self.task),
            functools.partial(step, self.task),
            metrics=functools.partial(episode_metrics, self.task),
        )
        super().__init__(street, OBS_SIZE, 2, action=command_from_action)


class BraxSurrogateParkingEnv(FunctionalBraxEnv):
    """Brax ``Env`` over the kinematic surrogate from the spot flag (module docstring).

    ``pipeline_state`` is a dict: ``pose`` (3,) (x m, y m, heading rad from the flag), ``tick`` (ticks
    since the flag), ``cost`` (the Eq. 2 cost so far). Every reset is the same start (the surrogate
    has no scene); ``variant`` perturbs the response (:func:`surrogate_variants`). Metrics:
    ``position_error_m``, ``heading_error_deg`` (to the reference's last pose), ``cost``.

    Args:
        reference: Reference poses from the flag, shape (points, 3); default: the shipped manoeuvre
            every ``stride`` ticks.
        stride: Ticks between reference points.
        variant: (yaw-rate factor, speed factor, sideways drift m/rad), shape (3,).
        dt_s: Control period, s.
    """

    def __init__(self, reference=None, stride: int = 10, variant=None, dt_s: float = 0.01) -> None:
        if reference is None:
            from wormjax.tasks.parking.reference import load_reference

            reference = load_reference()[::stride]
        self.reference = jnp.asarray(reference, jnp.float32)
        self.stride = int(stride)
        self.variant = jnp.asarray(SURROGATE_NOMINAL if variant is None else variant, jnp.float32)
        self.dt_s = float(dt_s)
        surrogate = Simulator(
            self._reset, self._step, lambda s: surrogate_obs(s["pose"]), self._end
        )
        super().__init__(
            surrogate,
            OBS_SIZE,
            2,
            action=command_from_action,
            cost=lambda s: s["cost"],
            backend="surrogate",
        )

    def _end(self, s: dict) -> dict:
        d = relative_pose(s["pose"], self.reference[-1])
        return {
            "position_error_m": jnp.linalg.norm(d[:2]),
            "heading_error_deg": jnp.abs(jnp.degrees(d[2])),
            "cost": s["cost"],
        }

    def _reset(self, key) -> dict:
        zero = jnp.zeros((), jnp.float32)
        return {
            "pose": jnp.zeros((3,), jnp.float32),
            "tick": jnp.zeros((), jnp.int32),
            "cost": zero,
        }

    def _step(self, s: dict, command) -> dict:
        pose = surrogate_step(s["pose"], command, self.variant, self.dt_s)
        tick = s["tick"] + 1
        cost = s["cost"] + surrogate_point_cost(pose, tick, self.reference, self.stride)
        return {"pose": pose, "tick": tick, "cost": cost}


def register(name: str = "wormjax_parking") -> str:
    """Register :class:`BraxParkingEnv` with ``brax.envs`` (then ``brax.envs.get_environment(name)``)."""
    from brax import envs

    envs.register_environment(name, BraxParkingEnv)
    return name
