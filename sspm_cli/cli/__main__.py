"""``python -m sspm_cli.cli``: the ``sspm`` command."""

from .commands import main

main()
