"""Errors and warnings raised while reading circuit files, and the limits every reader checks.

The readers refuse, before they allocate anything of that size, a circuit of more than
:data:`MAX_NEURONS` neurons or :data:`MAX_SYNAPSES` synapses, and every number the simulator holds
in float32 (weights, capacitances, potentials) whose float32 value would not be finite (magnitude
above :data:`FLOAT32_MAX`).
"""

from __future__ import annotations

import errno
import math
import os
from pathlib import Path

__all__ = [
    "FLOAT32_MAX",
    "MAX_NEURONS",
    "MAX_SYNAPSES",
    "CircuitFileError",
    "CircuitFileWarning",
    "atomic_write_text",
    "float32_problem",
    "quote",
    "read_text_file",
]

MAX_NEURONS = 100_000
"""Most neurons a circuit file may declare (``size`` of a ``.bnn``, ``neurons`` of a ``.json``)."""

MAX_SYNAPSES = 1_000_000
"""Most synapses a circuit file may hold."""

FLOAT32_MAX = 3.4028234663852886e38
"""The largest finite float32; a value above it in magnitude is infinite in the simulator."""

_QUOTE_LIMIT = 40
"""Characters of an input token or line quoted in an error message (longer ones are cut)."""


def quote(text: str, limit: int = _QUOTE_LIMIT) -> str:
    """``repr(text)``, cut to about ``limit`` characters (with ``...`` and the full length) so
    that an error about a 100,000-character line stays one short line."""
    if len(text) <= limit:
        return repr(text)
    return f"{text[:limit]!r}... ({len(text)} characters)"


def float32_problem(value: float) -> str | None:
    """Why ``value`` cannot be held as a finite float32 (None if it can): NaN, an infinity, or a
    magnitude above :data:`FLOAT32_MAX`."""
    if not math.isfinite(value):
        return "is not a finite number"
    if abs(value) > FLOAT32_MAX:
        return f"overflows float32 (largest finite value {FLOAT32_MAX:.8g})"
    return None


class CircuitFileError(ValueError):
    """A circuit file cannot be read; the message names the file and, where known, the line.

    Attributes:
        path: The file.
        line: 1-based line number, or None when the problem is the file as a whole.
    """

    def __init__(self, path: str | Path, message: str, line: int | None = None) -> None:
        self.path = str(path)
        self.line = line
        where = f"{self.path}:{line}" if line is not None else self.path
        super().__init__(f"{where}: {message}")


class CircuitFileWarning(UserWarning):
    """A problem a lenient reader skipped (the message names the file and line)."""


def read_text_file(path: str | Path, what: str) -> str:
    """Read a small UTF-8 text file (a leading byte-order mark dropped), refusing missing, empty
    and binary files with one clear error."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise CircuitFileError(path, f"no such {what} file") from None
    except IsADirectoryError:
        raise CircuitFileError(path, f"is a directory, not a {what} file") from None
    except OSError as exc:
        raise CircuitFileError(path, f"cannot read: {exc.strerror or exc}") from None
    if not raw.strip():
        raise CircuitFileError(path, f"file is empty; a {what} file needs at least one statement")
    if b"\x00" in raw:
        raise CircuitFileError(
            path, f"looks like a binary file (NUL bytes), not a {what} text file"
        )
    try:
        return raw.decode("utf-8-sig")  # a leading UTF-8 byte-order mark is dropped
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise CircuitFileError(
            path, f"not UTF-8 text (byte 0x{raw[exc.start]:02x}); is this a {what} file?", line
        ) from None


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder, renamed into place.

    Raises:
        OSError: naming ``path`` itself (never the temporary file): a folder at ``path``, a
            missing parent folder, no permission. The temporary file is removed.
    """
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(errno.EISDIR, "is a folder; give a file name", str(path))
    if not path.parent.is_dir():
        raise FileNotFoundError(
            errno.ENOENT, f"no folder {str(path.parent)!r} to write into", str(path)
        )
    tmp = path.with_name(path.name + ".tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(path)
    except OSError as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise type(exc)(exc.errno, exc.strerror or str(exc), str(path)) from None
