"""What the robot tasks' scene distributions share: checked uniform ranges and the key streams of
the training and test scenes.

A task's scene ranges are a frozen dataclass deriving :class:`Ranges`: every ``tuple`` field is a
uniform range ``(low, high)``, every number a non-negative level (a noise sigma, a bias bound).
:func:`scene_key` gives the key of a seed's ``"train"`` or ``"test"`` scenes: two streams of one
seed that never share a scene, so a test seed can be any integer, also one used in training.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax
import numpy as np

__all__ = ["Ranges", "SPLITS", "scene_key"]

_STREAMS = {"train": 0, "test": 1}
SPLITS = tuple(_STREAMS)
"""The scene streams of a seed."""


@dataclass(frozen=True)
class Ranges:
    """Base of a task's scene ranges (module docstring). ``__post_init__`` checks every field:
    ValueError naming the class and field for a range that is not (low, high) with low <= high,
    finite, or a level that is negative or not finite. ``POSITIVE`` names ranges that must be > 0
    (factors on physical parameters)."""

    POSITIVE = ()

    def __post_init__(self) -> None:
        name = type(self).__name__
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, tuple):
                if len(v) != 2 or not all(np.isfinite(v)) or v[0] > v[1]:
                    raise ValueError(
                        f"{name}.{f.name} must be (low, high), low <= high, finite; got {v!r}"
                    )
            elif not np.isfinite(v) or v < 0:
                raise ValueError(f"{name}.{f.name} must be finite and >= 0, got {v!r}")
        for field in self.POSITIVE:
            if getattr(self, field)[0] <= 0:
                raise ValueError(f"{name}.{field} must be > 0, got {getattr(self, field)!r}")

    def as_dict(self) -> dict:
        """The ranges as JSON-ready lists (``evaluate --json``'s ``scene_ranges``)."""
        return {
            k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(self).items()
        }

    def covers(self, other: Ranges) -> bool:
        """Whether every range of ``self`` contains ``other``'s (and the levels are no lower)."""
        for f in dataclasses.fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if isinstance(a, tuple):
                if a[0] > b[0] or a[1] < b[1]:
                    return False
            elif a < b:
                return False
        return True


def scene_key(seed: int, split: str) -> jax.Array:
    """The key of the ``split`` ("train" or "test") scenes of ``seed``: the two splits of one seed
    never share scenes."""
    if split not in _STREAMS:
        raise ValueError(f"split must be one of {sorted(_STREAMS)}, got {split!r}")
    return jax.random.fold_in(jax.random.key(int(seed)), _STREAMS[split])
