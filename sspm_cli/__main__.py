"""``python -m sspm_cli``: the ``sspm`` command."""

import sys

from .cli.commands import main

sys.exit(main())
