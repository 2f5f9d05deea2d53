"""A rollout's memory does not grow with the horizon unless a trajectory is recorded."""

from __future__ import annotations

from wormjax.experiments.config import ExperimentConfig
from wormjax.experiments.memory import rollout_memory
from wormjax.experiments.runner import build_task


def test_rollout_memory_is_flat_in_the_horizon_without_a_trajectory():
    task = build_task(ExperimentConfig())
    short, long = (rollout_memory(task, n, batch=8) for n in (300, 3000))
    assert short["temp_bytes"] == long["temp_bytes"]
    assert short["output_bytes"] == long["output_bytes"] == 8 * 4  # the costs (float32)
    # the arguments grow only by the precomputed schedule: a few bytes a step
    assert (long["argument_bytes"] - short["argument_bytes"]) / 2700 < 32
    rec_short, rec_long = (rollout_memory(task, n, batch=8, record=True) for n in (300, 3000))
    assert rec_long["output_bytes"] > 9 * rec_short["output_bytes"]
