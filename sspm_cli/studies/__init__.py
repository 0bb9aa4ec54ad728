"""Studies of a design: coupling maps, the optimiser, tolerance analysis, simulation and the
controller matrices of ``sspm export``.

Imports :mod:`sspm_cli.model` and :mod:`sspm_cli.config`; no rich, typer or matplotlib. Arguments are
typed values, not CLI strings: a bad value raises an exception naming the key path or parameter.
"""
