"""The ``[task]`` config of ``kind = "rnn_baselines"`` (its registry entry: :mod:`wormjax.tasks.rnn_baselines.spec`)."""

from __future__ import annotations

from dataclasses import dataclass

from wormjax.tasks.base import TaskConfig

__all__ = ["RnnBaselinesConfig"]


@dataclass(frozen=True)
class RnnBaselinesConfig(TaskConfig):
    """Table I and the noise experiments: RNNs trained to imitate ``network`` in the legacy loop.

    Older configs keep these keys in a ``[baselines]`` table; it is read into ``[task]``.
    Imitation data: ``train_episodes`` and ``test_episodes`` closed-loop episodes of the DO network,
    each from a start jittered by up to ``start_xy_m`` / ``start_theta_rad`` and with
    ``record_noise_mv`` of white sensor noise. Training: ``steps`` Adam steps of ``batch`` episodes
    at ``learning_rate`` for each of ``models`` (empty: the seven of Table I); ``narx_training``
    ``series_parallel`` (recorded outputs fed back) or ``parallel`` (its own). Noise sweep
    (``wormjax report noise``): ``noise_stds_mv`` (mV), ``noise_seeds`` draws per held-out
    episode, on the first ``noise_episodes`` held-out episodes."""

    kind: str = "rnn_baselines"
    network: str = "opt_1"
    trace: str = ""
    models: tuple[str, ...] = ()
    train_episodes: int = 48
    test_episodes: int = 16
    start_xy_m: float = 0.03
    start_theta_rad: float = 0.03
    record_noise_mv: float = 0.5
    steps: int = 800
    batch: int = 16
    learning_rate: float = 0.003
    narx_training: str = "series_parallel"
    noise_stds_mv: tuple[float, ...] = (0.0, 1.0, 2.0, 5.0, 10.0, 20.0)
    noise_seeds: int = 16
    noise_episodes: int = 4

    def problems(self) -> list[tuple[str, str]]:
        from wormjax.tasks.rnn_baselines.models import BaselineSpec

        out = super().problems()
        for name in self.models:
            try:
                BaselineSpec.parse(name)
            except ValueError as exc:
                out.append(("models", str(exc)))
        if len(set(self.models)) != len(self.models):
            out.append(("models", "names a model twice"))
        if self.narx_training not in ("series_parallel", "parallel"):
            out.append(("narx_training", f"is {self.narx_training!r}; series_parallel or parallel"))
        for key in (
            "train_episodes",
            "test_episodes",
            "steps",
            "batch",
            "noise_seeds",
            "noise_episodes",
        ):
            if getattr(self, key) < 1:
                out.append((key, "must be >= 1"))
        if self.noise_episodes > self.test_episodes:
            out.append(("noise_episodes", "exceeds 'task.test_episodes'"))
        if any(x < 0 for x in self.noise_stds_mv) or min(self.start_xy_m, self.record_noise_mv) < 0:
            out.append(("noise_stds_mv", "noise levels and jitter must be >= 0"))
        return out
