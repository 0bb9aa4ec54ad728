"""``python -m sspm_cli.cli``: the ``sspm`` command."""

from . import run

run()
