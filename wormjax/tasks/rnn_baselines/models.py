"""The RNN baselines of the paper's Table I: TDNN, NARX and LSTM controllers (flax.linen).

Each baseline is a *cell* run one control tick at a time, ``(carry, u) -> (carry, y)``, so that the
same module serves supervised training (``lax.scan`` over a recorded episode), open-loop replay with
noise, and the closed loop (:class:`BaselineParkPolicy`, the controller interface of
:func:`wormjax.tasks.legacy_parking.park_closed_loop`). One tick is the DO network's tick (10 ms).

Architectures (named as in Table I; the last number is the paper's output-layer width):

* ``TDNN-<D>D-<h1>-...-<o>``: a time-delay network. The input layer sees the current input and
  the ``D - 1`` previous ones (``D`` taps of every input), then ``tanh`` dense layers and a linear
  output layer.
* ``NARX-<D>D-<h1>-...-<o>``: a nonlinear auto-regressive network with exogenous input. The input
  layer sees the current input and the network's own last ``D`` outputs, then as the TDNN. It is
  trained *series-parallel* (the fed-back outputs are the recorded targets) and evaluated
  *parallel* (its own outputs fed back), as a deployed controller must run.
* ``LSTM-<h1>-...-<o>``: stacked LSTM layers; the output layer is itself an LSTM layer (its hidden
  state is the output), which is the layout the paper's parameter counts imply.

Parameter counts with the paper's layout (9 inputs, 3 outputs) equal Table I's for every TDNN and
LSTM (:func:`count_params`); the NARX count is 13 253 against the paper's 13 153 (see
``docs/table1.md``: no layout with 9 inputs and 3 fed-back outputs gives 13 153).

Inputs are potentials in mV and outputs physical commands (m/s, rad/s); a :class:`Normalizer`
fitted on the training data maps them to the unit range the layers work in.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np

__all__ = [
    "PAPER_MODELS",
    "PAPER_PARAMS",
    "PAPER_RMSD",
    "PAPER_LAYOUT",
    "BaselineSpec",
    "Normalizer",
    "Baseline",
    "count_params",
    "paper_layout_params",
    "BaselineParkPolicy",
]

PAPER_MODELS = (
    "TDNN-10D-10-3",
    "TDNN-10D-100-100-3",
    "TDNN-10D-50-50-50-3",
    "NARX-50D-50-50-50-3",
    "LSTM-10-3",
    "LSTM-100-3",
    "LSTM-100-80-3",
)
"""The seven RNNs of Table I, in its order."""

PAPER_PARAMS = dict(zip(PAPER_MODELS, (943, 19503, 9803, 13153, 968, 45248, 102928), strict=True))
"""Table I's "Params Total" column."""

PAPER_RMSD = {
    "TDNN-10D-10-3": (8.9e-3, 4.1e-3, 7.7e-3),
    "TDNN-10D-100-100-3": (7.0e-3, 4.2e-3, 9.4e-3),
    "TDNN-10D-50-50-50-3": (6.2e-3, 3.3e-3, 8.4e-3),
    "NARX-50D-50-50-50-3": (3.5e-3, 2.6e-3, 4.8e-3),
    "LSTM-10-3": (3.5e-3, 3.5e-3, 3.5e-3),
    "LSTM-100-3": (2.0e-3, 2.0e-3, 2.0e-3),
    "LSTM-100-80-3": (1.6e-3, 1.6e-3, 1.6e-3),
}
"""Table I's RMSD of v, omega and E (units not stated in the paper)."""

PAPER_LAYOUT = (9, 3)
"""(inputs, outputs) that make the paper's TDNN and LSTM parameter counts come out exactly."""

_NAME = re.compile(r"^(TDNN|NARX)-(\d+)D((?:-\d+)+)$|^(LSTM)((?:-\d+)+)$")


@dataclass(frozen=True)
class BaselineSpec:
    """An architecture from its Table I name.

    Attributes:
        kind: ``"TDNN"``, ``"NARX"`` or ``"LSTM"``.
        hidden: Hidden layer widths.
        delays: TDNN: input taps; NARX: fed-back output delays; LSTM: 0.
        paper_outputs: The output width in the name (the paper's 3).
    """

    kind: str
    hidden: tuple[int, ...]
    delays: int = 0
    paper_outputs: int = 3

    @classmethod
    def parse(cls, name: str) -> BaselineSpec:
        """``"TDNN-10D-100-100-3"`` -> TDNN, hidden (100, 100), 10 taps.

        Raises:
            ValueError: For a name that is not ``TDNN|NARX-<D>D-<widths>`` or ``LSTM-<widths>``.
        """
        m = _NAME.match(name.strip())
        if m is None:
            raise ValueError(
                f"baseline {name!r}: expected TDNN-<D>D-<h>-...-<out>, NARX-<D>D-<h>-...-<out> or "
                f"LSTM-<h>-...-<out>, e.g. one of {', '.join(PAPER_MODELS)}"
            )
        if m.group(1):
            widths = tuple(int(w) for w in m.group(3).strip("-").split("-"))
            kind, delays = m.group(1), int(m.group(2))
        else:
            widths = tuple(int(w) for w in m.group(5).strip("-").split("-"))
            kind, delays = "LSTM", 0
        if len(widths) < 2 or min(widths) < 1 or (kind != "LSTM" and delays < 1):
            raise ValueError(
                f"baseline {name!r}: needs at least one hidden layer, widths >= 1 and >= 1 delay"
            )
        return cls(kind, widths[:-1], delays, widths[-1])

    @property
    def name(self) -> str:
        widths = "-".join(str(w) for w in (*self.hidden, self.paper_outputs))
        return f"LSTM-{widths}" if self.kind == "LSTM" else f"{self.kind}-{self.delays}D-{widths}"

    def layers(self, n_outputs: int) -> str:
        """Neurons per layer as Table I writes them, with this model's output width."""
        return "-".join(str(w) for w in (*self.hidden, n_outputs))


class _Cell(nn.Module):
    """One tick of any baseline: ``(carry, u, y_feedback) -> (carry, y)`` (normalized units)."""

    spec: BaselineSpec
    n_outputs: int

    def _mlp(self, x: jax.Array) -> jax.Array:
        for width in self.spec.hidden:
            x = jnp.tanh(nn.Dense(width)(x))
        return nn.Dense(self.n_outputs)(x)

    @nn.compact
    def __call__(self, carry: Any, u: jax.Array, y_feedback: jax.Array | None = None):
        if self.spec.kind == "TDNN":  # carry: the last `delays` inputs, newest first
            taps = jnp.concatenate([u[None], carry[:-1]])
            return taps, self._mlp(taps.reshape(-1))
        if self.spec.kind == "NARX":  # carry: the last `delays` outputs, newest first
            y = self._mlp(jnp.concatenate([u, carry.reshape(-1)]))
            fed = y if y_feedback is None else y_feedback
            return jnp.concatenate([fed[None], carry[:-1]]), y
        new, x = [], u
        for width, (c, h) in zip((*self.spec.hidden, self.n_outputs), carry, strict=True):
            (c, h), x = nn.OptimizedLSTMCell(width)((c, h), x)
            new.append((c, h))
        return tuple(new), x


@dataclass(frozen=True)
class Normalizer:
    """Affine maps between physical and network units (fitted on training data).

    ``u_net = (u_mV - in_mean) / in_std`` per input; ``y_net = y / out_scale`` per output, with
    ``out_scale`` 1.25 times the largest magnitude seen so the LSTM's bounded output is not
    saturated at the extremes.
    """

    in_mean: tuple[float, ...]
    in_std: tuple[float, ...]
    out_scale: tuple[float, ...]

    @classmethod
    def fit(cls, inputs: np.ndarray, outputs: np.ndarray) -> Normalizer:
        """From ``inputs`` (..., n_in) in mV and ``outputs`` (..., n_out) in physical units."""
        u = np.asarray(inputs, np.float64).reshape(-1, inputs.shape[-1])
        y = np.asarray(outputs, np.float64).reshape(-1, outputs.shape[-1])
        std = np.where(u.std(0) > 1e-9, u.std(0), 1.0)
        scale = np.where(np.abs(y).max(0) > 1e-12, 1.25 * np.abs(y).max(0), 1.0)
        return cls(tuple(u.mean(0).tolist()), tuple(std.tolist()), tuple(scale.tolist()))


@dataclass(frozen=True)
class Baseline:
    """A baseline architecture bound to an input/output layout and its normalization.

    Attributes:
        spec: The architecture.
        n_inputs: Inputs per tick (for the legacy parking task: x, y, theta, pulse in mV).
        n_outputs: Outputs per tick (speed m/s, turn rad/s, and a termination signal if any).
        normalizer: Unit maps (default: identity).
    """

    spec: BaselineSpec
    n_inputs: int
    n_outputs: int
    normalizer: Normalizer | None = None

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def module(self) -> _Cell:
        return _Cell(self.spec, self.n_outputs)

    def init_carry(self, dtype=jnp.float32) -> Any:
        """The state at the start of an episode (zeros: no past inputs or outputs)."""
        s = self.spec
        if s.kind == "TDNN":
            return jnp.zeros((s.delays, self.n_inputs), dtype)
        if s.kind == "NARX":
            return jnp.zeros((s.delays, self.n_outputs), dtype)
        return tuple(
            (jnp.zeros(w, dtype), jnp.zeros(w, dtype)) for w in (*s.hidden, self.n_outputs)
        )

    def init_params(self, key: jax.Array) -> Any:
        """Fresh flax parameters (LeCun-normal kernels, zero biases)."""
        return self.module.init(key, self.init_carry(), jnp.zeros(self.n_inputs))

    def _in(self, u_mv: jax.Array) -> jax.Array:
        n = self.normalizer
        return u_mv if n is None else (u_mv - jnp.asarray(n.in_mean)) / jnp.asarray(n.in_std)

    def _scale(self) -> jax.Array:
        n = self.normalizer
        return jnp.ones(self.n_outputs) if n is None else jnp.asarray(n.out_scale)

    def step(self, params: Any, carry: Any, u_mv: jax.Array, y_feedback: jax.Array | None = None):
        """One tick: ``u_mv`` (n_inputs,) mV -> ``(carry, y)``, y (n_outputs,) physical units.

        ``y_feedback`` (physical units, NARX only) replaces the fed-back output (teacher forcing).
        """
        dtype = u_mv.dtype
        fb = None if y_feedback is None else (y_feedback / self._scale()).astype(dtype)
        carry, y = self.module.apply(params, carry, self._in(u_mv).astype(dtype), fb)
        return carry, (y * self._scale()).astype(dtype)

    def run(self, params: Any, inputs_mv: jax.Array, teacher: jax.Array | None = None) -> jax.Array:
        """Outputs for an input sequence from the episode start.

        Args:
            inputs_mv: (time, n_inputs), mV.
            teacher: (time, n_outputs) recorded outputs to feed back (NARX series-parallel
                training); None: free-running.

        Returns:
            (time, n_outputs), physical units.
        """
        carry0 = self.init_carry(inputs_mv.dtype)
        if teacher is None:
            return jax.lax.scan(lambda c, u: self.step(params, c, u), carry0, inputs_mv)[1]
        tick = lambda c, xs: self.step(params, c, *xs)
        return jax.lax.scan(tick, carry0, (inputs_mv, teacher))[1]


def count_params(params: Any) -> int:
    """Number of scalars in a parameter pytree."""
    return int(sum(np.size(x) for x in jax.tree.leaves(params)))


def paper_layout_params(name: str, layout: tuple[int, int] = PAPER_LAYOUT) -> int:
    """Parameter count of ``name`` with ``layout`` = (inputs, outputs), by default the paper's
    (:data:`PAPER_LAYOUT`); nothing is allocated."""
    baseline = Baseline(BaselineSpec.parse(name), *layout)
    shapes = jax.eval_shape(baseline.init_params, jax.random.key(0))
    return int(sum(np.prod(s.shape) for s in jax.tree.leaves(shapes)))


@dataclass(frozen=True)
class BaselineParkPolicy:
    """A trained baseline as the legacy parking loop's controller (one episode; vmap for more).

    Its inputs are the forced potentials (x, y, theta, pulse) in mV, as the DO network's; its first
    two outputs are the (speed m/s, turn rad/s) command.
    """

    baseline: Baseline
    params: Any

    def init(self, batch: tuple[int, ...], dtype) -> Any:
        if batch:
            raise ValueError("BaselineParkPolicy runs one episode; vmap the loop for a batch")
        return self.baseline.init_carry(dtype)

    def step(self, carry: Any, forced_mv: jax.Array):
        carry, y = self.baseline.step(self.params, carry, forced_mv)
        return carry, y[:2], {}
