"""Where the MJCF robot models live: the top-level ``robots/`` folder (installed as ``wormjax.robots``)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["robots_dir"]


def robots_dir() -> Path:
    """The folder holding the MJCF models (installed package data, else the source tree's robots/).

    Raises:
        FileNotFoundError: neither holds the models.
    """
    try:
        path = Path(str(resources.files("wormjax").joinpath("robots")))
        if (path / "README.md").is_file():
            return path
    except (ModuleNotFoundError, TypeError):  # pragma: no cover
        pass
    path = Path(__file__).resolve().parents[2] / "robots"
    if not (path / "README.md").is_file():
        raise FileNotFoundError(f"MJCF models not found (looked in wormjax/robots and {path})")
    return path
