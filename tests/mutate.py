"""Seeded, bounded mutations of files for the fuzz tests: the same seed gives the same cases."""

from __future__ import annotations

import random
import re
import struct
from typing import Any, Iterator

_NUMBERS = (b"0", b"-1", b"1", b"2.5", b"300", b"-129", b"65536", b"1e39", b"nan", b"inf",
            b"4294967296", b"18446744073709551616", b"99999999999999", b"", b"x")  # fmt: skip
_WORDS = (0, 1, 0x7F, 0x80, 0xFF, 0x7FFF, 0xFFFF, 0x7FFFFFFF, 0x80000000, 0xFFFFFFFF, 1 << 20)


def _mutate_once(b: bytearray, rng: random.Random) -> None:
    op = rng.randrange(7)
    i = rng.randrange(len(b) + 1)
    if op == 0 and b:  # flip a bit
        b[i % len(b)] ^= 1 << rng.randrange(8)
    elif op == 1 and b:  # an interesting byte
        b[i % len(b)] = rng.choice((0, 1, 0x7F, 0x80, 0xFF, 0x0A, 0x20))
    elif op == 2:  # delete a run
        del b[i : i + rng.randint(1, 64)]
    elif op == 3:  # insert random bytes
        b[i:i] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 16)))
    elif op == 4:  # truncate
        del b[i:]
    elif op == 5:  # an interesting 32-bit word, either byte order
        word = struct.pack(rng.choice("<>") + "I", rng.choice(_WORDS))
        b[i : i + 4] = word
    else:  # duplicate a chunk
        j = rng.randrange(len(b) + 1)
        b[i:i] = b[j : j + rng.randint(1, 256)]


def mutate_bytes(data: bytes, seed: int, count: int) -> Iterator[bytes]:
    """``count`` mutants of ``data``, each with one to four byte-level mutations."""
    rng = random.Random(seed)
    for _ in range(count):
        b = bytearray(data)
        for _ in range(rng.randint(1, 4)):
            _mutate_once(b, rng)
        yield bytes(b)


def mutate_numbers(text: bytes, seed: int, count: int) -> Iterator[bytes]:
    """``count`` mutants of a text format with one to three of its numbers replaced by
    boundary values, junk or nothing (headers: ``WIDTH``, ``SIZE``, ``COUNT`` ...)."""
    rng = random.Random(seed)
    spans = [m.span() for m in re.finditer(rb"-?[0-9][0-9.e+-]*", text)]
    for _ in range(count):
        picks = sorted(rng.sample(spans, min(len(spans), rng.randint(1, 3))), reverse=True)
        b = bytearray(text)
        for start, end in picks:
            b[start:end] = rng.choice(_NUMBERS)
        yield bytes(b)


_JUNK: tuple[Any, ...] = (None, -1, 0, 2.5, float("nan"), float("inf"), 1e12, "x", True, [],
                          {}, [1, 2], {"?": 1})  # fmt: skip


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


def mutate_tree(tree: dict[str, Any], seed: int, count: int) -> Iterator[dict[str, Any]]:
    """``count`` mutants of a JSON-like config: a value replaced by junk, a key deleted, or an
    unknown key added, one to three times."""
    import copy

    rng = random.Random(seed)
    for _ in range(count):
        t = copy.deepcopy(tree)
        for _ in range(rng.randint(1, 3)):
            paths = _paths(t)
            if not paths:
                break
            path = rng.choice(paths)
            parent = t
            for k in path[:-1]:
                parent = parent[k]
            op = rng.randrange(4)
            if op <= 1:
                parent[path[-1]] = rng.choice(_JUNK)
            elif op == 2 and isinstance(parent, dict):
                del parent[path[-1]]
            elif isinstance(parent, dict):
                parent[f"{path[-1]}_typo"] = 1
        yield t
