"""The cart-pole task's numbers (the issue's): ticks, failure limits, start states, force.

Kept apart from :mod:`wormjax.tasks.cartpole.env` so the config (:mod:`~wormjax.tasks.cartpole.spec`,
read by the registry) needs no MuJoCo import.
"""

from __future__ import annotations

__all__ = [
    "CTRL_DT_S",
    "ANGLE_LIMIT_RAD",
    "X_LIMIT_M",
    "START_ANGLE_RAD",
    "SUCCESS_TICKS",
    "MAX_FORCE_N",
]

CTRL_DT_S = 0.01
"""Control tick, s (10 ms)."""
ANGLE_LIMIT_RAD = 0.21
"""An episode fails once |angle| reaches this, rad (12 degrees)."""
X_LIMIT_M = 2.4
"""... or once |x| reaches this, m."""
START_ANGLE_RAD = 0.2
"""Start angles are uniform in +- this, rad."""
SUCCESS_TICKS = 1000
"""A balanced episode lasts this many ticks (10 s) without failing."""
MAX_FORCE_N = 10.0
"""Largest force on the cart, N (the classic task's)."""
