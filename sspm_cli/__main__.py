"""``python -m sspm_cli``: the ``sspm`` command."""

from .cli.commands import main

main()
