"""The render package's error: what cannot be rendered as asked."""

from __future__ import annotations

from swarmsim.errors import SwarmsimError

__all__ = ["RenderError"]


class RenderError(SwarmsimError, ValueError):
    """Something cannot be rendered as asked: a size, frame rate, extension or recording."""
