"""Correlation analysis of the design operators (paper Sec. IV, Fig. 2A-J).

Each operator is wired between two neurons X and Y. Each of them is driven by two independent random
pulse generators (Fig. 2B): one through an excitatory synapse (switches it on), one through an
inhibitory synapse (switches it off). A generator is a two-state Markov chain, -20 mV while on and
-70 mV while off, turning on with probability ``p_on`` and off with ``p_off`` per 10 ms tick, so pulses
last ``0.01 / p_off`` s on average. The paper does not say how its generators reached the neurons;
driving both up and down is what lets the conservation operator's memory show: a latched pair stays
on (or off) between pulses.

The normalised cross-correlation ``c(lag) = E[x~(t) y~(t + lag)]`` (x~, y~ standardised per trial, lag
in seconds, positive lag = Y later than X) is averaged over trials. Expected signatures (paper):
excitation / coupling positive and inhibition / selection negative, all at lag ~0 (no delay, no memory);
sequencing positive at positive lags and negative at negative lags (X hands over to Y, Y cuts X off);
strong conservation correlated over a wide range of lags (memory), which vanishes at weak weights.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.circuit.circuit import Circuit, Role
from wormjax.circuit.compiled import compile_circuit
from wormjax.design.operators import OPERATORS
from wormjax.dynamics.ltc import Solver, reset_potentials, simulate

__all__ = [
    "ANALYSED_OPERATORS",
    "OperatorAnalysis",
    "operator_circuit",
    "random_pulses",
    "cross_correlation",
    "analyze_operator",
    "analyze_operators",
]

ANALYSED_OPERATORS: dict[str, dict[str, float]] = {
    "excitation": {"w": 1.0},
    "inhibition": {"w": 1.0},
    "coupling": {"w": 1.0},
    "sequencing": {"w": 2.0, "w_back": 4.0},
    "selection": {"w": 1.0},
    "conservation": {"w": 2.0},
    "conservation_weak": {"w": 0.3},
}
"""The operator settings of the Fig. 2 analysis (synaptic weights). Sequencing needs a back-inhibition
strong enough to cut X off while Y is active for the hand-over to show; conservation is analysed
strong (bistable pair, Fig. 2I) and weak (Fig. 2J)."""


@dataclass(frozen=True)
class OperatorAnalysis:
    """Result of :func:`analyze_operator` (NumPy arrays).

    Attributes:
        name: Operator (``conservation_weak`` for the weak conservation).
        lags_s: Lags, s, shape (lags,).
        xcorr: Trial-averaged normalised cross-correlation, shape (lags,).
        t_s: Time of the example traces, s, shape (time,).
        x_mv, y_mv: Potentials of X and Y in the first trial, mV, shape (time,).
        drive_mv: The first trial's four generators (X on, X off, Y on, Y off), mV, (time, 4).
    """

    name: str
    lags_s: np.ndarray
    xcorr: np.ndarray
    t_s: np.ndarray
    x_mv: np.ndarray
    y_mv: np.ndarray
    drive_mv: np.ndarray

    def peak(self, sign: float, lag_range_s: tuple[float, float]) -> tuple[float, float]:
        """(lag, value) of the largest ``sign * xcorr`` within ``lag_range_s`` (inclusive)."""
        sel = (self.lags_s >= lag_range_s[0]) & (self.lags_s <= lag_range_s[1])
        i = int(np.argmax(sign * self.xcorr[sel]))
        return float(self.lags_s[sel][i]), float(self.xcorr[sel][i])

    def at(self, lag_s: float) -> float:
        """Cross-correlation at the lag nearest ``lag_s``."""
        return float(self.xcorr[int(np.argmin(np.abs(self.lags_s - lag_s)))])


def operator_circuit(name: str, drive_w: float = 1.0) -> Circuit:
    """X and Y wired by operator ``name`` (a key of :data:`ANALYSED_OPERATORS`), each with an ``on``
    (excitatory) and an ``off`` (inhibitory) pulse input."""
    if name not in ANALYSED_OPERATORS:
        raise ValueError(f"Unknown operator {name!r}; analysed: {sorted(ANALYSED_OPERATORS)}.")
    c = Circuit(name=f"{name} analysis")
    c = c.add_neuron("X", Role.INTER).add_neuron("Y", Role.INTER)
    for target in ("X", "Y"):
        c = c.add_neuron(f"{target}_on", Role.PULSE).add_neuron(f"{target}_off", Role.PULSE)
    for target in ("X", "Y"):
        c = c.add_synapse(f"{target}_on", target, "excitatory", drive_w, origin="analysis drive")
        c = c.add_synapse(f"{target}_off", target, "inhibitory", drive_w, origin="analysis drive")
    op = OPERATORS[name.removesuffix("_weak")]
    return op(c, "X", "Y", **ANALYSED_OPERATORS[name], reason="operator under analysis")


def random_pulses(
    key: jax.Array, n_steps: int, n: int, p_on: float = 0.01, p_off: float = 0.05
) -> jax.Array:
    """``n`` independent on/off pulse generators: -20 mV on, -70 mV off; shape (n_steps, n), mV."""
    u = jax.random.uniform(key, (n_steps, n))

    def tick(on, u_t):
        on = jnp.where(on, u_t >= p_off, u_t < p_on)
        return on, on

    _, on = jax.lax.scan(tick, jnp.zeros((n,), bool), u)
    return jnp.where(on, -20.0, -70.0)


def cross_correlation(x: np.ndarray, y: np.ndarray, max_lag: int) -> tuple[np.ndarray, np.ndarray]:
    """Normalised cross-correlation of trials ``x``, ``y`` (shape (trials, time)), averaged.

    Returns:
        ``(lags, c)``: integer lags -max_lag..max_lag (positive: y later) and c(lag) in [-1, 1].
    """
    x = np.asarray(x, np.float64)
    y = np.asarray(y, np.float64)
    x = (x - x.mean(-1, keepdims=True)) / np.maximum(x.std(-1, keepdims=True), 1e-12)
    y = (y - y.mean(-1, keepdims=True)) / np.maximum(y.std(-1, keepdims=True), 1e-12)
    n = x.shape[-1]
    lags = np.arange(-max_lag, max_lag + 1)
    c = np.empty(lags.shape)
    for k, lag in enumerate(lags):
        a = x[:, max(0, -lag) : n - max(0, lag)]
        b = y[:, max(0, lag) : n - max(0, -lag)]
        c[k] = np.mean(np.sum(a * b, axis=-1) / (n - abs(lag)))
    return lags, c


@functools.partial(jax.jit, static_argnames=("structure", "n_steps", "n_trials"))
def _run_trials(structure, params, key, n_steps: int, n_trials: int):
    def trial(k):
        drive = random_pulses(k, n_steps, 4)
        v = simulate(structure, params, reset_potentials(structure, params), drive, 0.01, Solver())
        return v[1:, 0], v[1:, 1], drive

    return jax.vmap(trial)(jax.random.split(key, n_trials))


def analyze_operator(
    name: str, key: jax.Array, n_steps: int = 6000, n_trials: int = 16, max_lag_s: float = 3.0
) -> OperatorAnalysis:
    """Drive operator ``name`` with random pulses and correlate X with Y (see the module docstring).

    Args:
        name: A key of :data:`ANALYSED_OPERATORS`.
        key: PRNG key (trials are independent draws).
        n_steps: Ticks of 10 ms per trial.
        n_trials: Trials, run at once with vmap.
        max_lag_s: Largest lag, s.
    """
    structure, params = compile_circuit(operator_circuit(name))
    x, y, drive = _run_trials(structure, params, key, n_steps, n_trials)
    lags, c = cross_correlation(np.asarray(x), np.asarray(y), int(round(max_lag_s / 0.01)))
    return OperatorAnalysis(
        name=name,
        lags_s=lags * 0.01,
        xcorr=c,
        t_s=np.arange(1, n_steps + 1) * 0.01,
        x_mv=np.asarray(x[0]),
        y_mv=np.asarray(y[0]),
        drive_mv=np.asarray(drive[0]),
    )


def analyze_operators(
    key: jax.Array, names: tuple[str, ...] | None = None, **kwargs
) -> dict[str, OperatorAnalysis]:
    """:func:`analyze_operator` for each name (default: all of :data:`ANALYSED_OPERATORS`)."""
    names = tuple(ANALYSED_OPERATORS) if names is None else names
    keys = jax.random.split(key, len(names))
    return {n: analyze_operator(n, k, **kwargs) for n, k in zip(names, keys, strict=True)}
