"""The legacy parking task: a network's trainable weights as one vector, and the Eq. 2 cost of that
vector in the authors' kinematic rover (:mod:`wormjax.tasks.legacy_parking.loop`).

The population cost (what the memetic search and evosax evaluate) runs the closed loop either as
the scanned XLA loop (:func:`park_rollout`, the reference, and the only path off a GPU) or as one
fused Pallas kernel (:func:`~wormjax.tasks.legacy_parking.fused.park_fused_costs`), as
``task.rollout`` says (``"auto"``: the kernel on one GPU where the network fits); the run records
the choice as ``"rollout"`` in ``environment.json``. The one-vector cost (gradients) and the
trajectories always go through XLA."""

from __future__ import annotations

import dataclasses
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
from wormjax.tasks.legacy_parking.fused import park_fused_costs, resolve_rollout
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
        rollout: How :meth:`population_cost` runs the loop: ``"xla"`` or ``"pallas_fused"``.
        rollout_reason: Why (one line, e.g. ``"auto: the device is cpu, ..."``).
    """

    circuit: Circuit
    structure: CircuitStructure
    params: CircuitParams
    mask: CircuitParams
    schedule: ParkSchedule
    trace: ReferenceTrace
    rollout: str = "xla"
    rollout_reason: str = "the default"

    @classmethod
    def build(
        cls, circuit: Circuit, trace: ReferenceTrace, rollout: str = "xla", ticks: int = 0
    ) -> LegacyParkingTask:
        """The task of ``circuit`` against ``trace``; ``rollout`` one of
        :data:`~wormjax.tasks.legacy_parking.fused.ROLLOUTS` (``"auto"`` resolved here, for the
        default device); ``ticks`` closed-loop ticks an evaluation (0: until the last point).

        Raises:
            ValueError: an unknown ``rollout`` (naming ``task.rollout``), or ``"pallas_fused"``
                for a network or mask the kernel cannot run.
        """
        circuit = bind_park(circuit)
        structure, params = compile_circuit(circuit)
        mask = trainable_mask(circuit)
        chosen, why = resolve_rollout(rollout, structure)
        beyond = [k for k, m in vars(mask).items() if k not in ("w", "gap_w") and np.any(m)]
        if beyond and chosen == "pallas_fused":
            if rollout == "pallas_fused":
                raise ValueError(
                    f"'task.rollout' is 'pallas_fused', but {', '.join(beyond)} are trained and the "
                    "kernel takes only w and gap_w per particle"
                )
            chosen, why = "xla", f"auto: {', '.join(beyond)} are trained (the kernel: w, gap_w)"
        schedule = park_schedule(trace, ticks or None)
        return cls(circuit, structure, params, mask, schedule, trace, chosen, why)

    def with_rollout(self, rollout: str, reason: str) -> LegacyParkingTask:
        """This task with its population cost run as ``rollout`` (``"xla"`` or
        ``"pallas_fused"``), for ``reason``."""
        return dataclasses.replace(self, rollout=rollout, rollout_reason=reason)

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
        if self.rollout == "pallas_fused":
            cost = park_fused_costs(self.structure, q, self.schedule).astype(population.dtype)
        else:
            cost = park_rollout(self.structure, q, self.schedule)[0]
        return finite_cost(cost)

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


def load_legacy_task(
    network: str, trace: str = "", rollout: str = "xla", ticks: int = 0
) -> LegacyParkingTask:
    """The task of a shipped network name or network file, against ``trace`` (default: the
    authors' ``robot_trace.dat``); ``rollout`` and ``ticks`` as :meth:`LegacyParkingTask.build`."""
    from wormjax.data import resolve_network, robot_trace_path
    from wormjax.io import load_circuit

    circuit = load_circuit(resolve_network(network))
    return LegacyParkingTask.build(
        circuit, read_trace(trace or robot_trace_path()), rollout=rollout, ticks=ticks
    )
