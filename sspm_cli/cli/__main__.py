"""``python -m sspm_cli.cli``: the ``sspm`` command."""

import sys

from . import main

sys.exit(main())
