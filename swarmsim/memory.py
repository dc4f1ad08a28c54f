"""The memory budget: work whose memory is known up front is refused before it starts.

A dense N x N float64 matrix needs ``8 N^2`` bytes: 0.8 GB at N = 10,000, 80 GB at
100,000.  Code about to allocate such a thing calls :func:`require` with the bytes it will
need, what it is doing, and what to use instead; beyond the budget it gets a
:class:`~swarmsim.errors.MemoryBudgetError` of one line, instead of minutes of swapping
or numpy's ``_ArrayMemoryError`` traceback.

The budget is ``SWARMSIM_MEMORY`` when set (bytes, or a number with a unit: ``4G``,
``512M``, ``1.5GiB``; units are powers of 1024), else half of this machine's RAM
(``os.sysconf``, else ``/proc/meminfo``).
"""

from __future__ import annotations

import math
import os
import re

from swarmsim.errors import MemoryBudgetError

__all__ = [
    "ENV",
    "MemoryBudgetError",
    "budget",
    "dense_matrix_bytes",
    "format_bytes",
    "parse_size",
    "require",
]

#: The environment variable that sets the budget.
ENV = "SWARMSIM_MEMORY"
# Share of the machine's RAM when the variable is not set.
_RAM_FRACTION = 0.5
_UNITS = {"": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}
_SIZE = re.compile(r"^\s*([0-9]*\.?[0-9]+)\s*([KMGT]?)(?:I?B)?\s*$", re.IGNORECASE)


def parse_size(text: str) -> int:
    """Bytes in ``text``: ``"4G"``, ``"512m"``, ``"1.5GiB"``, ``"1000000"``.

    Raises
    ------
    MemoryBudgetError
        Text that is not a size.
    """
    m = _SIZE.match(text)
    if not m:
        raise MemoryBudgetError(
            f"{ENV}={text!r}: expected a size such as 4G, 512M or a number of bytes"
        )
    return int(float(m.group(1)) * _UNITS[m.group(2).upper()])


def _ram() -> int | None:
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        pass
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemTotal:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def budget() -> int:
    """The memory budget in bytes (module docstring); read anew at each call.

    Raises
    ------
    MemoryBudgetError
        ``SWARMSIM_MEMORY`` is set to something that is not a size.
    """
    text = os.environ.get(ENV)
    if text is not None and text.strip():
        return parse_size(text)
    ram = _ram()
    return int(ram * _RAM_FRACTION) if ram else 1 << 62


def format_bytes(n: float) -> str:
    """``n`` bytes for a message: ``74.5 GiB``, ``512 MiB``, ``12 KiB``."""
    for unit, size in (("TiB", 1 << 40), ("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= size:
            value = n / size
            return f"{value:.3g} {unit}" if value < 100 else f"{value:.0f} {unit}"
    return f"{int(n)} B"


def dense_matrix_bytes(n: int, copies: float = 1.0) -> int:
    """Bytes of ``copies`` dense ``n x n`` float64 matrices."""
    return math.ceil(8.0 * n * n * copies)


def require(nbytes: float, what: str, instead: str) -> None:
    """Refuse, before it starts, work that needs more than the budget.

    Parameters
    ----------
    nbytes : float
        Bytes the work will need at its peak.
    what : str
        What needs them, for the message (``"`distances` at N=100000"``).
    instead : str
        What to do instead (``"use the cfa planner"``).

    Raises
    ------
    MemoryBudgetError
        ``"<what> needs 74.5 GiB (memory budget 11.5 GiB, ...): <instead>"``, or a bad
        ``SWARMSIM_MEMORY``.
    """
    limit = budget()
    if nbytes > limit:
        source = (
            f"from {ENV}"
            if os.environ.get(ENV, "").strip()
            else f"half of this machine's RAM; {ENV} changes it"
        )
        raise MemoryBudgetError(
            f"{what} needs {format_bytes(nbytes)} (memory budget {format_bytes(limit)}, "
            f"{source}): {instead}"
        )
