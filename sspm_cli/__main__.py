"""``python -m sspm_cli``: the ``sspm`` command."""

import sys

from .cli import main

sys.exit(main())
