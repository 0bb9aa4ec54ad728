"""Every page of the documentation (README.md and docs/**/*.md) does what it shows.

The rules of the code blocks (the plan of issue 28; a page's writer keeps to them):

- ```bash (or sh, shell): one command per line, run in a fresh folder per page (the lines of a page share it, in
  order). ``sspm ...`` runs in this process through the CLI and must exit 0, or the code a trailing
  ``# exits N`` states. ``pip install ...`` is not run: every extra it names must exist in pyproject.toml.
  ``cd``, ``ls`` and ``cat`` are allowed (their paths must exist); nothing else, no pipes. A line run
  before in the same state (the same files in its folder) is not run again: its files are copied.
- ```python: the blocks of a page run in order in one namespace, in that page's folder.
- ```yaml: parsed; one that starts with ``name:`` is a full config and must pass ``load_config``.
- ```text and other languages: samples, not run. README's worked-run sample: its numbers are those of
  the real run of the same command. A line there that shows an example command (``sspm COMMAND ...``,
  too costly to run in the suite) is parsed as the CLI parses it: options, types, config, --set.

Also: README's length and links, the generated reference pages are current (each test prints the
command that regenerates them), CITATION.cff's version, the public API's names.
"""

from __future__ import annotations

import contextlib
import io
import re
import shlex
import shutil
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import yaml

import sspm_cli
from sspm_cli.cli import main
from sspm_cli.cli import reference_pages
from sspm_cli.config.load import load_config

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PAGES = [README, *sorted((ROOT / "docs").rglob("*.md"))]
MAX_README_CHARACTERS = 12_000
#: A fenced block, indented or not (in a list or an admonition): its indent, language and body.
FENCE = re.compile(r"^(?P<indent>[ \t]*)```(?P<lang>[\w-]*)[^\n]*\n(?P<body>.*?)^(?P=indent)```[ \t]*$", re.M | re.S)
EXITS = re.compile(r"#\s*exits\s+(\d+)\s*$")
NOT_ONE_COMMAND = {"|", "||", "&&", ";", ">", ">>", "<", "&"}
#: A line that shows an sspm command (sspm and a command name first), in a block not run.
SHOWN_COMMAND = re.compile(r"sspm [a-z]+(?:\s|$)")
#: A usage line, not an example: [OPTIONS], NAME-like placeholders, "...".
SYNOPSIS = re.compile(r"\[[A-Z]+\]|\.\.\.|<[\w ]+>")
EXTRAS = set(tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["optional-dependencies"])


def blocks(text: str) -> list[tuple[str, str]]:
    """The fenced blocks of a page in order: (language, body without the block's indent)."""
    out = []
    for match in FENCE.finditer(text):
        indent = len(match["indent"])
        body = "".join(line[indent:] if line[:indent].strip() == "" else line
                       for line in match["body"].splitlines(keepends=True))
        out.append((match["lang"].lower(), body))
    return out


@dataclass
class Run:
    """One ``sspm`` line's result, and the files it wrote (kept under ``files``)."""

    code: int
    stdout: str
    stderr: str
    files: Path
    written: list[str] = field(default_factory=list)


def _state(folder: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file()}


class Pages:
    """Runs the lines of the pages, each distinct (line, folder state) once."""

    def __init__(self, cache: Path):
        self.cache = cache
        self.runs: dict[tuple, Run] = {}

    def sspm(self, argv: list[str], root: Path, cwd: Path) -> Run:
        before = _state(root)
        key = (tuple(argv), str(cwd.relative_to(root)), tuple(sorted((k, v[0]) for k, v in before.items())))
        if key in self.runs:
            run = self.runs[key]
            for name in run.written:
                (root / name).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(run.files / name, root / name)
            return run
        out, err = io.StringIO(), io.StringIO()
        with contextlib.chdir(cwd), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
        after = _state(root)
        files = self.cache / str(len(self.runs))
        written = [name for name, stamp in after.items() if before.get(name) != stamp]
        for name in written:
            (files / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(root / name, files / name)
        self.runs[key] = Run(code, out.getvalue(), err.getvalue(), files, written)
        return self.runs[key]


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    with pytest.MonkeyPatch.context() as monkeypatch:
        monkeypatch.setenv("COLUMNS", "200")
        yield Pages(tmp_path_factory.mktemp("docs-runs"))


def run_shell_line(line: str, pages: Pages, root: Path, cwd: Path, where: str) -> Path:
    """One line of a bash block; returns the folder the next line runs in."""
    expected = int(EXITS.search(line)[1]) if EXITS.search(line) else 0
    words = shlex.split(line, comments=True)
    if not words:
        return cwd
    command, args = words[0], words[1:]
    if command == "pip":
        named = {extra for group in re.findall(r"\.\[([\w,-]+)\]", line) for extra in group.split(",")}
        assert named <= EXTRAS, f"{where}: no such extra in pyproject.toml: {sorted(named - EXTRAS)}"
        return cwd
    assert not NOT_ONE_COMMAND & set(words), f"{where}: one command per line, no pipes or redirections: {line}"
    paths = [cwd / arg for arg in args if not arg.startswith("-")]
    if command == "cd":
        assert len(paths) == 1 and paths[0].is_dir() and paths[0].resolve().is_relative_to(root.resolve()), \
            f"{where}: cd into a folder the page made: {line}"
        return paths[0]
    if command in ("ls", "cat"):
        missing = [str(p.relative_to(cwd)) for p in paths if not p.exists()]
        assert not missing, f"{where}: {command}: no such file {missing}"
        return cwd
    assert command == "sspm", f"{where}: only sspm, pip install, cd, ls and cat run in docs: {line}"
    run = pages.sspm(args, root, cwd)
    assert run.code == expected, f"{where}: {line}\nexit {run.code}, expected {expected}\n{run.stderr[-2000:]}"
    return cwd


def check_yaml(body: str, where: str, folder: Path) -> None:
    data = yaml.safe_load(body)
    first = next((line for line in body.splitlines() if line.strip() and not line.lstrip().startswith("#")), "")
    if first.startswith("name:"):
        path = folder / "docs-block.yaml"
        path.write_text(body, encoding="utf-8")
        load_config(path)  # a ConfigError names the key
        path.unlink()
    assert data is not None, f"{where}: an empty yaml block"


def run_page(page: Path, pages: Pages, root: Path) -> str:
    """Runs every block of ``page`` in the folder ``root``; returns what its python blocks printed."""
    namespace: dict = {"__name__": "__docs__"}
    printed = io.StringIO()
    cwd = root
    for number, (lang, body) in enumerate(blocks(page.read_text(encoding="utf-8")), 1):
        where = f"{page.relative_to(ROOT)}, block {number} ({lang})"
        if lang in ("bash", "sh", "shell"):
            for line in body.splitlines():
                cwd = run_shell_line(line, pages, root, cwd, where)
        elif lang == "python":
            with contextlib.chdir(cwd), contextlib.redirect_stdout(printed):
                exec(compile(body, where, "exec"), namespace)
        elif lang in ("yaml", "yml"):
            check_yaml(body, where, cwd)
    return printed.getvalue()


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(ROOT)) for p in PAGES])
def test_every_block_of_the_page_runs(page, pages, tmp_path):
    printed = run_page(page, pages, tmp_path)
    if page == README:
        assert "theta = 26.38 deg" in printed              # the paper's Case A at alpha = beta = 0
        assert "theta = 1.406 deg" in printed              # and at n = 0.95
        assert "payload.mass" in printed                   # the ConfigError of Config.replace


def test_the_shell_rules_refuse_what_they_say(pages, tmp_path):
    for line in ("sspm configs | head", "rm -rf x", "cd ..", "cat missing.yaml", "pip install '.[nosuch]'"):
        with pytest.raises(AssertionError):
            run_shell_line(line, pages, tmp_path, tmp_path, "self-test")
    with pytest.raises(AssertionError, match="expected 3"):
        run_shell_line("sspm configs  # exits 3", pages, tmp_path, tmp_path, "self-test")
    assert [lang for lang, _ in blocks("text\n  ```bash\n  ls\n  ```\n```text\nx\n```\n")] == ["bash", "text"]



def shown_commands() -> list[tuple[str, str]]:
    """The ``sspm`` lines of the blocks that are shown, not run (```text): (where, line)."""
    found = []
    for page in PAGES:
        for number, (lang, body) in enumerate(blocks(page.read_text(encoding="utf-8")), 1):
            if lang in ("bash", "sh", "shell", "python"):
                continue
            found += [(f"{page.relative_to(ROOT)}, block {number}", line.strip())
                      for line in body.splitlines() if SHOWN_COMMAND.match(line.strip()) and not SYNOPSIS.search(line)]
    return found


def parse_command_line(words: list[str]):
    """``sspm WORDS`` parsed as the CLI parses it (options, their types, the config and its --set
    overrides loaded and validated), without running the command; returns the command's context."""
    import typer.main

    from sspm_cli.cli.app import app
    from sspm_cli.cli.options import ConfigInput

    group = typer.main.get_command(app)
    top = group.context_class(group, info_name="sspm")
    name, command, rest = group.resolve_command(top, list(words))
    context = command.make_context(name, rest, parent=top)
    if "set_" in context.params:
        ConfigInput(context.params["config_argument"], context.params["config_option"],
                    context.params["set_"]).load()
    return context


@pytest.mark.parametrize("where, line", shown_commands())
def test_a_command_shown_but_not_run_is_a_valid_command_line(where, line):
    """The examples too costly for the suite (an 8-point front, four optimize runs, a parts map) are
    shown in text blocks: each still parses as the CLI parses it, its config and overrides valid."""
    parse_command_line(shlex.split(line, comments=True)[1:])


def test_the_command_line_check_refuses_what_the_cli_refuses():
    from sspm_cli.config.load import ConfigError

    for words in (["optimize", "case_a", "--no-such-option"], ["map", "--resolution", "many"], ["nosuch"]):
        with pytest.raises(Exception) as caught:  # typer's own copy of click's UsageError and subclasses
            parse_command_line(words)
        assert "UsageError" in [kind.__name__ for kind in type(caught.value).__mro__], words
    with pytest.raises(ConfigError, match="optimize.objective"):
        parse_command_line(["optimize", "case_a", "--set", "optimize.objective=nosuch"])
    assert parse_command_line(["tradeoff", "case_a", "--spec", "workspace_volume=0.15:0.5:8"]).info_name == "tradeoff"

NUMBER = re.compile(r"(?<![\w.])[-+]?\d[\d,]*(?:\.\d+)?(?:e[-+]?\d+)?")


def worked_run_samples() -> list[str]:
    section = README.read_text(encoding="utf-8").split("## A worked run", 1)[1].split("\n## ", 1)[0]
    return [body for lang, body in blocks(section) if lang == "text"]


def test_the_readme_sample_is_the_real_output(pages, tmp_path):
    samples = worked_run_samples()
    assert len(samples) == 2
    run = pages.sspm(["optimize", "case_a"], tmp_path, tmp_path)   # the README's run, shared when it ran
    assert run.code == 0
    real = run.stdout + run.stderr
    sample = re.sub(r"; [\d.]+ s$", "", "\n".join(samples), flags=re.M)   # the run's time varies
    missing = sorted(set(NUMBER.findall(sample)) - set(NUMBER.findall(real)), key=sample.index)
    assert not missing, f"numbers of README's sample not in the real output of sspm optimize case_a: {missing}"
    for line in re.sub(r"; [\d.]+ s$", "", samples[1], flags=re.M).splitlines():
        assert line in run.stderr, line


def readme_links() -> list[str]:
    text = README.read_text(encoding="utf-8")
    return re.findall(r"\]\(([^)\s]+)\)", text)


def test_readme_is_short_and_its_links_resolve():
    assert len(README.read_text(encoding="utf-8")) <= MAX_README_CHARACTERS
    links = readme_links()
    assert len(links) >= 10
    local = [link.split("#")[0] for link in links if not re.match(r"[a-z]+:", link) and not link.startswith("#")]
    missing = [link for link in local if not (ROOT / link).exists()]
    assert not missing, f"README links to files that do not exist: {missing}"


def test_the_readme_starts_with_the_two_set_up_commands():
    first_lang, first = blocks(README.read_text(encoding="utf-8"))[0]
    assert first_lang == "bash" and first.splitlines() == [
        "pip install . && sspm optimize case_a", "pip install '.[test,engine,sweep,mujoco]' && python -m pytest -q"]
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert first.splitlines()[1] in ci.splitlines()          # what CI runs is what README says


@pytest.mark.parametrize("name", sorted(reference_pages.PAGES))
def test_the_generated_reference_page_is_current(name):
    path = ROOT / reference_pages.FOLDER / name
    assert path.is_file() and path.read_text(encoding="utf-8") == reference_pages.PAGES[name](), \
        f"{reference_pages.FOLDER / name} is stale: run {reference_pages.COMMAND} (from the repository's top)"


def test_the_reference_pages_cover_their_sources():
    from sspm_cli.model.specs import QUANTITIES

    configs = (ROOT / "docs/reference/configs.md").read_text(encoding="utf-8")
    for key in ("geometry.r_b", "optimize.bounds.n", "specs.excursions.rz", "tolerance.weights.range"):
        assert f"| `{key}` |" in configs, key
    specs = (ROOT / "docs/reference/specs.md").read_text(encoding="utf-8")
    assert all(f"| `{q.name}` |" in specs for q in QUANTITIES)
    cli = (ROOT / "docs/reference/cli.md").read_text(encoding="utf-8")
    for command in ("optimize", "tradeoff", "evaluate", "map", "tolerance", "sweep", "simulate", "export"):
        assert f"## sspm {command} {{#{command}}}" in cli, command
    api = (ROOT / "docs/reference/api.md").read_text(encoding="utf-8")
    assert all(f"::: {module}.{name}\n" in api for name, module in sspm_cli._EXPORTS.items())


def test_every_config_key_has_a_description():
    from sspm_cli.config.schema import Config

    def undescribed(model, prefix=""):
        for name, info in model.model_fields.items():
            if not info.description:
                yield prefix + name
            for sub in reference_pages._section_models(info.annotation):
                yield from undescribed(sub, f"{prefix}{name}.")
    assert list(undescribed(Config)) == []


def test_citation_names_this_version():
    citation = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    assert citation["version"] == sspm_cli.__version__ and citation["cff-version"] == "1.2.0"
    assert "passive joint damping" in citation["message"]


def test_public_names_resolve_and_are_documented():
    assert set(sspm_cli.__all__) == {"__version__", *sspm_cli._EXPORTS}
    for name in sspm_cli._EXPORTS:
        value = getattr(sspm_cli, name)
        assert value.__doc__ and value.__module__.startswith("sspm_cli"), name
