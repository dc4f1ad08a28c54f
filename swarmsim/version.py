"""The version of swarmsim (also ``swarmsim.__version__``), in a leaf module.

Modules that record the version (the simulation's stats, the CLI's ``--version``) import
it from here, not from the package root, so that nothing imports ``swarmsim`` back.
"""

__all__ = ["__version__"]

__version__ = "0.1.0"
