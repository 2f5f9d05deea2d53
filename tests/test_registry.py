"""The task registry and the task configs: lookups by name, each task's own [task] keys, and older
configs that still load."""

from __future__ import annotations

import dataclasses

import pytest

from wormjax import registry
from wormjax.experiments.config import ConfigError, config_from_dict, config_to_toml, load_config
from wormjax.tasks.base import Evaluates, Task, TaskConfig


def test_every_task_is_registered_under_its_config_kind():
    assert {"legacy_parking", "mjx_parking", "mjx_arm", "rnn_baselines", "cartpole"} <= set(
        registry.names()
    )
    for name, spec in registry.TASKS.items():
        assert spec.name == name
        assert isinstance(spec.default_config(), TaskConfig)
        assert spec.default_config().kind == name
        assert spec.default_config().problems() == [] or spec.build is None


def test_unknown_task_lists_the_registered_ones():
    with pytest.raises(KeyError, match="registered tasks: legacy_parking, mjx_parking"):
        registry.get("mjx_rover")
    with pytest.raises(ConfigError, match="'task.kind'.*registered tasks"):
        config_from_dict({"task": {"kind": "mjx_rover"}})


def test_load_builds_a_task_that_implements_the_protocol():
    task = registry.load("legacy_parking")
    assert isinstance(task, Task) and not isinstance(task, Evaluates)
    assert task.dim == task.initial_vector().shape[0] == 50  # opt_1: its 50 synapse weights
    with pytest.raises(TypeError, match="trains no parameter vector"):
        registry.load("rnn_baselines")


def test_each_task_has_its_own_keys():
    config = config_from_dict({"task": {"kind": "mjx_parking", "scenes": 2, "ticks": 300}})
    assert config.task.scenes == 2 and config.task.ticks == 300
    assert not hasattr(config.task, "network") and not hasattr(config.task, "stage")
    with pytest.raises(ConfigError, match="'task.scenes' must be >= 1"):
        config_from_dict({"task": {"kind": "mjx_parking", "scenes": 0}})
    with pytest.raises(ConfigError, match="unknown config key 'task.network'"):
        config_from_dict({"task": {"kind": "mjx_parking", "network": "npark"}})
    with pytest.raises(
        ConfigError, match="'task.stage' is 'sideways'; choose one of motor, triggers"
    ):
        config_from_dict({"task": {"kind": "mjx_arm", "stage": "sideways"}})


def test_resolved_configs_round_trip_through_toml(tmp_path):
    for kind in registry.names():
        config = config_from_dict({"task": {"kind": kind}})
        path = tmp_path / f"{kind}.toml"
        path.write_text(config_to_toml(config), encoding="utf-8")
        assert load_config(path) == config


def test_a_config_written_for_the_old_layout_loads(tmp_path):
    # every [task] table held every task's keys, every config a [baselines] table
    old = tmp_path / "old.toml"
    old.write_text(
        "[experiment]\nmode = 'memetic'\n"
        "[task]\nkind = 'legacy_parking'\nnetwork = 'opt_1'\ntrace = ''\nstage = 'kinematic'\n"
        "scenes = 4\n[baselines]\ntrain_episodes = 48\n",
        encoding="utf-8",
    )
    config = load_config(old)
    assert config.task.network == "opt_1" and config.optimizer.name == "memetic"
    # the rnn_baselines task reads [baselines] into [task], and names it where it was written
    table1 = tmp_path / "table1.toml"
    table1.write_text(
        "[task]\nkind = 'rnn_baselines'\n[baselines]\nsteps = 7\nmodels = ['LSTM-10-3']\n",
        encoding="utf-8",
    )
    assert dataclasses.asdict(load_config(table1).task)["steps"] == 7
    table1.write_text("[task]\nkind = 'rnn_baselines'\n[baselines]\nsteps = 0\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="'baselines.steps' must be >= 1"):
        load_config(table1)
    # an old key that does not apply is an error when it holds anything but the old default
    old.write_text("[task]\nkind = 'legacy_parking'\nstage = 'mjx'\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="unknown config key 'task.stage'"):
        load_config(old)


def test_another_tasks_table_with_settings_is_ignored_with_a_warning(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(
        "[task]\nkind = 'legacy_parking'\n[baselines]\nmodels = ['LSTM-10-3']\n", encoding="utf-8"
    )
    with pytest.warns(UserWarning, match=r"ignored \[baselines\].*rnn_baselines"):
        assert load_config(path).task.kind == "legacy_parking"
