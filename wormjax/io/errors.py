"""Errors and warnings raised while reading circuit files."""

from __future__ import annotations

from pathlib import Path

__all__ = ["CircuitFileError", "CircuitFileWarning", "read_text_file"]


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
    """Read a small UTF-8 text file, refusing missing, empty and binary files with one clear error."""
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
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise CircuitFileError(
            path, f"not UTF-8 text (byte 0x{raw[exc.start]:02x}); is this a {what} file?", line
        ) from None
