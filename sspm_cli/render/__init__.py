"""Rendering results: rich tables, matplotlib figures and the files a command writes.

Writers compute nothing: they take reports and study results. Imports rich, matplotlib and the
plain-data layers; no typer.
"""
