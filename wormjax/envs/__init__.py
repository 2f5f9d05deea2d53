"""Task-independent pieces for simulated environments: where the MJCF models are, and Brax's ``Env``
interface over a functional ``reset``/``step``. Each robot task keeps its own environment in its
package under :mod:`wormjax.tasks`."""

from wormjax.envs.mjcf import robots_dir

__all__ = ["robots_dir"]
