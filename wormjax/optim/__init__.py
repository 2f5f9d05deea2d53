"""Optimisers over flat parameter vectors behind one interface (:class:`~wormjax.optim.base.
Optimizer`: ``init`` / ``step`` / ``best``): the memetic random search (paper Algorithm 2), gradient
fine-tuning with optax, and evosax's strategies; :mod:`wormjax.optim.registry` builds them by name.
They see arrays and cost vectors, never circuits or environments."""

from wormjax.optim import base, gradient, memetic, registry
from wormjax.optim.base import Optimizer
from wormjax.optim.gradient import GradientConfig, GradientParams, GradientState
from wormjax.optim.memetic import MemeticConfig, MemeticParams, MemeticState, MemeticStructure
from wormjax.optim.registry import make_optimizer, stage_names

__all__ = [
    "GradientConfig",
    "GradientParams",
    "GradientState",
    "MemeticConfig",
    "MemeticParams",
    "MemeticState",
    "MemeticStructure",
    "Optimizer",
    "base",
    "gradient",
    "make_optimizer",
    "memetic",
    "registry",
    "stage_names",
]
