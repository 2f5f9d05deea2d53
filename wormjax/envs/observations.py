"""Observations by name: an environment lists its observation names in order, and code reads
them by name instead of by literal index."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["name_index"]


def name_index(names: Sequence[str], wanted: str | Sequence[str]) -> int | slice | np.ndarray:
    """Where ``wanted`` sits in an observation vector whose entries are ``names``: an int for one
    name, a slice for names that are consecutive and in order (indexing with it is a plain slice),
    else an index array.

    Raises:
        KeyError: an unknown name; the message lists the known ones.
    """
    names = tuple(names)

    def one(name: str) -> int:
        try:
            return names.index(name)
        except ValueError:
            raise KeyError(f"no observation {name!r}; observations: {', '.join(names)}") from None

    if isinstance(wanted, str):
        return one(wanted)
    idx = [one(n) for n in wanted]
    if idx and idx == list(range(idx[0], idx[0] + len(idx))):
        return slice(idx[0], idx[-1] + 1)
    return np.asarray(idx, np.int32)
