"""Package discovery (everything else is in pyproject.toml): every package found under wormjax/,
so that a new task package needs no edit, plus the MJCF models of the top-level robots/ folder
installed as ``wormjax.robots``."""

from setuptools import find_packages, setup

setup(packages=find_packages(include=["wormjax", "wormjax.*"]) + ["wormjax.robots"])
