"""Scenario files: TOML <-> :class:`~swarmsim.instance.Instance` plus settings.

A scenario file is TOML with a ``[domain]`` table (``outer`` and ``holes``, or ``wkt``), a
``[robots]`` table (explicit ``positions`` and/or a generator: ``count``, ``placement``,
``seed``...) and optional ``[scenario]``, ``[planner]``, ``[simulation]`` and ``[render]``
tables.  Every mistake in a file is reported as one :class:`~swarmsim.errors.ScenarioError`
whose message reads ``"<file>: <field>: <what is wrong>"``.

The minimal form every version accepts::

    [domain]
    outer = [[0, 0], [40, 0], [40, 30], [0, 30]]
    holes = [[[10, 10], [20, 10], [20, 12], [10, 12]]]

    [robots]
    positions = [[2, 2], [35, 25], [15, 20]]
    awake = [0]
    radius = 0.0
    speed = 1.0

:func:`scenario_to_toml` writes the explicit form (generated robots expanded to positions);
floats are written with ``repr`` so that a file read back gives a bit-identical instance.

Modules: :mod:`~swarmsim.scenario.model` (the :class:`Scenario` value),
:mod:`~swarmsim.scenario.parsing` (TOML -> Scenario, every error naming its field),
:mod:`~swarmsim.scenario.placement` (the robot generators: uniform, grid, clusters) and
:mod:`~swarmsim.scenario.writing` (Scenario -> TOML, files written atomically).
"""

from __future__ import annotations

from swarmsim.scenario.model import Scenario
from swarmsim.scenario.parsing import load_scenario, loads_scenario
from swarmsim.scenario.writing import save_scenario, scenario_to_toml

__all__ = ["Scenario", "load_scenario", "loads_scenario", "save_scenario", "scenario_to_toml"]
