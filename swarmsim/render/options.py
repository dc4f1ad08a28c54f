"""Render settings checked with field names: frame sizes, positive numbers, ``[render]``.

Plain Python (no Pillow, imageio or matplotlib), so that a scenario's ``[render]`` table
or a ``--size`` option is checked before any rendering library is loaded.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from typing import Any

from swarmsim.errors import RenderError

__all__ = ["TABLE_KEYS", "options_from_table", "parse_size", "positive"]

#: The keys a scenario's ``[render]`` table may hold.
TABLE_KEYS = ("size", "fps", "speedup")


def parse_size(size: Any, *, what: str = "size") -> tuple[int, int]:
    """A frame size ``(W, H)`` in pixels from ``(W, H)``, ``[W, H]`` or ``"WxH"``.

    Raises
    ------
    RenderError
        Not two whole numbers, or one of them below 16 (or above 16384).
    """
    vals: Sequence[Any]
    if isinstance(size, str):
        parts = size.lower().replace("×", "x").split("x")
        if len(parts) != 2:
            raise RenderError(f"{what}: expected WxH (like 800x600), got {size!r}")
        try:
            vals = [int(p.strip()) for p in parts]
        except ValueError:
            raise RenderError(f"{what}: expected WxH (like 800x600), got {size!r}") from None
    else:
        try:
            vals = list(size)
        except TypeError:
            raise RenderError(f"{what}: expected (width, height), got {size!r}") from None
    if len(vals) != 2 or not all(
        isinstance(v, int) or (hasattr(v, "__index__") and not isinstance(v, bool)) for v in vals
    ):
        raise RenderError(f"{what}: expected two whole numbers (width, height), got {size!r}")
    w, h = (int(v) for v in vals)
    if w < 16 or h < 16:
        raise RenderError(f"{what}: {w}x{h} is too small (at least 16x16 pixels)")
    if w > 16384 or h > 16384:
        raise RenderError(f"{what}: {w}x{h} is too large (at most 16384 pixels a side)")
    return w, h


def positive(value: Any, what: str) -> float:
    """``value`` as a positive finite float.

    Raises
    ------
    RenderError
        A boolean, not a number, or not in ``(0, inf)``; the message starts with ``what``.
    """
    if isinstance(value, bool):
        raise RenderError(f"{what}: expected a positive number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise RenderError(f"{what}: expected a positive number, got {value!r}") from None
    if not (v > 0 and v < float("inf")):
        raise RenderError(f"{what}: expected a positive finite number, got {value!r}")
    return v


def options_from_table(table: Any, *, where: str = "render") -> dict[str, Any]:
    """Keyword arguments of :func:`~swarmsim.render.video.write_video` from ``[render]``.

    Recognised keys: ``size`` (``[W, H]`` or ``"WxH"``), ``fps``, ``speedup`` (simulated
    time units per video second). Missing keys are left out (the defaults apply).

    Raises
    ------
    RenderError
        An unknown key (with the nearest valid one suggested) or a bad value; the message
        names the field, e.g. ``render.size: ...``.
    """
    out: dict[str, Any] = {}
    for key, value in dict(table or {}).items():
        if key not in TABLE_KEYS:
            near = difflib.get_close_matches(key, TABLE_KEYS, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise RenderError(f"{where}.{key}: unknown key{hint}; known: {', '.join(TABLE_KEYS)}")
        if key == "size":
            out["size"] = parse_size(value, what=f"{where}.size")
        else:
            out[key] = positive(value, f"{where}.{key}")
    return out
