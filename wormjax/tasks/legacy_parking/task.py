"""The legacy parking task: a network's trainable weights as one vector, and the Eq. 2 cost of that
vector in the authors' kinematic rover (:mod:`wormjax.tasks.legacy_parking.loop`)."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.circuit.circuit import Circuit
from wormjax.circuit.compiled import (
    CircuitParams,
    CircuitStructure,
    compile_circuit,
    params_to_circuit,
    ravel_trainable,
    trainable_mask,
    unravel_trainable,
)
from wormjax.tasks.base import WholeVector, finite_cost
from wormjax.tasks.legacy_parking.binding import bind_park
from wormjax.tasks.legacy_parking.loop import park_rollout
from wormjax.tasks.legacy_parking.schedule import ParkSchedule, park_schedule
from wormjax.tasks.legacy_parking.trace import ReferenceTrace, read_trace

__all__ = ["LegacyParkingTask", "load_legacy_task"]


@dataclass(frozen=True, eq=False)
class LegacyParkingTask(WholeVector):
    """The authors' parking task in their kinematic rover (Eq. 2 cost against a reference trace).

    Attributes:
        circuit: The network with the park binding.
        structure, params: Its compiled form (params: the non-trainable values and a template).
        mask: Trainable mask (the synaptic weights).
        schedule: The closed loop's timing.
        trace: The reference trajectory.
    """

    circuit: Circuit
    structure: CircuitStructure
    params: CircuitParams
    mask: CircuitParams
    schedule: ParkSchedule
    trace: ReferenceTrace

    @classmethod
    def build(cls, circuit: Circuit, trace: ReferenceTrace) -> LegacyParkingTask:
        circuit = bind_park(circuit)
        structure, params = compile_circuit(circuit)
        return cls(circuit, structure, params, trainable_mask(circuit), park_schedule(trace), trace)

    @property
    def dim(self) -> int:
        return int(ravel_trainable(self.params, self.mask).shape[0])

    def initial_vector(self) -> jax.Array:
        """The network file's own trainable values, shape (dim,)."""
        return ravel_trainable(self.params, self.mask)

    def population_cost(self, population: jax.Array) -> jax.Array:
        """Costs of a population, shape (pop, dim) -> (pop,): one closed loop with the particles on
        the trailing axis (the fast layout)."""
        q = unravel_trainable(population.T, self.params, self.mask)
        return finite_cost(park_rollout(self.structure, q, self.schedule)[0])

    def cost(self, x: jax.Array, truncate_every: int = 0) -> jax.Array:
        """Cost of one parameter vector (differentiable; ``truncate_every`` as in park_rollout)."""
        q = unravel_trainable(x, self.params, self.mask)
        return park_rollout(self.structure, q, self.schedule, truncate_every=truncate_every)[0]

    def to_circuit(self, x: Any) -> Circuit:
        """The circuit with trainable values ``x`` (shape (dim,))."""
        q = unravel_trainable(
            jnp.asarray(np.asarray(x), self.params.w.dtype), self.params, self.mask
        )
        return params_to_circuit(self.circuit, q)

    @functools.cached_property
    def _record(self):
        return jax.jit(
            lambda x: park_rollout(
                self.structure,
                unravel_trainable(x, self.params, self.mask),
                self.schedule,
                record=True,
            )
        )

    def trajectory(self, x: Any) -> tuple[float, dict[str, np.ndarray]]:
        """(cost, recorded trajectory) of one parameter vector."""
        cost, traj = self._record(jnp.asarray(np.asarray(x), self.params.w.dtype))
        return float(cost), {k: np.asarray(v) for k, v in traj.items()}

    def write_figures(self, x: Any, run_dir, title: str) -> None:
        """The trajectory of ``x`` against the reference trace (``trajectory.png``)."""
        from wormjax.tasks.legacy_parking.viz import plot_trajectory

        _, traj = self.trajectory(x)
        plot_trajectory(traj, self.trace, run_dir / "trajectory.png", title=title)


def load_legacy_task(network: str, trace: str = "") -> LegacyParkingTask:
    """The task of a shipped network name or network file, against ``trace`` (default: the
    authors' ``robot_trace.dat``)."""
    from wormjax.data import resolve_network, robot_trace_path
    from wormjax.io import load_circuit

    circuit = load_circuit(resolve_network(network))
    return LegacyParkingTask.build(circuit, read_trace(trace or robot_trace_path()))
