"""Design configs: the schema (pydantic models), loading (YAML, bundled configs, overrides, errors)
and resolving a validated config into model inputs.

Imports pydantic, pyyaml and :mod:`sspm_cli.model`; no studies, rich, typer or matplotlib.
"""
