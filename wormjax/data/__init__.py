"""Files shipped with wormjax: the authors' networks and reference trajectory (GPL-3.0, see
``authors/ORIGIN.md``)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = [
    "AUTHORS_NETWORKS",
    "PARK_NETWORKS",
    "authors_file",
    "robot_trace_path",
    "resolve_network",
]

AUTHORS_NETWORKS = (
    "opt_1",
    "npark",
    "npark_opt",
    "noopt",
    "modelred1",
    "modelred2",
    "modelred3",
    "modelred4",
    "narm_release_8",
)
"""Names of the shipped ``.bnn`` networks."""
PARK_NETWORKS = ("opt_1", "npark", "npark_opt", "modelred1", "modelred2", "modelred3", "modelred4")
"""Shipped networks that have the authors' park binding."""


def authors_file(name: str) -> Path:
    """Path of a shipped authors' file, e.g. ``authors_file("opt_1.bnn")``."""
    path = Path(str(resources.files(__name__).joinpath("authors", name)))
    if not path.is_file():
        raise FileNotFoundError(f"wormjax ships no authors' file {name!r}")
    return path


def robot_trace_path() -> Path:
    """The authors' parking reference trajectory ``robot_trace.dat``."""
    return authors_file("robot_trace.dat")


def resolve_network(spec: str | Path) -> Path:
    """A path as given if it exists, else the shipped network of that name (``opt_1`` or
    ``opt_1.bnn``); otherwise the path as given (the reader then reports it missing)."""
    path = Path(spec)
    if path.exists():
        return path
    stem = path.name[:-4] if path.name.endswith(".bnn") else path.name
    if str(path.parent) in ("", ".") and stem in AUTHORS_NETWORKS:
        return authors_file(f"{stem}.bnn")
    return path
