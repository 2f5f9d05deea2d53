"""The cart-pole task's config (``[task]`` with ``kind = "cartpole"``) and registry entry."""

from __future__ import annotations

from dataclasses import dataclass

from wormjax.tasks.base import TaskConfig, TaskSpec
from wormjax.tasks.cartpole.limits import ANGLE_LIMIT_RAD, START_ANGLE_RAD, SUCCESS_TICKS

__all__ = ["CartpoleConfig", "SPEC"]


@dataclass(frozen=True)
class CartpoleConfig(TaskConfig):
    """The cart-pole's ``[task]`` keys.

    ``scenes``: training start states (start angles, stratified over +-``start_angle_rad`` and
    drawn from the experiment's seed; every particle is scored on the same ones). ``ticks``: the
    training episode, 10 ms ticks. ``penalty_weight``: weight of the squared angle and position
    (as fractions of the failure limits) on each balanced tick, against 1 for each failed tick.
    ``start_angle_rad``: start angles are uniform in +- this, rad.
    """

    kind: str = "cartpole"
    init: str = "network"
    scenes: int = 8
    ticks: int = SUCCESS_TICKS
    penalty_weight: float = 0.5
    start_angle_rad: float = START_ANGLE_RAD

    def problems(self) -> list[tuple[str, str]]:
        out = super().problems()
        if self.scenes < 1:
            out.append(("scenes", f"must be >= 1, got {self.scenes}"))
        if self.ticks < 1:
            out.append(("ticks", f"must be >= 1, got {self.ticks}"))
        if self.penalty_weight < 0:
            out.append(("penalty_weight", f"must be >= 0, got {self.penalty_weight}"))
        if not 0.0 <= self.start_angle_rad < ANGLE_LIMIT_RAD:
            out.append(
                (
                    "start_angle_rad",
                    f"is {self.start_angle_rad}; it must be in [0, {ANGLE_LIMIT_RAD}) rad",
                )
            )
        return out


def build(config: CartpoleConfig, seed: int):
    """The :class:`~wormjax.tasks.cartpole.task.CartpoleTask` of ``config``, its training start
    states drawn from ``seed``."""
    from wormjax.tasks.cartpole.task import CartpoleTask

    return CartpoleTask.build(
        scenes=config.scenes,
        seed=seed,
        ticks=config.ticks,
        penalty_weight=config.penalty_weight,
        start_angle_rad=config.start_angle_rad,
    )


SPEC = TaskSpec(
    name="cartpole",
    summary="cart-pole balancing in MJX by a 14-neuron circuit of the design rules",
    config=CartpoleConfig,
    build=build,
    evaluates=True,
)
