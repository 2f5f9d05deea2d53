"""The ``[task]`` config of ``kind = "mjx_arm"`` (its registry entry: :mod:`wormjax.tasks.arm.spec`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from wormjax.tasks.base import StagedTaskConfig

__all__ = ["ArmTaskConfig"]


@dataclass(frozen=True)
class ArmTaskConfig(StagedTaskConfig):
    """``stage``: ``motor``, ``triggers``, ``kinematic``, ``hold`` or ``mjx`` (the hierarchical
    training of :mod:`wormjax.tasks.arm.task`); ``scenes``: training scenes drawn from the seed;
    ``action_mode``: what the motor neurons command, ``"joint"`` (the 7 joints' and the finger's
    velocities, the paper's interface; the only mode); ``workspace_m``: the side of the squares A
    and B are drawn from, m (0.1 to 0.3). A stage starts from ``init_params`` (``init = "params"``:
    the previous stage's folder) and keeps the entries it does not train. ``weight_noise_std`` and
    ``noise_draws`` (the memetic stages, ``kinematic`` and ``mjx``): a vector's cost is the mean
    over ``noise_draws`` copies of its synaptic weights, the first as they are, the others with
    Gaussian noise of that standard deviation (fixed draws from the seed, the same for every
    particle and round), so the search prefers weights that keep working when perturbed.
    ``grasp_holds``: the design with ``grasp`` inhibiting every joint motor neuron (the arm holds
    still while the fingers close, :func:`wormjax.tasks.arm.controller.arm_circuit`); its
    ``init_params`` may be a vector of the design without (carried over). ``place_weight``: the
    weight of the squared final place error (m^2) in the memetic stages' cost
    (:data:`wormjax.tasks.arm.task.PLACE_WEIGHT`)."""

    kind: str = "mjx_arm"
    stage: str = "motor"
    scenes: int = 32
    action_mode: str = "joint"
    workspace_m: float = 0.1
    weight_noise_std: float = 0.0
    noise_draws: int = 1
    grasp_holds: bool = False
    place_weight: float = 1000.0

    STAGES: ClassVar[tuple[str, ...]] = ("motor", "triggers", "kinematic", "hold", "mjx")
    ACTION_MODES: ClassVar[tuple[str, ...]] = ("joint",)
    NOISY_STAGES: ClassVar[tuple[str, ...]] = ("kinematic", "mjx")
    """The stages ``weight_noise_std`` applies to (the memetic ones)."""

    def problems(self) -> list[tuple[str, str]]:
        out = super().problems()
        if self.action_mode not in self.ACTION_MODES:
            out.append(
                (
                    "action_mode",
                    f"is {self.action_mode!r}; the arm's motor neurons command the joints: "
                    f"{', '.join(self.ACTION_MODES)}",
                )
            )
        if self.weight_noise_std < 0.0:
            out.append(("weight_noise_std", f"must be >= 0, got {self.weight_noise_std}"))
        if self.noise_draws < 1:
            out.append(("noise_draws", f"must be >= 1, got {self.noise_draws}"))
        if self.weight_noise_std > 0.0 and self.stage not in self.NOISY_STAGES:
            out.append(
                ("weight_noise_std", f"applies to the kinematic and mjx stages, not {self.stage!r}")
            )
        if not self.place_weight > 0.0:
            out.append(("place_weight", f"must be > 0, got {self.place_weight}"))
        if not 0.0 < self.workspace_m <= 0.3:
            out.append(("workspace_m", f"must be in (0, 0.3] m, got {self.workspace_m}"))
        return out
