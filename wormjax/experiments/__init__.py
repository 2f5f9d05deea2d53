"""Experiments: TOML configs, tasks (cost functions of parameter vectors), the runner, checkpoints."""
