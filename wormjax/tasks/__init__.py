"""Robot tasks, one package each: its environment(s), surrogate, controller, cost of a parameter
vector, evaluation, figures and Brax adapter, with its own config dataclass.

Every task implements :class:`wormjax.tasks.base.Task` and is listed in :mod:`wormjax.registry`
(which imports the tasks; no task imports the registry or the runner above it). Tasks may build on
each other (the RNN baselines imitate the legacy parking network) and on the generic layers below
(circuit, dynamics, controllers, envs, optim, viz).
"""
