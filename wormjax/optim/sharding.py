"""A memetic population spread over devices: particles split along a ``particles`` mesh axis.

The population and its costs are sharded on their particle axis; everything else in the
:class:`~wormjax.optim.memetic.MemeticState` (best, counters, step size, key) is replicated. The
round is jitted with these shardings in and out, and XLA partitions the vmapped rollouts so each
device evaluates its own particles; the elite selection and resampling gather what they need. With
JAX's sharding-invariant random numbers the search is the same computation on any number of devices
(``tests/test_sharding.py`` checks that 4 CPU devices give the one-device run's result).

Multi-host is not supported yet: the CLI calls ``jax.distributed.initialize()`` when
``WORMJAX_DISTRIBUTED=1`` (coordinator address, process count and id from
``JAX_COORDINATOR_ADDRESS``, ``JAX_NUM_PROCESSES``, ``JAX_PROCESS_ID``), and the mesh then spans every
host's devices, but :func:`shard_state` uses ``jax.device_put``, which needs all devices addressable
from one process; a per-host build (``jax.make_array_from_process_local_data``) is still to do.
"""

from __future__ import annotations

import dataclasses
import os

import jax
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from wormjax.optim.memetic import MemeticState

__all__ = [
    "PARTICLES",
    "one_cpu_device_per_core",
    "population_mesh",
    "memetic_shardings",
    "shard_state",
]

PARTICLES = "particles"
"""Name of the mesh axis the particles are split along."""
_PER_PARTICLE = ("population", "cost")
"""The state's fields with a leading particle axis (the rest are replicated)."""


def one_cpu_device_per_core() -> None:
    """Ask XLA for one host (CPU) device per core, unless ``XLA_FLAGS`` already sets a count.

    On a CPU JAX has one device by default and one computation runs mostly on one core; with a
    device per core, work split over them with no collective inside (``shard_map`` of a population
    evaluation, as ``benchmarks/legacy_closed_loop.py`` does) uses every core: about 2x on the
    2-core dev machine (BENCHMARKS.md). XLA reads the flag when JAX creates its backends, so call
    this before the first computation; later calls change nothing. Devices other than the CPU are
    unaffected.

    Caution: a whole memetic round split over host devices (``experiment.devices = 2`` on a CPU)
    contains XLA collectives (the elite selection gathers the costs), and on the 2-core dev machine
    XLA's in-process CPU collectives stalled in 3 of 5 such runs (one device's thread never reached
    an all-gather; XLA ends the process after 40 s). The CLI therefore does not call this.
    """
    flags = os.environ.get("XLA_FLAGS", "")
    if "xla_force_host_platform_device_count" not in flags:
        cores = os.cpu_count() or 1
        os.environ["XLA_FLAGS"] = f"{flags} --xla_force_host_platform_device_count={cores}".strip()


def population_mesh(n_devices: int = 0) -> Mesh:
    """A 1-D mesh over the first ``n_devices`` devices (0: all of them).

    Raises:
        ValueError: If more devices are asked for than exist.
    """
    devices = jax.devices()
    n = len(devices) if n_devices == 0 else n_devices
    if n < 1 or n > len(devices):
        raise ValueError(
            f"{n_devices} devices asked for; {len(devices)} available ({devices[0].platform})"
        )
    return Mesh(np.asarray(devices[:n]), (PARTICLES,))


def memetic_shardings(mesh: Mesh) -> MemeticState:
    """Shardings of a memetic state on ``mesh`` (a pytree of the state's structure)."""
    split = NamedSharding(mesh, PartitionSpec(PARTICLES))
    whole = NamedSharding(mesh, PartitionSpec())
    return MemeticState(
        **{
            f.name: split if f.name in _PER_PARTICLE else whole
            for f in dataclasses.fields(MemeticState)
        }
    )


def shard_state(state: MemeticState, mesh: Mesh) -> MemeticState:
    """``state`` placed on ``mesh`` (the population split along its particle axis).

    Raises:
        ValueError: If the population does not split evenly over the mesh.
    """
    n = mesh.devices.size
    if state.population.shape[0] % n:
        raise ValueError(
            f"a population of {state.population.shape[0]} does not split over {n} devices"
        )
    return jax.device_put(state, memetic_shardings(mesh))
