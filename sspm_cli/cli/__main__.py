"""``python -m sspm_cli.cli``: the ``sspm`` command."""

import sys

from .commands import main

sys.exit(main())
