"""``sspm configs``: the bundled configs."""

from __future__ import annotations

from ..consoles import Consoles
from ..options import JsonOption
from ..subcommand import command


@command(short_help='List the bundled configs.')
def configs(consoles: Consoles, as_json: bool = JsonOption):
    """List the bundled configs (usable by bare name from any folder).

    Example: sspm configs && sspm evaluate case_b
    """
    from ...reports.evaluate import bundled_config_summaries
    from ...render.tables import configs_table

    consoles.emit({"configs": bundled_config_summaries()}, as_json, lambda report: [configs_table(report)])
