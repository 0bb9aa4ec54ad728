"""``sspm init``: a commented starter config."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional

import typer

from ...config.load import ConfigError
from ...config.text import shorten
from ...render.output import OutputError, prepare_folder
from ..consoles import Consoles
from ..subcommand import command


@command(short_help='Write a commented starter config.')
def init(
    consoles: Consoles,
    name: str = typer.Argument(..., metavar="NAME", show_default=False,
                               help="Name of the new design; the file is NAME.yaml unless NAME ends in .yaml "
                                    "(a NAME with folders, rigs/second, writes into them)."),
    out: Optional[Path] = typer.Option(None, "--out", metavar="DIR",
                                       help="Folder to write the file into (default: here)."),
):
    """Write a commented starter config (the paper's Case A with every key explained).

    Example: sspm init my_rig && sspm evaluate my_rig.yaml
    """
    from ...config.load import starter_config_text
    from ...render.output import write_text

    base = "" if name.endswith(("/", os.sep)) else Path(name).name
    stem = base.removesuffix(".yaml") if base.endswith(".yaml") else base.removesuffix(".yml")
    if not stem.strip() or stem in (".", ".."):
        raise ConfigError(f"NAME {name!r}: give the new design a file name, e.g. sspm init my_rig")
    filename = name if name.endswith((".yaml", ".yml")) else f"{name}.yaml"
    path = (out if out is not None else Path(".")) / filename
    try:
        prepare_folder(path.parent)
        if path.exists():
            raise OutputError(f"{path}: already exists; sspm init never overwrites a config, choose another NAME")
        write_text(path, starter_config_text(Path(filename).stem))
    except OutputError:
        raise
    except OSError as exc:  # a read-only folder, a name too long for the file system
        raise OutputError(f"{shorten(path)}: cannot write the config: {exc.strerror or exc}; choose another NAME "
                          f"or --out folder") from None
    consoles.say(f"wrote {path}")
