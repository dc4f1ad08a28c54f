"""JSON text in the layout of ``json.dumps(..., indent=1)``, byte for byte, written fast.

swarmsim's JSON files (Schedule, Report, Distances, Spanner) have always been written by
the standard library with ``indent=1``.  That encoder is pure Python once ``indent`` is
set: 31 s for the 7 M values of a 100,000-robot schedule.  :func:`encode` writes the same
bytes with orjson (a C library; numpy arrays are encoded in bulk without ``tolist``):

- orjson indents by two spaces per level; each line is re-indented to one space per level
  (JSON strings cannot hold a raw newline, so every newline is layout);
- orjson writes ``1e-7`` and ``0.00001`` where Python's ``repr`` writes ``1e-07`` and
  ``1e-05``; those numbers (rare: exponents -1 .. -9, and values in [1e-5, 1e-4)) are
  rewritten to ``repr``'s form.  The digits are the same: both write the shortest string
  that reads back as the same double, so every float round-trips exactly;
- non-finite floats become ``null``, as :func:`swarmsim.io.jsonable` makes them.

Anything orjson would write differently from the standard library -- text outside
printable ASCII (which ``ensure_ascii`` escapes), keys that are not strings, integers
beyond 64 bits, types orjson does not know -- goes to the standard library instead, so
the output is always exactly ``json.dumps(jsonable(data), indent=1) + "\\n"``.
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

import numpy as np
import orjson

__all__ = ["encode", "jsonable"]

# Types the standard library cannot write (dataclasses, dates, subclasses) go to it anyway,
# so that they fail (or are written) as they always were.
_OPTIONS = (
    orjson.OPT_INDENT_2
    | orjson.OPT_SERIALIZE_NUMPY
    | orjson.OPT_PASSTHROUGH_DATACLASS
    | orjson.OPT_PASSTHROUGH_DATETIME
    | orjson.OPT_PASSTHROUGH_SUBCLASS
)
# A number orjson writes unlike repr: a one-digit negative exponent, or 0.0000ddd.  It
# starts a token (a number follows whitespace, ':' or '[', or starts the text); one inside
# a string is told apart by the quotes before it on its line (see _python_number).
_ODD_NUMBER = re.compile(rb"(?<![^\s\[:,])-?(?:[0-9.]+e-[1-9](?![0-9])|0\.0000[1-9][0-9]*)")


def encode(data: Any) -> bytes:
    """``(json.dumps(jsonable(data), indent=1, allow_nan=False) + "\\n").encode()``, fast.

    Parameters
    ----------
    data : JSON-able value
        Dicts, lists, tuples, str, int, float, bool, None, and numpy arrays or scalars
        (written as their ``tolist()``); float arrays must be float64.

    Returns
    -------
    bytes
        ASCII JSON text ending in a newline.

    Raises
    ------
    TypeError
        A value JSON cannot hold (as ``json.dumps``).
    """
    try:
        raw = orjson.dumps(data, default=_refuse, option=_OPTIONS)
    except (TypeError, orjson.JSONEncodeError):
        return _stdlib(data)
    if not raw.isascii() or b"\x7f" in raw:
        return _stdlib(data)  # ensure_ascii escapes these
    return _reindent(_python_numbers(raw)) + b"\n"


def _python_numbers(raw: bytes) -> bytes:
    """``raw`` with the numbers orjson spells unlike ``repr`` rewritten.

    Such numbers are rare, and each contains ``e-`` or ``0.0000``: the lines holding those
    (found by ``bytes.find``, which is fast) are the only ones the regular expression reads,
    so a 100,000-robot schedule is not scanned byte by byte in Python's regex engine.
    """
    lines: set[int] = set()
    for needle in (b"e-", b"0.0000"):
        at = raw.find(needle)
        while at >= 0:
            start = raw.rfind(b"\n", 0, at) + 1
            lines.add(start)
            end = raw.find(b"\n", at)
            at = raw.find(needle, len(raw) if end < 0 else end)
    if not lines:
        return raw
    out: list[bytes] = []
    done = 0
    for start in sorted(lines):
        end = raw.find(b"\n", start)
        end = len(raw) if end < 0 else end
        out += [raw[done:start], _ODD_NUMBER.sub(_python_number, raw[start:end])]
        done = end
    out.append(raw[done:])
    return b"".join(out)


def _python_number(match: re.Match[bytes]) -> bytes:
    """The matched number as ``repr`` writes it, unless the match lies inside a string."""
    text = match.string
    line = text[text.rfind(b"\n", 0, match.start()) + 1 : match.start()]
    # One value per line: an odd number of unescaped quotes before the match opens a string.
    if line.replace(b"\\\\", b"").replace(b'\\"', b"").count(b'"') % 2:
        return match.group()
    return repr(float(match.group())).encode()


def _refuse(value: Any) -> Any:
    raise TypeError(f"left to the standard library: {type(value).__name__}")


def _reindent(raw: bytes) -> bytes:
    """Two spaces per level to one: deepest first, each line marked once it is done."""
    depth = 1
    while b"\n" + b"  " * depth in raw:
        depth += 1
    for d in range(depth - 1, 0, -1):
        raw = raw.replace(b"\n" + b"  " * d, b"\n\0" + b" " * d)
    return raw.replace(b"\n\0", b"\n")


def jsonable(value: Any) -> Any:
    """Replace non-finite floats by ``None`` (JSON has no Infinity), recursively."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    return value


def _stdlib(data: Any) -> bytes:
    text = json.dumps(jsonable(_plain(data)), indent=1, allow_nan=False)
    return (text + "\n").encode("ascii")


def _plain(value: Any) -> Any:
    """numpy arrays and scalars as Python values, recursively (for the standard library)."""
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value
