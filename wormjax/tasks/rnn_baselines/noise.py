"""Noise resilience (paper Fig. 3F-K): white Gaussian noise on the sensory potentials.

Three measurements, each over many noise seeds at once (``jax.vmap``):

* :func:`layer_deviation_variance` (Fig. 3F/J): the DO network replayed open loop on recorded
  inputs with noise added to its sensory neurons; the variance over time of each neuron's deviation
  from its noiseless potential, averaged per layer (a neuron's layer is its synaptic distance from
  the sensory neurons, :func:`wormjax.analysis.pathways.sensory_depth`).
* :func:`output_error_variance` (Fig. 3H/I): for any controller (the DO network or a baseline),
  the variance over time of its speed and turn outputs' deviation from its own noiseless outputs on
  the same recorded inputs. Every model sees the same noise draws (same key per seed and episode).
* :func:`closed_loop_costs`: the Eq. 2 parking cost of any controller in the legacy closed loop
  from the authors' start, with the noise on its sensors.

A noise standard deviation of 0 adds exact zeros: the outputs equal the noiseless ones bit for bit.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.tasks.legacy_parking.loop import LTCParkPolicy, park_closed_loop, park_open_loop
from wormjax.tasks.legacy_parking.schedule import ParkSchedule

__all__ = [
    "noise_keys",
    "output_error_variance",
    "layer_deviation_variance",
    "layer_groups",
    "layer_means",
    "closed_loop_costs",
]


def noise_keys(key: jax.Array, seeds: int, episodes: int) -> jax.Array:
    """The noise key of each (seed, episode), shape (seeds, episodes): the same for every model,
    so all see the same noise (the closed loop's seed ``s`` uses ``[s, 0]``)."""
    per_seed = jax.random.split(key, seeds)
    return jax.vmap(lambda k: jax.vmap(lambda e: jax.random.fold_in(k, e))(jnp.arange(episodes)))(
        per_seed
    )


def _replays(policy, base_inputs: np.ndarray, stds, key: jax.Array, seeds: int, pick):
    """``pick(commands, extra, inputs_seen)`` of the replays at noise 0 and at each noise level.

    The reference (noise 0) runs through the same compiled function as the noisy replays, so the
    deviations at noise 0 are exact zeros rather than compile-dependent rounding.

    Returns ``(reference, noisy)``: arrays (seeds, episodes, time, ...), the second a list per std.
    """
    base = jnp.asarray(base_inputs)
    keys = noise_keys(key, seeds, base.shape[0])

    @jax.jit
    def replay(std):
        one = lambda k, u: pick(*park_open_loop(policy, u, k, std))
        return jax.vmap(lambda ks: jax.vmap(one)(ks, base))(keys)

    reference = replay(jnp.zeros((), base.dtype))
    return reference, [replay(jnp.asarray(s, base.dtype)) for s in stds]


def _mean_variance(reference: jax.Array, noisy: list[jax.Array]) -> np.ndarray:
    """Variance over time of each deviation, averaged over seeds and episodes: (stds, ...)."""
    return np.stack([np.asarray(jnp.var(n - reference, axis=2).mean(axis=(0, 1))) for n in noisy])


def output_error_variance(
    policy, base_inputs: np.ndarray, stds, key: jax.Array, seeds: int
) -> np.ndarray:
    """Variance of each output's noise-induced error, per noise level.

    Args:
        policy: A controller with the park policy interface (one episode).
        base_inputs: Recorded forced potentials, mV, shape (episodes, time, 4).
        stds: Noise standard deviations, mV.
        key: Noise key (use the same one for every model compared).
        seeds: Noise draws per episode.

    Returns:
        (stds, 2): mean over seeds and episodes of the variance over time of
        ``output(noisy) - output(clean)``, for speed (m/s)^2 and turn (rad/s)^2.
    """
    reference, noisy = _replays(policy, base_inputs, stds, key, seeds, lambda c, e, u: c)
    return _mean_variance(reference, noisy)


def layer_deviation_variance(
    policy: LTCParkPolicy, base_inputs: np.ndarray, stds, key: jax.Array, seeds: int
) -> np.ndarray:
    """Per-neuron variance of the potential's noise-induced deviation (an :class:`LTCParkPolicy`).

    A neuron's potential is its value after each tick, except for the sensory neurons, whose value
    is the forced potential their synapses act on during the tick (the noisy input itself).

    Returns:
        (stds, neurons), mV^2: mean over seeds and episodes of the variance over time of
        ``v(noisy) - v(clean)``.
    """
    b = policy.binding
    sensors = np.asarray([b.x, b.y, b.theta])
    pick = lambda c, e, u: e["v"].at[:, sensors].set(u[:, :3])
    reference, noisy = _replays(policy, base_inputs, stds, key, seeds, pick)
    return _mean_variance(reference, noisy)


def closed_loop_costs(
    policy, schedule: ParkSchedule, stds, key: jax.Array, seeds: int
) -> np.ndarray:
    """Eq. 2 costs in the closed loop from the authors' start, shape (stds, seeds).

    The noise of seed ``s`` is that of episode 0 of seed ``s`` in :func:`output_error_variance`.
    """
    keys = noise_keys(key, seeds, 1)[:, 0]

    @jax.jit
    def costs(std):
        return jax.vmap(
            lambda k: park_closed_loop(policy, schedule, (), noise_key=k, noise_std_mv=std)[0]
        )(keys)

    return np.stack([np.asarray(costs(jnp.float32(s))) for s in stds])


def layer_groups(circuit) -> dict[str, list[int]]:
    """Neuron indices by layer, in order: ``sensory``, ``inter, depth d`` for each synaptic distance
    d from the sensors (constant, pulse and unreachable neurons left out), ``motor``."""
    from wormjax.analysis.pathways import sensory_depth
    from wormjax.circuit.circuit import Role

    depth = sensory_depth(circuit)
    groups: dict[str, list[int]] = {"sensory": []}
    inter: dict[int, list[int]] = {}
    motor = []
    for i, n in enumerate(circuit.neurons):
        if n.role is Role.SENSORY:
            groups["sensory"].append(i)
        elif n.role is Role.MOTOR:
            motor.append(i)
        elif n.role not in (Role.CONSTANT, Role.PULSE) and depth[i] > 0:
            inter.setdefault(depth[i], []).append(i)
    for d in sorted(inter):
        groups[f"inter, depth {d}"] = inter[d]
    groups["motor"] = motor
    return groups


def layer_means(deviation: np.ndarray, circuit) -> tuple[dict[str, np.ndarray], dict[str, int]]:
    """:func:`layer_deviation_variance`'s (stds, neurons) averaged over each layer of
    :func:`layer_groups`: ``(layer -> (stds,), layer -> neuron count)``, empty layers left out."""
    groups = {k: idx for k, idx in layer_groups(circuit).items() if idx}
    means = {k: np.asarray(deviation)[:, idx].mean(axis=1) for k, idx in groups.items()}
    return means, {k: len(idx) for k, idx in groups.items()}
