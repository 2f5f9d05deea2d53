"""Optimisers over flat parameter vectors: the memetic random search (paper Algorithm 2) and
gradient fine-tuning with optax. They see arrays and cost vectors, never circuits or environments."""

from wormjax.optim import gradient, memetic
from wormjax.optim.gradient import GradientState
from wormjax.optim.memetic import MemeticConfig, MemeticState

__all__ = ["GradientState", "MemeticConfig", "MemeticState", "gradient", "memetic"]
