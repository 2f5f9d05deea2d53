"""Imitation data: the DO network's sensory inputs and motor outputs in the legacy parking loop.

As in the paper (Section VIII-B), the baselines are trained to produce the DO network's motor outputs
from the same sensory inputs. Episodes are recorded from the DO network in closed loop, each from a
start pose jittered around the authors' (the origin, heading 0) and with white sensor noise on the
three sensory potentials, so that training and held-out episodes differ (different jitter and noise
draws from different keys).

Per tick (10 ms) an episode holds the four forced potentials the network saw, ``(x, y, theta,
pulse)`` in mV (noise included), and its two motor outputs ``(speed m/s, turn rad/s)`` (the
authors' parking networks have no termination output).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.circuit.compiled import CircuitParams, CircuitStructure
from wormjax.tasks.legacy_parking.loop import park_rollout
from wormjax.tasks.legacy_parking.schedule import ParkSchedule

__all__ = ["INPUT_NAMES", "OUTPUT_NAMES", "ImitationData", "record_imitation_data"]

INPUT_NAMES = ("x_mV", "y_mV", "theta_mV", "pulse_mV")
OUTPUT_NAMES = ("v_mps", "w_radps")


@dataclass(frozen=True)
class ImitationData:
    """Recorded DO-network episodes (NumPy arrays).

    Attributes:
        inputs_mv: Forced sensory potentials, mV, shape (episodes, time, 4), :data:`INPUT_NAMES`.
        outputs: Motor commands, shape (episodes, time, 2): speed m/s, turn rad/s.
        start_pose: Start (x m, y m, theta rad) of each episode, shape (episodes, 3).
        cost: The DO network's Eq. 2 cost in each episode, shape (episodes,).
        noise_std_mv: Sensor noise the episodes were recorded with, mV.
    """

    inputs_mv: np.ndarray
    outputs: np.ndarray
    start_pose: np.ndarray
    cost: np.ndarray
    noise_std_mv: float

    @property
    def n_episodes(self) -> int:
        return int(self.inputs_mv.shape[0])

    def save(self, path: str | Path, prefix: str = "") -> dict[str, np.ndarray]:
        """The arrays keyed for ``np.savez`` (written to ``path`` unless it is empty)."""
        arrays = {
            prefix + "inputs_mv": self.inputs_mv,
            prefix + "outputs": self.outputs,
            prefix + "start_pose": self.start_pose,
            prefix + "cost": self.cost,
            prefix + "noise_std_mv": np.float64(self.noise_std_mv),
        }
        if path:
            np.savez_compressed(path, **arrays)
        return arrays

    @classmethod
    def from_arrays(cls, arrays, prefix: str = "", source: str = "<arrays>") -> ImitationData:
        """Inverse of :meth:`save` (``arrays``: a dict or an open ``np.load``)."""
        try:
            return cls(
                inputs_mv=np.asarray(arrays[prefix + "inputs_mv"]),
                outputs=np.asarray(arrays[prefix + "outputs"]),
                start_pose=np.asarray(arrays[prefix + "start_pose"]),
                cost=np.asarray(arrays[prefix + "cost"]),
                noise_std_mv=float(arrays[prefix + "noise_std_mv"]),
            )
        except KeyError as exc:
            raise ValueError(f"{source}: no array {exc} (not an imitation data file?)") from None


def record_imitation_data(
    structure: CircuitStructure,
    params: CircuitParams,
    schedule: ParkSchedule,
    key: jax.Array,
    episodes: int,
    start_xy_m: float = 0.03,
    start_theta_rad: float = 0.03,
    noise_std_mv: float = 0.5,
) -> ImitationData:
    """Record ``episodes`` closed-loop episodes of one DO network (all at once, vmapped).

    Args:
        structure, params: The network, compiled from :func:`wormjax.tasks.legacy_parking.bind_park`'s output.
        schedule: The loop's timing (:func:`wormjax.tasks.legacy_parking.park_schedule`).
        key: Draws each episode's start jitter and noise.
        episodes: Number of episodes.
        start_xy_m: Start x and y are uniform in +-this, m.
        start_theta_rad: Start heading is uniform in +-this, rad.
        noise_std_mv: Standard deviation of the white noise on the sensory potentials, mV.
    """
    if episodes < 1:
        raise ValueError(f"record_imitation_data: episodes must be >= 1, got {episodes}")
    key_pose, key_noise = jax.random.split(key)
    dtype = params.w.dtype
    bound = jnp.asarray([start_xy_m, start_xy_m, start_theta_rad], dtype)
    poses = jax.random.uniform(key_pose, (episodes, 3), dtype, -1.0, 1.0) * bound
    noise_keys = jax.random.split(key_noise, episodes)

    def one(pose, k):
        cost, traj = park_rollout(
            structure,
            params,
            schedule,
            record=True,
            start_pose=pose,
            noise_key=k,
            noise_std_mv=noise_std_mv,
        )
        u = jnp.stack([traj["in_x_mV"], traj["in_y_mV"], traj["in_theta_mV"], traj["in_pulse_mV"]])
        return cost, u.T, jnp.stack([traj["motor_v"], traj["motor_w"]]).T

    cost, inputs, outputs = jax.jit(jax.vmap(one))(poses, noise_keys)
    return ImitationData(
        inputs_mv=np.asarray(inputs, np.float32),
        outputs=np.asarray(outputs, np.float32),
        start_pose=np.asarray(poses, np.float64),
        cost=np.asarray(cost, np.float64),
        noise_std_mv=float(noise_std_mv),
    )
