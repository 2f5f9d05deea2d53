"""Optimisers by name: ``memetic``, ``gradient`` and ``evosax.<Strategy>`` (any strategy of the
installed evosax, e.g. ``evosax.CMA_ES``), and ``+``-joined schedules of them (``memetic+gradient``:
one stage after the other, each starting from the previous stage's best).

Each name is configured by one config dataclass (:func:`config_section` names the experiment
config's table for it): :class:`~wormjax.optim.memetic.MemeticConfig`,
:class:`~wormjax.optim.gradient.GradientConfig`,
:class:`~wormjax.optim.evosax_adapter.EvosaxConfig`.
"""

from __future__ import annotations

from typing import Any

from wormjax.optim.base import Optimizer
from wormjax.optim.evosax_adapter import INSTALL, strategies
from wormjax.optim.evosax_adapter import make as make_evosax
from wormjax.optim.gradient import make as make_gradient
from wormjax.optim.memetic import make as make_memetic

__all__ = ["BUILT_IN", "EVOSAX", "valid_names", "stage_names", "config_section", "make_optimizer"]

BUILT_IN = ("memetic", "gradient")
"""The optimisers wormjax implements itself (each configured by the table of its name)."""
EVOSAX = "evosax."
"""The prefix of evosax's strategies (configured by ``[evosax]``)."""


def valid_names() -> list[str]:
    """Every optimiser name: the built-in ones, then evosax's strategies (or a line saying how to
    install evosax, when it is missing)."""
    try:
        return [*BUILT_IN, *(EVOSAX + n for n in strategies())]
    except ImportError:
        return [*BUILT_IN, f"{EVOSAX}<Strategy> (needs {INSTALL})"]


def _check(name: str) -> None:
    if name in BUILT_IN:
        return
    if name.startswith(EVOSAX):
        strategy = name[len(EVOSAX) :]
        try:
            known = strategies()
        except ImportError:
            raise ValueError(f"optimizer {name!r} needs evosax: {INSTALL}") from None
        if strategy in known:
            return
    raise ValueError(f"unknown optimizer {name!r}; choose one of " + ", ".join(valid_names()))


def stage_names(name: str) -> tuple[str, ...]:
    """The optimisers of ``name``, a ``+``-joined list (``memetic+gradient``), in order.

    Raises:
        ValueError: an unknown name (the message lists the valid ones), or evosax missing for an
            ``evosax.`` name (the message says how to install it).
    """
    parts = tuple(part.strip() for part in name.split("+"))
    for part in parts:
        _check(part)
    return parts


def config_section(name: str) -> str:
    """The experiment config table that configures optimiser ``name`` (one stage's name)."""
    return "evosax" if name.startswith(EVOSAX) else name


def make_optimizer(name: str, config: Any, dim: int, dtype: Any) -> Optimizer:
    """The optimiser ``name`` (one stage's) for vectors of ``dim`` entries of ``dtype``, configured
    by ``config`` (the dataclass of :func:`config_section`'s table: a ``MemeticConfig``,
    ``GradientConfig`` or ``EvosaxConfig``).

    Raises:
        ValueError: unknown name (listing the valid ones).
        ImportError: an evosax strategy without evosax installed.
    """
    _check(name)
    if name == "memetic":
        return make_memetic(config)
    if name == "gradient":
        return make_gradient(config)
    return make_evosax(name[len(EVOSAX) :], config, dim, dtype)
