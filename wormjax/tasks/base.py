"""What every task provides: the :class:`Task` protocol the optimisers and the runner call, the
:class:`TaskSpec` a task registers (:mod:`wormjax.registry`), and the common ``[task]`` config keys.

A task is a controller's trainable parameters as one flat vector and cost functions of that vector
(the optimisers see flat vectors and cost vectors only, never circuits or simulators). Tasks whose
controllers can be tried on scenes also implement :class:`Evaluates` (``wormjax evaluate`` and
``wormjax render`` call it). A task trained in stages (the arm) trains part of a whole vector in each
stage: :meth:`Task.full_vector` and :meth:`Task.stage_vector` convert; :class:`WholeVector` is the
identity for the rest.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Protocol, runtime_checkable

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.circuit.circuit import Circuit

__all__ = [
    "Task",
    "Evaluates",
    "EvalOptions",
    "TaskConfig",
    "StagedTaskConfig",
    "TaskSpec",
    "WholeVector",
    "finite_cost",
    "load_params_vector",
]


def finite_cost(cost: jax.Array) -> jax.Array:
    """A cost as the optimisers use it: NaN (a diverged rollout) becomes +inf, never chosen."""
    return jnp.where(jnp.isnan(cost), jnp.inf, cost)


def load_params_vector(spec: str | Path) -> np.ndarray:
    """A trained vector: a ``.npy`` file, or a run / results folder holding ``best.npy``.

    Raises:
        FileNotFoundError: naming ``spec``, if there is no such vector.
        ValueError: naming the file, if it is not a numeric ``.npy`` array.
    """
    path = Path(spec)
    if path.is_dir():
        path = path / "best.npy"
    if not path.is_file():
        raise FileNotFoundError(
            f"no parameter vector at {spec} (expected a .npy or a folder with best.npy)"
        )
    try:
        x = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise ValueError(f"{path}: not a .npy parameter vector ({exc})") from None
    if not isinstance(x, np.ndarray) or not np.issubdtype(x.dtype, np.number):
        raise ValueError(f"{path}: not a numeric .npy array")
    return x


@runtime_checkable
class Task(Protocol):
    """A controller's trainable parameters as one vector ``x`` of shape (dim,), and its costs.

    The optimisers call :meth:`population_cost` (and :meth:`cost` for gradients); the runner calls
    the rest to start a search, to save its result and to draw it.
    """

    @property
    def dim(self) -> int:
        """Length of the vector this task (stage) trains."""
        ...

    @property
    def dtype(self) -> Any:
        """The vector's dtype."""
        ...

    def initial_vector(self) -> jax.Array:
        """The design's own values, shape (dim,)."""
        ...

    def population_cost(self, population: jax.Array) -> jax.Array:
        """Costs of a population, (pop, dim) -> (pop,); NaN made +inf (:func:`finite_cost`)."""
        ...

    def cost(self, x: jax.Array) -> jax.Array:
        """Cost of one vector, a scalar (differentiable where the task says so)."""
        ...

    def full_vector(self, x: Any) -> np.ndarray:
        """The whole trainable vector (what ``best.npy`` holds) with this stage's entries ``x``."""
        ...

    def stage_vector(self, full: Any) -> jax.Array:
        """This stage's entries of a whole trainable vector."""
        ...

    def to_circuit(self, x: Any) -> Circuit:
        """The controller circuit with trainable values ``x`` (saved as ``best.json``/``.bnn``)."""
        ...

    def write_figures(self, x: Any, run_dir: Path, title: str) -> None:
        """The run's figures of vector ``x`` into ``run_dir``."""
        ...


@dataclass(frozen=True)
class EvalOptions:
    """What ``wormjax evaluate`` / ``render`` asked for beyond scenes and seed; ``None``: the task's
    default. A task rejects (``ValueError``, listing the valid values) what it does not have.
    ``every``: ticks per animation frame (``render``); ``per_scene``: a file for one JSON line a
    scene (``evaluate``; the command reports an error if the task wrote none)."""

    scene: str | None = None
    simulator: str | None = None
    every: int = 10
    per_scene: str | None = None

    def pick(self, name: str, valid: tuple[str, ...]) -> str:
        """The option ``name`` (``scene`` or ``simulator``), defaulting to ``valid[0]``.

        Raises:
            ValueError: the value is not one of ``valid``.
        """
        value = getattr(self, name)
        if value is None:
            return valid[0]
        if value not in valid:
            raise ValueError(f"--{name} {value!r}: this task has {', '.join(valid)}")
        return value


@runtime_checkable
class Evaluates(Protocol):
    """A task whose controller can be tried on scenes drawn from a seed."""

    def evaluate(self, x: Any, scenes: int, seed: int, options: EvalOptions) -> dict[str, Any]:
        """Success figures of vector ``x`` on ``scenes`` scenes drawn from ``seed`` (JSON-ready)."""
        ...

    def render(self, x: Any, seed: int, out_dir: Path, options: EvalOptions) -> list[Path]:
        """Figures and an animation of one episode of ``x`` in the scene of ``seed``."""
        ...


@dataclass(frozen=True)
class TaskConfig:
    """The ``[task]`` keys every task has; a task's own config subclasses it with its keys.

    ``kind``: the registered task (:mod:`wormjax.registry`).
    ``init``: how the search starts: ``random`` (every particle uniform in [init_low, init_high]),
    ``random_start`` (one uniform draw, copied with +-init_noise, as the authors' optimiser),
    ``network`` (the design's own weights, copied with +-init_noise), ``params`` (the vector in
    ``init_params``: a run folder or its ``best.npy``, copied with +-init_noise)."""

    kind: str = "legacy_parking"
    init: str = "random"
    init_low: float = 0.0
    init_high: float = 2.0
    init_params: str = ""

    INITS: ClassVar[tuple[str, ...]] = ("random", "random_start", "network", "params")

    def problems(self) -> list[tuple[str, str]]:
        """``(key, message)`` of every invalid value (empty: valid)."""
        out = []
        if self.init not in self.INITS:
            out.append(("init", f"is {self.init!r}; choose one of {', '.join(self.INITS)}"))
        if self.init == "params" and not self.init_params:
            out.append(("init_params", "is empty but 'task.init' is 'params'"))
        return out


@dataclass(frozen=True)
class StagedTaskConfig(TaskConfig):
    """A task trained in stages on randomised scenes: ``stage`` (one of the task's
    :attr:`STAGES`), ``scenes`` training scenes drawn from the experiment's seed."""

    stage: str = ""
    scenes: int = 4

    STAGES: ClassVar[tuple[str, ...]] = ()

    def problems(self) -> list[tuple[str, str]]:
        out = super().problems()
        if self.stage not in self.STAGES:
            out.append(("stage", f"is {self.stage!r}; choose one of {', '.join(self.STAGES)}"))
        if self.scenes < 1:
            out.append(("scenes", f"must be >= 1, got {self.scenes}"))
        return out


@dataclass(frozen=True)
class TaskSpec:
    """A registered task (:mod:`wormjax.registry`).

    Attributes:
        name: The ``task.kind`` that selects it.
        summary: One line: what the task is.
        config: Its ``[task]`` config dataclass (a :class:`TaskConfig`).
        build: ``(task config, experiment seed) -> Task``.
        differentiable: Whether :meth:`Task.cost` can be differentiated (the gradient optimiser).
        evaluates: Whether the task's controllers can be tried on scenes (:class:`Evaluates`:
            ``wormjax evaluate`` and ``render``).
        run: For a task that trains something other than one parameter vector (the RNN
            baselines): ``(experiment config, run folder, resume) -> summary dict``; the runner
            calls it instead of an optimiser.
        report: ``summary -> lines`` the CLI prints after such a run.
        tables: Top-level TOML tables of older configs whose keys now belong in ``[task]`` (they
            are read into it).
    """

    name: str
    summary: str
    config: type[TaskConfig]
    build: Callable[[Any, int], Task] | None = None
    differentiable: bool = False
    evaluates: bool = False
    run: Callable[[Any, Path, bool], dict[str, Any]] | None = None
    report: Callable[[dict[str, Any]], list[str]] | None = None
    tables: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if (self.build is None) == (self.run is None):
            raise ValueError(f"task {self.name!r}: give exactly one of build and run")
        if not issubclass(self.config, TaskConfig):
            raise TypeError(f"task {self.name!r}: config must subclass TaskConfig")

    def default_config(self) -> TaskConfig:
        return self.config(kind=self.name)

    @property
    def keys(self) -> list[str]:
        """The ``[task]`` keys of this task."""
        return [f.name for f in dataclasses.fields(self.config)]


class WholeVector:
    """For tasks whose vector is the whole trainable vector (no stages): :meth:`Task.full_vector`
    and :meth:`Task.stage_vector` are the identity. Needs a ``params`` attribute (a
    :class:`~wormjax.circuit.compiled.CircuitParams` template: its dtype is the vector's)."""

    @property
    def dtype(self) -> Any:
        return self.params.w.dtype

    def full_vector(self, x: Any) -> np.ndarray:
        """The whole trainable vector (what ``best.npy`` holds)."""
        return np.asarray(x)

    def stage_vector(self, full: Any) -> jax.Array:
        """The task's vector from a whole trainable vector (``task.init_params``)."""
        return jnp.asarray(np.asarray(full), self.params.w.dtype)
