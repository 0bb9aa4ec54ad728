"""The README's "Using sspm from Python" section runs as written."""

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def python_section_blocks():
    text = README.read_text(encoding="utf-8")
    section = text.split("## Using sspm from Python", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, re.S)


def test_python_section_runs(tmp_path, monkeypatch):
    blocks = python_section_blocks()
    assert len(blocks) >= 3
    monkeypatch.chdir(tmp_path)  # nothing the blocks do may depend on the working directory
    namespace: dict = {}
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        for block in blocks:
            exec(compile(block, str(README), "exec"), namespace)
    printed = out.getvalue()
    assert "theta = 26.38 deg" in printed          # the paper's Case A at alpha = beta = 0
    assert "payload.mass" in printed               # the ConfigError of Config.replace
    assert namespace["run"].specs_ok is True


def test_public_names_resolve_and_are_documented():
    import sspm_cli

    assert set(sspm_cli.__all__) == {"__version__", *sspm_cli._EXPORTS}
    for name in sspm_cli._EXPORTS:
        value = getattr(sspm_cli, name)
        assert value.__doc__ and value.__module__.startswith("sspm_cli"), name
