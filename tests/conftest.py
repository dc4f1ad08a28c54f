"""Test-wide hypothesis profiles: ``fast`` (the default, what ``make test`` and CI run) and
``deep`` (``make test-deep``).

- ``fast``: a fifth of the examples of the reference profile (hypothesis's 100),
  derandomized (the same examples on every run and every machine), no deadline (timings on a
  shared machine mean nothing), no example database (nothing written to disk).
- ``deep``: five times the reference (25 times ``fast``), *not* derandomized, so every
  run explores inputs no earlier run tried; failures are kept in hypothesis's example
  database (``.hypothesis/``) and replayed first on the next run.

Every property test states its examples relative to the reference with
:func:`strategies.examples`, so the profile scales all of them alike.  Choose a profile with
``--hypothesis-profile NAME`` or the ``HYPOTHESIS_PROFILE`` environment variable.
"""

import os

from hypothesis import HealthCheck, settings

_SLOW_DRAWS = [HealthCheck.too_slow, HealthCheck.data_too_large]

settings.register_profile(
    "fast",
    max_examples=20,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=_SLOW_DRAWS,
)
settings.register_profile(
    "deep",
    max_examples=500,
    derandomize=False,
    deadline=None,
    suppress_health_check=_SLOW_DRAWS,
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "fast"))
