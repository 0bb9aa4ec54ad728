"""Plain-data reports (the ``--json`` objects): dictionaries of numbers, strings and lists built
from study results.

Imports :mod:`sspm_cli.model`, :mod:`sspm_cli.config` and :mod:`sspm_cli.studies`; no rich, typer or
matplotlib.
"""
