"""Sensor and motor maps: how a circuit exchanges values with its environment.

Following the authors' artificial sensory and motor neurons (paper Sec. III-A, ref. [9]):

* a :class:`SensorMap` turns an observation into the potential forced on a sensory neuron,
  ``V = gain * value + offset`` (mV), unclipped as in the authors' code;
* a :class:`MotorMap` turns motor-neuron potentials into actuator commands: each
  :class:`MotorChannel` is ``clip(gain * V + offset, low, high)``, and an action is the signed sum of
  its channels (e.g. turn = left channel - right channel).

Both are static (frozen dataclasses of floats) so they can be closed over or passed as static args.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

__all__ = [
    "SensorMap",
    "MotorChannel",
    "MotorMap",
    "encode_sensors",
    "decode_motors",
    "motor_actions",
]


@dataclass(frozen=True)
class SensorMap:
    """Affine observation -> mV maps, one per observation variable.

    Attributes:
        gain_mv: mV per unit of each observation (e.g. mV/m, mV/rad).
        offset_mv: Potential of each sensory neuron when its observation is 0, mV.
    """

    gain_mv: tuple[float, ...]
    offset_mv: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.gain_mv) != len(self.offset_mv):
            raise ValueError(
                f"SensorMap has {len(self.gain_mv)} gains but {len(self.offset_mv)} offsets."
            )


def encode_sensors(sensor_map: SensorMap, values: jax.Array) -> jax.Array:
    """Observation values, shape (sensors, *batch), -> sensory potentials, mV, same shape."""
    trailing = (1,) * (values.ndim - 1)
    gain = jnp.asarray(sensor_map.gain_mv, values.dtype).reshape((-1,) + trailing)
    offset = jnp.asarray(sensor_map.offset_mv, values.dtype).reshape((-1,) + trailing)
    return gain * values + offset


@dataclass(frozen=True)
class MotorChannel:
    """One bounded affine read-out of a motor neuron.

    Attributes:
        neuron: Index of the motor neuron.
        action: Index of the action this channel contributes to.
        gain: Action units per mV.
        offset: Action value at 0 mV.
        low: Lower bound of the channel's output.
        high: Upper bound of the channel's output.
        sign: +1 or -1: how the channel enters its action's sum.
    """

    neuron: int
    action: int
    gain: float
    offset: float
    low: float
    high: float
    sign: float = 1.0

    @classmethod
    def bounded_affine(
        cls,
        neuron: int,
        action: int,
        v_low_mv: float,
        v_high_mv: float,
        out_low: float,
        out_high: float,
        sign: float = 1.0,
    ) -> MotorChannel:
        """The authors' ``bounded_affine``: ``v_low_mv -> out_low`` and ``v_high_mv -> out_high``.

        Slope and intercept are formed in float32 exactly as their C++ does
        (``k = (y1 - y0) / (x1 - x0)``, ``d = y0 - k x0``), so the read-out matches theirs bit for bit.
        """
        f32 = np.float32
        k = f32(f32(out_high) - f32(out_low)) / f32(f32(v_high_mv) - f32(v_low_mv))
        d = f32(f32(out_low) - f32(k * f32(v_low_mv)))
        return cls(neuron, action, float(k), float(d), float(out_low), float(out_high), sign)

    def __post_init__(self) -> None:
        if self.low > self.high:
            raise ValueError(
                f"MotorChannel for neuron {self.neuron}: low {self.low} > high {self.high}."
            )
        if self.sign not in (1.0, -1.0):
            raise ValueError(f"MotorChannel sign must be +1 or -1, got {self.sign}.")


@dataclass(frozen=True)
class MotorMap:
    """Motor neurons -> actions.

    Attributes:
        channels: The channels; several may feed one action.
        n_actions: Number of actions.
    """

    channels: tuple[MotorChannel, ...]
    n_actions: int

    def __post_init__(self) -> None:
        for c in self.channels:
            if not 0 <= c.action < self.n_actions:
                raise ValueError(
                    f"MotorChannel for neuron {c.neuron} feeds action {c.action}, "
                    f"but the map has actions 0..{self.n_actions - 1}."
                )


def decode_motors(motor_map: MotorMap, v: jax.Array) -> jax.Array:
    """Potentials of all neurons (mV, shape (neurons, *batch)) -> actions, (n_actions, *batch)."""
    return jnp.stack(motor_actions(motor_map, v, v.dtype))


def motor_actions(motor_map: MotorMap, v, dtype) -> list[jax.Array]:
    """:func:`decode_motors` as a list of the ``n_actions`` actions, each shape (*batch,); ``v``
    is anything indexed by neuron (an array (neurons, *batch), or a list of rows inside a kernel)."""
    actions = [jnp.zeros((), dtype)] * motor_map.n_actions
    for c in motor_map.channels:
        out = jnp.clip(c.gain * v[c.neuron] + c.offset, c.low, c.high)
        actions[c.action] = actions[c.action] + out if c.sign > 0 else actions[c.action] - out
    return actions
