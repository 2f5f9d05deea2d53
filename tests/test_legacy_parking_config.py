"""experiments/legacy_parking.toml, the default legacy parking search (issue 20): 3 memetic rounds of
the tuned search, then SNES restarted from the best so far; the same task as Algorithm 2's config."""

from pathlib import Path

from wormjax.experiments.config import load_config
from wormjax.optim.registry import stage_names

ROOT = Path(__file__).parent.parent / "experiments"


def test_the_default_is_the_memetic_snes_chain_on_the_papers_task():
    c = load_config(ROOT / "legacy_parking.toml")
    paper = load_config(ROOT / "legacy_parking_paper.toml")
    assert stage_names(c.optimizer.name) == ("memetic",) + ("evosax.SNES",) * 12
    assert c.memetic.max_rounds == 3 and c.memetic.pop_size == 256 and c.memetic.step_size == 0.6
    assert (c.evosax.pop_size, c.evosax.std_init, c.evosax.max_rounds) == (64, 0.3, 250)
    assert (c.evosax.lower, c.evosax.upper) == (c.task.init_low, c.task.init_high) == (0.0, 2.0)
    assert c.task == paper.task and c.task.init == "random"
    assert c.experiment.target_cost == paper.experiment.target_cost == 0.0845
    assert c.experiment.devices == 1  # portable; --set experiment.devices=2 on a 2-core CPU
