"""The LIDAR spot detector: a non-linear FIR filter (paper Sec. VII, ref. [53], Moshchuk and Chen).

Parked cars return short side ranges, a free spot long ones; single rays also see gaps between cars,
noise and the far edges of bumpers. The filter keeps the last ``window`` side ranges (m) and outputs
their minimum (a rank-order, i.e. non-linear, FIR filter): it rises only once the whole window has
seen free space, so the rover has travelled ``window * v * dt`` into the spot. ``spot_found`` thresholds
it. Pure functions over an explicit ring buffer; batch with vmap.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

__all__ = ["filter_init", "filter_update", "spot_found"]


def filter_init(window: int, initial_m: float = 0.0) -> jax.Array:
    """An empty history of ``window`` ranges (filled with ``initial_m``, so no spot at first)."""
    if window < 1:
        raise ValueError(f"window must be >= 1, got {window}")
    return jnp.full((window,), initial_m, jnp.float32)


def filter_update(history: jax.Array, range_m: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Push one side range (m); returns (new history, filtered range = min over the window, m)."""
    history = jnp.concatenate([history[1:], jnp.asarray(range_m, history.dtype)[None]])
    return history, jnp.min(history)


def spot_found(filtered_m: jax.Array, depth_m: float) -> jax.Array:
    """True once the filtered side range shows free space at least ``depth_m`` deep."""
    return filtered_m >= depth_m
