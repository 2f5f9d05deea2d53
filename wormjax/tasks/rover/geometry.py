"""Planar geometry of the street: oriented rectangles, their separation, and rays against them.

Everything is 2-D in the street's frame (x along the street, y to the left, m; headings rad,
counter-clockwise from +x). A rectangle is ``(cx, cy, heading, half_length, half_width)``; the
street's obstacles (parked cars, the curb, an avoidance obstacle) are axis-aligned ones, the
rover's footprint is oriented. All functions are pure JAX of fixed shapes (vmap for batches).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

__all__ = ["corners", "separation", "ray_box", "ray_boxes"]


def corners(rect: jax.Array) -> jax.Array:
    """The 4 corners (4, 2) of ``rect`` = (cx, cy, heading rad, half_length, half_width), m:
    front-left, front-right, rear-right, rear-left."""
    cx, cy, th, hl, hw = rect[0], rect[1], rect[2], rect[3], rect[4]
    local = jnp.stack(
        [jnp.stack([hl, hw]), jnp.stack([hl, -hw]), jnp.stack([-hl, -hw]), jnp.stack([-hl, hw])]
    )
    c, s = jnp.cos(th), jnp.sin(th)
    rot = jnp.stack([jnp.stack([c, -s]), jnp.stack([s, c])])
    return local @ rot.T + jnp.stack([cx, cy])


def separation(a: jax.Array, b: jax.Array) -> jax.Array:
    """Signed separation of two rectangles, m (separating-axis test over the 4 edge normals):
    > 0 apart, <= 0 overlapping. Where apart, it is the widest gap along an edge normal, a lower
    bound on the true distance and equal to it whenever an edge faces the other rectangle
    (corner-to-corner it can be smaller); it is therefore a conservative clearance."""
    pa, pb = corners(a), corners(b)
    axes = jnp.stack(
        [
            jnp.stack([jnp.cos(a[2]), jnp.sin(a[2])]),
            jnp.stack([-jnp.sin(a[2]), jnp.cos(a[2])]),
            jnp.stack([jnp.cos(b[2]), jnp.sin(b[2])]),
            jnp.stack([-jnp.sin(b[2]), jnp.cos(b[2])]),
        ]
    )
    qa, qb = pa @ axes.T, pb @ axes.T  # (4 corners, 4 axes)
    gap = jnp.maximum(qb.min(0) - qa.max(0), qa.min(0) - qb.max(0))
    return gap.max()


def ray_box(origin: jax.Array, direction: jax.Array, box: jax.Array, max_range: float) -> jax.Array:
    """Distance along the unit ``direction`` from ``origin`` (2,) to the axis-aligned ``box``
    (cx, cy, heading ignored, half_length, half_width), m; ``max_range`` where the ray misses it
    or hits beyond (slab method; an origin inside the box reads 0)."""
    lo = box[:2] - box[3:5]
    hi = box[:2] + box[3:5]
    safe = jnp.where(jnp.abs(direction) < 1e-9, 1e-9, direction)
    t1, t2 = (lo - origin) / safe, (hi - origin) / safe
    near = jnp.minimum(t1, t2).max()
    far = jnp.maximum(t1, t2).min()
    hit = (far >= jnp.maximum(near, 0.0)) & (near <= max_range)
    return jnp.where(hit, jnp.clip(near, 0.0, max_range), max_range)


def ray_boxes(
    origin: jax.Array, direction: jax.Array, boxes: jax.Array, max_range: float
) -> jax.Array:
    """The nearest of :func:`ray_box` over ``boxes`` (n, 5), m."""
    return jax.vmap(lambda b: ray_box(origin, direction, b, max_range))(boxes).min()
