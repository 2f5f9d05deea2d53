"""Seeded random mutations of circuit files, for fuzzing the readers and the command line (issue 21):
the test suite's fuzz (``tests/test_bad_input.py``) and ``benchmarks/bad_input.py`` share them.

The kinds are those a user's damaged files show: a line deleted or duplicated, the file cut
anywhere, a byte flipped, a number replaced by a non-numeric, huge, NaN, negative or odd token, a
keyword swapped, a huge or odd ``size``, a UTF-8 byte-order mark (with CRLF line ends), a very long
line, and every weight set to one huge value.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Iterator

__all__ = ["KEYWORDS", "SUITE_BASES", "SUITE_SEED", "TOKENS", "iter_mutants", "mutants", "mutate"]

SUITE_BASES = ("opt_1", "npark", "npark_opt", "noopt", "modelred1", "narm_release_8")
"""The shipped networks (``wormjax.data.authors_file(name + ".bnn")``) the test suite's fuzz
mutates."""
SUITE_SEED = 21
"""The test suite's fuzz seed: ``mutants(400, SUITE_BASES' bytes, SUITE_SEED)`` are its cases
(``benchmarks/bad_input.py`` draws a fresh set that leaves them out)."""

TOKENS = [
    "nan", "inf", "-inf", "1e38", "3e38", "1e39", "-1e39", "-1", "0", "1e-46", "abc", "1e12",
    "2000000000", "10000000", "0x10", "1_0", "\u0663", "1.5", "99999", "-0", "1e308", "3.4e38",
]  # fmt: skip
"""Tokens a number may be replaced by."""

KEYWORDS = ["size", "cm", "const", "ex", "inh", "gj", "def", "sizee", "#", "EX", "\ufeffsize"]
"""Keywords a line's first token may be replaced by."""


def mutate(rng: random.Random, data: bytes) -> bytes:
    """One random mutation (of the kinds in the module docstring) of a file's bytes."""
    lines = data.split(b"\n")
    kind = rng.randrange(12)
    i = rng.randrange(len(lines))
    if kind == 0:  # delete a line
        del lines[i]
    elif kind == 1:  # duplicate a line
        lines.insert(i, lines[i])
    elif kind == 2:  # truncate anywhere
        return data[: rng.randrange(len(data) + 1)]
    elif kind == 3:  # flip a byte
        b = bytearray(data)
        if not b:  # cut to nothing by an earlier mutation
            return data
        b[rng.randrange(len(b))] = rng.randrange(256)
        return bytes(b)
    elif kind in (4, 5, 6):  # a number token replaced
        tokens = lines[i].split(b" ")
        j = rng.randrange(len(tokens))
        tokens[j] = rng.choice(TOKENS).encode()
        lines[i] = b" ".join(tokens)
    elif kind == 7:  # a keyword swapped
        tokens = lines[i].split(b" ")
        tokens[0] = rng.choice(KEYWORDS).encode()
        lines[i] = b" ".join(tokens)
    elif kind == 8:  # a huge or odd size
        size = rng.choice(["10000000", "2000000000", "1e12", "0", "-3", "1.5", "100001", "29"])
        lines = [b"size " + size.encode() if x.startswith(b"size") else x for x in lines]
    elif kind == 9:  # byte-order mark, CRLF
        return b"\xef\xbb\xbf" + data.replace(b"\n", b"\r\n")
    elif kind == 10:  # a very long line
        lines.insert(i, b"ex 0 1 " + b"7" * rng.choice([10, 100_000]))
    else:  # every weight set to one value
        w = rng.choice([b"1e38", b"3e38", b"1e39", b"0", b"1e30"])
        lines = [
            b" ".join(x.split(b" ")[:3] + [w]) if x.split(b" ")[0] in (b"ex", b"inh", b"gj") else x
            for x in lines
        ]
    return b"\n".join(lines)


def iter_mutants(bases: list[bytes], seed: int) -> Iterator[bytes]:
    """Mutated files without end, each one of ``bases`` with 1 to 3 mutations (1 in half the
    files), all drawn from ``random.Random(seed)``: the same arguments give the same files."""
    rng = random.Random(seed)
    while True:
        data = rng.choice(bases)
        for _ in range(rng.choice([1, 1, 2, 3])):
            data = mutate(rng, data)
        yield data


def mutants(n: int, bases: list[bytes], seed: int) -> list[bytes]:
    """The first ``n`` files of :func:`iter_mutants` (duplicates possible)."""
    return list(itertools.islice(iter_mutants(bases, seed), n))
