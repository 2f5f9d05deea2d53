"""The task registry: every task by name, on the model of MuJoCo Playground's registry.

``TASKS[name]`` is a task's :class:`~wormjax.tasks.base.TaskSpec`; :func:`load` builds the task
of a ``[task]`` config. The runner and the ``run``, ``evaluate`` and ``render`` commands go through
here and never compare task names. Adding a task: a package under :mod:`wormjax.tasks` with a
``spec.py`` holding its ``SPEC``, and one line below (``docs/adding_a_task.md``).

This module imports the tasks; no task imports it.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from wormjax.tasks.arm import spec as _arm
from wormjax.tasks.base import Task, TaskConfig, TaskSpec
from wormjax.tasks.cartpole import spec as _cartpole
from wormjax.tasks.legacy_parking import spec as _legacy_parking
from wormjax.tasks.rnn_baselines import spec as _rnn_baselines
from wormjax.tasks.rover import spec as _rover

__all__ = ["TASKS", "names", "get", "load"]

TASKS: Mapping[str, TaskSpec] = MappingProxyType(
    {
        s.name: s
        for s in (
            _legacy_parking.SPEC,
            _rover.SPEC,
            _arm.SPEC,
            _arm.CALIBRATION_SPEC,
            _rnn_baselines.SPEC,
            _cartpole.SPEC,
        )
    }
)
"""Every registered task by its ``task.kind``."""


def names() -> list[str]:
    """The registered task names."""
    return list(TASKS)


def get(name: str) -> TaskSpec:
    """The spec of task ``name``.

    Raises:
        KeyError: an unknown name; the message lists the registered ones.
    """
    try:
        return TASKS[name]
    except KeyError:
        raise KeyError(f"unknown task {name!r}; registered tasks: {', '.join(TASKS)}") from None


def load(config: TaskConfig | str, seed: int = 0) -> Task:
    """The task of a ``[task]`` config (or of a task name, with its default config), built for
    ``seed``.

    Raises:
        KeyError: an unknown task name.
        TypeError: a task that trains no parameter vector (it has its own ``run``).
    """
    spec = get(config if isinstance(config, str) else config.kind)
    task_config: Any = spec.default_config() if isinstance(config, str) else config
    if spec.build is None:
        raise TypeError(f"task {spec.name!r} trains no parameter vector: run it with wormjax run")
    return spec.build(task_config, seed)
