"""A memetic population spread over devices: particles split along a ``particles`` mesh axis.

The population and its costs are sharded on their particle axis; everything else in the
:class:`~wormjax.optim.memetic.MemeticState` (best, counters, step size, key) is replicated. The
round is jitted with these shardings in and out, and XLA partitions the vmapped rollouts so each
device evaluates its own particles; the elite selection and resampling gather what they need. With
JAX's sharding-invariant random numbers the search is the same computation on any number of devices
(``tests/test_sharding.py`` checks that 4 CPU devices give the one-device run's result).

Several hosts: after ``jax.distributed.initialize()`` the mesh spans every process's devices and
:func:`shard_state` gives each process only its own devices' shards; a compiled round then runs on
all hosts at once (``tests/test_multihost.py``: two CPU processes of two devices each give the
one-device result). ``wormjax run`` does this when ``WORMJAX_DISTRIBUTED=1`` (coordinator address,
process count and id from ``JAX_COORDINATOR_ADDRESS``, ``JAX_NUM_PROCESSES``, ``JAX_PROCESS_ID``;
gloo collectives on CPUs): every process runs the same command with the same ``--out``, reads
results through :func:`host_value`, and only process 0 (:func:`is_writer`) writes the run folder
(metrics, checkpoints, outputs); on ``--resume`` process 0 reads the checkpoint and sends it to
the others.

:class:`SplitRound` is a whole round with no collective: each device runs the round's local
search (:func:`wormjax.optim.memetic.local_search`) on its own particles, the results are copied to
one device once a round, and :func:`~wormjax.optim.memetic.finish_round` (best, step size,
resampling) runs there; the same result as one device, bit for bit. ``wormjax run`` uses it on a
CPU with ``experiment.devices`` > 1 (with one host device per core from
:func:`one_cpu_device_per_core`), where XLA's in-process collectives can stall.

:class:`SplitStep` is the same for an optimiser with ``ask`` / ``tell`` (evosax's strategies): the
asked population is split over the devices, each evaluates its share, the costs come back to one
device, where ``tell`` runs; the same state as the one-device step.

:func:`split_population` is the collective-free counterpart for evaluating a population (no
selection): each device evaluates its own particles, in cache-sized chunks; with
:func:`one_cpu_device_per_core` it uses every core of a CPU (BENCHMARKS.md).
"""

from __future__ import annotations

import dataclasses
import os

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from wormjax.optim import memetic
from wormjax.optim.memetic import MemeticParams, MemeticState, MemeticStructure

__all__ = [
    "PARTICLES",
    "one_cpu_device_per_core",
    "population_mesh",
    "memetic_shardings",
    "shard_state",
    "replicate",
    "SplitRound",
    "SplitStep",
    "split_population",
    "is_key",
    "host_value",
    "is_writer",
]

PARTICLES = "particles"
"""Name of the mesh axis the particles are split along."""
_PER_PARTICLE = ("population", "cost")
"""The state's fields with a leading particle axis (the rest are replicated)."""


def one_cpu_device_per_core(count: int = 0) -> None:
    """Ask XLA for one host (CPU) device per core (or ``count`` of them, if given), unless
    ``XLA_FLAGS`` already sets a count.

    On a CPU JAX has one device by default and one computation runs mostly on one core; with a
    device per core, work split over them with no collective inside (``shard_map`` of a population
    evaluation, as ``benchmarks/legacy_closed_loop.py`` does) uses every core: about 2x on the
    2-core dev machine (BENCHMARKS.md). XLA reads the flag when JAX creates its backends, so call
    this before the first computation; later calls change nothing. Devices other than the CPU are
    unaffected.

    A whole memetic round partitioned by XLA over host devices contains collectives (the elite
    selection gathers the costs), and on the 2-core dev machine XLA's in-process CPU collectives
    stalled in 3 of 5 such runs (one device's thread never reached an all-gather; XLA ends the
    process after 40 s); :class:`SplitRound` has none. ``wormjax run`` calls this with the
    config's ``experiment.devices`` when it is above 1.
    """
    flags = os.environ.get("XLA_FLAGS", "")
    if "xla_force_host_platform_device_count" not in flags:
        n = count or os.cpu_count() or 1
        os.environ["XLA_FLAGS"] = f"{flags} --xla_force_host_platform_device_count={n}".strip()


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


def _place(tree, shardings):
    """``tree`` placed with ``shardings`` (a pytree of its structure, or one sharding for all), each
    process supplying the shards its own devices hold from its copy (typed keys: their raw data,
    placed and wrapped again)."""

    def place(x, sharding):
        host = host_value(x)
        placed = jax.make_array_from_callback(host.shape, sharding, lambda i: host[i])
        return (
            jax.random.wrap_key_data(placed, impl=jax.random.key_impl(x)) if is_key(x) else placed
        )

    if isinstance(shardings, jax.sharding.Sharding):
        return jax.tree.map(lambda x: place(x, shardings), tree)
    return jax.tree.map(place, tree, shardings)


def shard_state(state: MemeticState, mesh: Mesh) -> MemeticState:
    """``state`` placed on ``mesh`` (the population split along its particle axis).

    Each process supplies only the shards its own devices hold, taken from its copy of ``state``
    (``jax.make_array_from_callback``), so this works on one host and across hosts alike: under
    ``jax.distributed`` every process builds the same initial state from the same seed and the mesh
    spans every host's devices.

    Raises:
        ValueError: If the population does not split evenly over the mesh.
    """
    n = mesh.devices.size
    if state.population.shape[0] % n:
        raise ValueError(
            f"a population of {state.population.shape[0]} does not split over {n} devices"
        )
    return _place(state, memetic_shardings(mesh))


def replicate(tree, mesh: Mesh):
    """``tree`` (arrays, Python scalars, PRNG keys) placed whole on every device of ``mesh`` (each
    process from its own copy, as :func:`shard_state` does): a round's key and hyper-parameters."""
    return _place(tree, NamedSharding(mesh, PartitionSpec()))


def _specs(shardings):
    return jax.tree.map(lambda s: s.spec, shardings)


def _shapes_on(tree, sharding):
    """``tree``'s arrays (or shapes) as ``jax.ShapeDtypeStruct`` placed by ``sharding``: what a
    part that runs there is lowered for."""
    return jax.tree.map(lambda x: jax.ShapeDtypeStruct(x.shape, x.dtype, sharding=sharding), tree)


class SplitRound:
    """One memetic round of ``cost_fn`` over the devices of ``mesh``, with no collective.

    ``round_fn = SplitRound(cost_fn, structure, mesh)``; ``round_fn(key, state, params)`` takes a
    state placed by :func:`shard_state` and returns ``(state, metrics)``, as the memetic
    optimiser's step (:func:`wormjax.optim.memetic.make`) jitted with :func:`memetic_shardings`
    does (the round drawn from ``key``, which replaces ``state.key``; ``state.key`` itself gives
    :func:`~wormjax.optim.memetic.run_round` of ``state``), and the same state bit for bit as that
    round on one device:

    1. each device runs :func:`~wormjax.optim.memetic.local_search` on its own particles
       (``shard_map``; the random draws are the whole population's rows, nothing is exchanged);
    2. the population, its costs and the counters are copied to the mesh's first device (a
       device-to-device copy, not a collective), where
       :func:`~wormjax.optim.memetic.finish_round` keeps the best, adapts the step and resamples;
    3. the new state is split over the devices again.

    One process only (the copy needs every shard addressable); across hosts jit the round with
    :func:`memetic_shardings` instead. ``cost_fn`` maps particles (n, dim) to costs (n,) and is
    traced for one device's share, ``structure.pop_size / devices`` particles.
    """

    def __init__(self, cost_fn, structure: MemeticStructure, mesh: Mesh) -> None:
        n = mesh.devices.size
        if structure.pop_size % n:
            raise ValueError(
                f"a population of {structure.pop_size} does not split over {n} devices"
            )
        share = structure.pop_size // n

        def local(key, state: MemeticState, params: MemeticParams) -> memetic.LocalSearch:
            offset = jax.lax.axis_index(PARTICLES) * share
            return memetic.local_search(state.replace(key=key), cost_fn, structure, params, offset)

        def finish(key, state: MemeticState, found, params: MemeticParams):
            state = memetic.finish_round(state.replace(key=key), found, structure, params)
            return state, memetic.round_metrics(state)

        self._mesh = mesh
        self._shardings = memetic_shardings(mesh)
        self._home = mesh.devices.flat[0]
        self._local = jax.jit(
            jax.shard_map(
                local,
                mesh=mesh,
                in_specs=(PartitionSpec(), _specs(self._shardings), PartitionSpec()),
                out_specs=PartitionSpec(PARTICLES),
                check_vma=False,
            )
        )
        self._finish = jax.jit(finish)

    def compile(self, key, state: MemeticState, params: MemeticParams) -> SplitRound:
        """Compile both parts for these shapes ahead of the first round; returns ``self``."""
        key, params = replicate((key, params), self._mesh)
        found = jax.eval_shape(self._local, key, state, params)
        self._local = self._local.lower(key, state, params).compile()
        home = jax.sharding.SingleDeviceSharding(self._home)
        self._finish = self._finish.lower(*_shapes_on((key, state, found, params), home)).compile()
        return self

    def __call__(self, key, state: MemeticState, params: MemeticParams):
        key, params = replicate((key, params), self._mesh)
        found = self._local(key, state, params)
        state, metrics = self._finish(*jax.device_put((key, state, found, params), self._home))
        return jax.device_put(state, self._shardings), metrics


class SplitStep:
    """One step of an ``ask`` / ``tell`` optimiser (:class:`~wormjax.optim.base.Optimizer`) whose
    population is evaluated over the devices of ``mesh``, with no collective.

    ``step_fn = SplitStep(optimizer, cost_fn, mesh)``; ``step_fn(key, state, hyper)`` returns
    ``(state, metrics)`` as ``optimizer.step(key, state, cost_fn, hyper)`` does, the state on the
    mesh's first device:

    1. ``ask`` on the first device (the first key of ``jax.random.split(key)``, as ``step``);
    2. the asked population (pop, dim) is copied in equal shares to the devices, each evaluates its
       own (``shard_map`` of ``cost_fn``, traced for ``pop / devices`` particles);
    3. the costs are copied back, and ``tell`` (the second key) ends the step there.

    One process only (every shard must be addressable). ``cost_fn`` maps (n, dim) to (n,).
    """

    def __init__(self, optimizer, cost_fn, mesh: Mesh) -> None:
        if optimizer.ask is None or optimizer.tell is None:
            raise ValueError(f"optimiser {optimizer.name!r} has no ask / tell to split a step by")
        n = mesh.devices.size
        if optimizer.pop_size % n:
            raise ValueError(
                f"a population of {optimizer.pop_size} does not split over {n} devices"
            )
        self._mesh = mesh
        self._home = jax.sharding.SingleDeviceSharding(mesh.devices.flat[0])
        self._split = NamedSharding(mesh, PartitionSpec(PARTICLES))
        self._ask = jax.jit(optimizer.ask)
        self._tell = jax.jit(optimizer.tell)
        self._cost = jax.jit(
            jax.shard_map(
                cost_fn,
                mesh=mesh,
                in_specs=PartitionSpec(PARTICLES),
                out_specs=PartitionSpec(PARTICLES),
                check_vma=False,
            )
        )

    def _on_home(self, key, state, hyper):
        """``(ask's key, tell's key, state, hyper)`` on the first device (the keys as ``step``
        splits them)."""
        return jax.device_put((*jax.random.split(key), state, hyper), self._home)

    def compile(self, key, state, hyper) -> SplitStep:
        """Compile the three parts for these shapes ahead of the first step; returns ``self``."""
        key_ask, key_tell, state, hyper = self._on_home(key, state, hyper)
        x, pending = jax.eval_shape(self._ask, key_ask, state, hyper)
        self._ask = self._ask.lower(key_ask, state, hyper).compile()
        x_split = _shapes_on(x, self._split)
        cost = jax.eval_shape(self._cost, x_split)
        self._cost = self._cost.lower(x_split).compile()
        x, cost, pending = _shapes_on((x, cost, pending), self._home)
        self._tell = self._tell.lower(key_tell, x, cost, pending, hyper).compile()
        return self

    def __call__(self, key, state, hyper):
        key_ask, key_tell, state, hyper = self._on_home(key, state, hyper)
        x, pending = self._ask(key_ask, state, hyper)
        cost = self._cost(jax.device_put(x, self._split))
        return self._tell(key_tell, x, jax.device_put(cost, self._home), pending, hyper)


def split_population(fn, mesh: Mesh | None = None, chunk: int = 0):
    """``fn`` applied to a population in pieces, with no collective between the pieces.

    ``fn(*arrays)`` takes and returns arrays (or pytrees of arrays) whose LAST axis is the
    particle axis (wormjax's trailing layout, e.g. ``w`` (synapses, batch) -> costs (batch,)). The
    returned function gives the same result for the whole population, computed:

    * split over the devices of ``mesh`` (``shard_map``: each device evaluates its own particles,
      nothing is exchanged; the output stays split along the particles), and
    * on each device ``chunk`` particles at a time (``lax.map``; 0: all at once), which keeps the
      working set in cache on a CPU (BENCHMARKS.md: about 2x at batch 4096 on the dev machine).

    The batch must split evenly into devices x chunks. Not jitted itself.
    """

    def chunked(*arrays):
        batch = jax.tree.leaves(arrays)[0].shape[-1]
        if not chunk or batch <= chunk:
            return fn(*arrays)
        if batch % chunk:
            raise ValueError(f"a batch of {batch} particles does not split into chunks of {chunk}")
        n = batch // chunk

        def to_blocks(x):  # (..., batch) -> (n, ..., chunk)
            return jnp.moveaxis(x.reshape(x.shape[:-1] + (n, chunk)), -2, 0)

        def from_blocks(y):  # (n, ..., chunk) -> (..., batch)
            return jnp.moveaxis(y, 0, -2).reshape(y.shape[1:-1] + (batch,))

        out = jax.lax.map(lambda xs: fn(*xs), jax.tree.map(to_blocks, arrays))
        return jax.tree.map(from_blocks, out)

    if mesh is None or mesh.devices.size == 1:
        return chunked

    def spec(x):
        return PartitionSpec(*([None] * (x.ndim - 1) + [PARTICLES]))

    def split(*arrays):
        out_shape = jax.eval_shape(fn, *arrays)  # the pieces' output ranks equal the whole's
        return jax.shard_map(
            chunked,
            mesh=mesh,
            in_specs=jax.tree.map(spec, arrays),
            out_specs=jax.tree.map(spec, out_shape),
            check_vma=False,
        )(*arrays)

    return split


def is_key(x) -> bool:
    """Whether ``x`` is an array of typed PRNG keys (``jax.random.key``)."""
    return isinstance(x, jax.Array) and jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key)


def host_value(x) -> np.ndarray:
    """``x`` as a NumPy array on this process: typed PRNG keys as their key data; an array split
    over several processes' devices gathered from all of them (``process_allgather``: a collective,
    so under ``jax.distributed`` every process must call this for the same arrays in the same
    order); a replicated one read from a local copy."""
    if is_key(x):
        x = jax.random.key_data(x)
    if not isinstance(x, jax.Array) or x.is_fully_addressable:
        return np.asarray(x)
    if x.is_fully_replicated:
        return np.asarray(x.addressable_data(0))
    from jax.experimental import multihost_utils

    return np.asarray(multihost_utils.process_allgather(x, tiled=True))


def is_writer() -> bool:
    """Whether this process writes a run's files: the only process, or process 0 of several."""
    return jax.process_index() == 0
