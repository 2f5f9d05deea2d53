"""Task-independent pieces for simulated environments: where the MJCF models are
(:mod:`wormjax.envs.mjcf`), observations by name (:mod:`wormjax.envs.observations`), Brax's ``Env``
interface over a rollout simulator (:mod:`wormjax.envs.brax_env`), and MuJoCo's C engine as a
closed-loop simulator behind the same task functions as MJX (:mod:`wormjax.envs.mujoco_engine`;
import it from there, so that ``import wormjax.envs`` stays free of MuJoCo and JAX). Each robot task
keeps its own environment in its package under :mod:`wormjax.tasks`."""

from wormjax.envs.mjcf import robots_dir

__all__ = ["robots_dir"]
