"""``sspm schema``: the JSON Schema of a config."""

from __future__ import annotations

import sys

from ...render.output import dumps
from ..subcommand import command


@command(short_help='Print the JSON Schema of a config.')
def schema():
    """Print the JSON Schema of a config, for editors' YAML support.

    Example: sspm schema > sspm.schema.json
    """
    from ...config.schema import config_schema

    sys.stdout.write(dumps(config_schema()) + "\n")
