"""The ``sspm`` subcommands, one module each: parse the options, call the API or a study, render the
result (see :mod:`sspm_cli.cli.subcommand` for what they share).

To add a command: a module here with one function declared by ``@command(short_help=...)`` (from
:mod:`sspm_cli.cli.subcommand`), taking ``consoles`` and, for a design, ``config: ConfigInput = CONFIG``
(:mod:`sspm_cli.cli.options`, with ``JsonOption`` and ``out_option``); list it in :data:`COMMANDS` and
its name in :data:`sspm_cli.cli.app.COMMAND_ORDER` (its place in ``sspm --help``).  It raises
:class:`~sspm_cli.config.load.ConfigError` (or a study's ``InputError``) for a bad input, which becomes
one line and exit code 2; a parameter a study names gets its flag in ``options.OPTION_FLAGS``.
"""

from . import configs, evaluate, export, init, map, optimize, schema, simulate, sweep, tolerance, tradeoff

#: Every subcommand, as :mod:`sspm_cli.cli.app` registers them.
COMMANDS = (evaluate.evaluate, init.init, configs.configs, schema.schema, tolerance.tolerance, simulate.simulate,
            export.export, map.map_, optimize.optimize, sweep.sweep, tradeoff.tradeoff)
