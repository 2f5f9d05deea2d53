"""Simulated environments (MuJoCo / MJX): the Pioneer 3-AT and its parking street (in progress)."""

from wormjax.envs.p3at import load_street_model, wheel_speeds

__all__ = ["load_street_model", "wheel_speeds"]
