"""``python -m sspm_cli``: the ``sspm`` command."""

from .cli import run

run()
