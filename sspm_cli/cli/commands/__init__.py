"""The ``sspm`` subcommands, one module each: parse the options, call the API or a study, render the
result (see :mod:`sspm_cli.cli.subcommand` for what they share)."""

from . import configs, evaluate, export, init, map, optimize, schema, simulate, sweep, tolerance

#: Every subcommand, as :mod:`sspm_cli.cli.app` registers them.
COMMANDS = (evaluate.evaluate, init.init, configs.configs, schema.schema, tolerance.tolerance, simulate.simulate,
            export.export, map.map_, optimize.optimize, sweep.sweep)
