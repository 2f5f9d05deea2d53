"""experiments/legacy_parking_snes.toml: the tuned legacy parking experiment, only its search
changed (3 memetic rounds, then SNES restarted from the best so far: issue 20)."""

import dataclasses
from pathlib import Path

from wormjax.experiments.config import load_config
from wormjax.optim.registry import stage_names

ROOT = Path(__file__).parent.parent / "experiments"


def test_snes_config_is_the_tuned_experiment_with_the_memetic_snes_chain():
    snes = load_config(ROOT / "legacy_parking_snes.toml")
    tuned = load_config(ROOT / "legacy_parking.toml")
    assert stage_names(snes.optimizer.name) == ("memetic",) + ("evosax.SNES",) * 12
    assert snes.memetic == dataclasses.replace(tuned.memetic, max_rounds=3)
    assert snes.evosax == dataclasses.replace(tuned.evosax, std_init=0.3, max_rounds=250)
    assert snes.task == tuned.task and snes.gradient == tuned.gradient
    assert snes.experiment == dataclasses.replace(tuned.experiment, name="legacy_parking_snes")
    assert snes.experiment.target_cost == 0.0845
