"""The bad-input catalogue, for every command, through the real entry point: exit code 2, one line on
stderr naming the problem, no traceback, nothing written."""

import pytest

from sspm_cli.config.load import bundled_configs
from helpers import QUICK_OPTIMIZE

CASE_A = bundled_configs()["case_a"].read_text()

#: How each command is called on a config (the config takes the place of {config}).
COMMANDS = {
    "evaluate": ["evaluate", "{config}"],
    "map": ["map", "--config", "{config}", "--params", "n,h", "--resolution", "11"],
    "tolerance": ["tolerance", "{config}", "--samples", "50"],
    "simulate": ["simulate", "{config}", "--duration", "0.1"],
    "export": ["export", "{config}"],
    "optimize": ["optimize", "{config}", *QUICK_OPTIMIZE],
    "sweep": ["sweep", "{config}", "--param", "geometry.n=0.5:1:3", "--workers", "0"],
}


def _call(command, config):
    return [arg.replace("{config}", config) for arg in COMMANDS[command]]


def _assert_bad_input(result, *words, folder=None):
    assert result.returncode == 2, (result.returncode, result.stdout[-500:], result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for word in words:
        assert word in lines[0], lines[0]
    if folder is not None:
        assert not (folder / "sspm-out").exists()


BAD_CONFIGS = {
    "yaml syntax": ("limb: [UCU\n", ["line"]),
    "misspelt key": (CASE_A.replace("  beta:", "  betta:"), ["geometry.betta", "did you mean 'beta'"]),
    "missing key": (CASE_A.replace("limb: UCU", "# limb"), ["limb", "missing"]),
    "wrong type": (CASE_A.replace("struts: 6", "struts: six"), ["struts", "integer"]),
    "nan": (CASE_A.replace("mass: 295.54", "mass: .nan"), ["payload.mass", "finite"]),
    "odd struts": (CASE_A.replace("struts: 6", "struts: 9"), ["struts", "even"]),
    "p < 3": (CASE_A.replace("struts: 6", "struts: 4"), ["struts", ">= 6"]),
    "no real H": (CASE_A.replace("L: 1.83", "L: 0.3"), ["geometry.L", "chord"]),
    "inertia": (CASE_A.replace("[36.7075, 40.0476, 67.1330]", "[10, 10, 30]"), ["payload.inertia", "triangle"]),
    "ties": (CASE_A.replace("limb: UCU", "limb: UPS").replace("[1, 1, 1, 1, 1]", "[1, 1, 1, 2, 1]"),
             ["damping.weights", "w3 = w4 = w5"]),
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("problem", sorted(BAD_CONFIGS))
def test_bad_config_for_every_command(sspm, tmp_path, command, problem):
    text, words = BAD_CONFIGS[problem]
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    before = path.read_text()
    result = sspm(*_call(command, str(path)), cwd=tmp_path)
    _assert_bad_input(result, "bad.yaml", *words, folder=tmp_path)
    assert path.read_text() == before


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_missing_config_for_every_command(sspm, tmp_path, command):
    result = sspm(*_call(command, "nowhere.yaml"), cwd=tmp_path)
    _assert_bad_input(result, "nowhere.yaml", "bundled", folder=tmp_path)


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_config_that_is_a_folder(sspm, tmp_path, command):
    (tmp_path / "folder.yaml").mkdir()
    result = sspm(*_call(command, "folder.yaml"), cwd=tmp_path)
    _assert_bad_input(result, "folder", folder=tmp_path)


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_out_that_cannot_be_written(sspm, tmp_path, command):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    result = sspm(*_call(command, "case_a"), "--out", str(blocker / "results"), cwd=tmp_path)
    _assert_bad_input(result, "--out", folder=tmp_path)
    assert blocker.read_text() == "x"


COMMAND_OPTIONS = [
    (["map", "--params", "n,h", "--resolution", "0"], ["--resolution"]),
    (["map", "--params", "n,h", "--resolution", "20x0"], ["--resolution"]),
    (["map", "--params", "n,h", "--resolution", "100000"], ["--resolution", "points"]),
    (["map", "--params", "n,h", "--range", "n=1:0.5"], ["n"]),
    (["map", "--params", "n,h", "--range", "n=abc"], ["--range"]),
    (["map", "--params", "n,n"], ["--params"]),
    (["map", "--params", "n,q"], ["q"]),            # x is a pose coordinate now; q is nothing
    (["map", "--params", "x,y", "--parts"], ["--parts"]),
    (["evaluate", "--pose", "x=1e3"], ["--pose", "max stroke"]),
    (["map", "--params", "H,h"], ["H", "--set"]),
    (["map", "--params", "n"], ["--params n", "give two"]),
    (["map", "--params", "n,h", "--resolution", "11", "--threshold", "95"], ["--threshold 95"]),
    (["map", "--params", "x,zz", "--threshold", "95"], ["--params", "zz"]),   # the study's check comes first
    (["tolerance", "--samples", "0"], ["--samples"]),
    (["tolerance", "--samples", "-5"], ["--samples"]),
    (["tolerance", "--samples", "1e12"], ["--samples"]),
    (["tolerance", "--weight-range", "1:0"], ["--weight-range"]),
    (["tolerance", "--weights", "loguniform", "--weight-range", "0:1"], ["--weight-range"]),
    (["simulate", "case_a", "--mode", "7"], ["--mode"]),
    (["simulate", "case_a", "--duration", "0"], ["--duration"]),
    (["simulate", "case_a", "--duration", "-1"], ["--duration"]),
    (["simulate", "case_a", "--set", "legs.stiffness=null"], ["legs.stiffness"]),
    (["export", "case_b"], ["legs.stiffness"]),
    (["init", "case_a", "--out", "/proc/no_such_place"], ["--out"]),
]


@pytest.mark.parametrize("args, words", COMMAND_OPTIONS, ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_bad_options(sspm, tmp_path, args, words):
    result = sspm(*args, cwd=tmp_path)
    _assert_bad_input(result, *words, folder=tmp_path)


# ---------------------------------------------------------------------------------------------
# hostile inputs (issue 12): each call bounded in time and memory (tests/conftest.py)

def _bomb(levels: int, width: int) -> str:
    """A "billion laughs" file: ``levels`` of ``width`` aliases each, under ``name``."""
    lines = ['a0: &a0 "lol"']
    lines += [f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * width)}]" for k in range(1, levels + 1)]
    return "\n".join(lines) + f"\nname: *a{levels}\n" + CASE_A.replace("name: Case A\n", "")


#: Inputs that used to take gigabytes or minutes: run in a process with a limited address space.
HOSTILE_FILES = {
    "alias bomb 9x9": (_bomb(9, 9), ["aliases", "100,000"]),
    "alias bomb depth 7": (_bomb(7, 9), ["aliases"]),
    "huge file": (CASE_A.replace("[1, 1, 1, 1, 1]", "[" + ", ".join(["1"] * 400_000) + "]"), ["1,000,000 bytes"]),
    "deep nesting": ("name: " + "[" * 50_000 + "]" * 50_000 + "\n", ["nested"]),
    "recursive alias": ("name: &a [*a]\n", ["recursive"]),
    "5000-digit integer": (CASE_A.replace("struts: 6", "struts: " + "7" * 5000), ["4300 digits"]),
    "struts 1e400": (CASE_A.replace("struts: 6", "struts: 1" + "0" * 400), ["struts", "64"]),
}


@pytest.mark.parametrize("problem", sorted(HOSTILE_FILES))
def test_hostile_config_files(bounded_process, tmp_path, problem):
    text, words = HOSTILE_FILES[problem]
    path = tmp_path / "hostile.yaml"
    path.write_text(text)
    result = bounded_process("evaluate", path, cwd=tmp_path, seconds=30)
    _assert_bad_input(result, "hostile.yaml", *words, folder=tmp_path)
    assert len(result.stderr) < 400  # never echoes the input at length


def test_a_process_over_its_time_limit_fails_the_test(bounded_process, tmp_path):
    """The time limit the hostile inputs run under is real (the process is killed, the test fails)."""
    with pytest.raises(pytest.fail.Exception, match="took more than 0.2 s"):
        bounded_process("tolerance", "--samples", "3000000", "--out", tmp_path / "slow", seconds=0.2)


@pytest.mark.parametrize("command", ["evaluate", "optimize", "map", "tolerance"])
def test_too_many_struts_is_refused_at_once(bounded_process, tmp_path, command):
    """2000 struts took 21 GB in evaluate; the bound (2p <= 64) refuses it before any computing."""
    result = bounded_process(*_call(command, "case_a"), "--set", "struts=2000", "--set", "geometry.alpha=0.001",
                             "--set", "geometry.beta=0.0005", cwd=tmp_path, seconds=30)
    _assert_bad_input(result, "struts", "at most 64", folder=tmp_path)


@pytest.mark.parametrize("kind", ["device", "fifo"])
def test_config_that_is_not_a_regular_file(bounded_process, tmp_path, kind):
    path = "/dev/zero" if kind == "device" else tmp_path / "pipe.yaml"
    if kind == "fifo":
        import os
        os.mkfifo(path)
    result = bounded_process("evaluate", path, cwd=tmp_path, seconds=30)
    _assert_bad_input(result, "not a regular file", folder=tmp_path)


_LATIN_1 = CASE_A.replace("Case A", "Caf\xe9").encode("latin-1")
ENCODINGS = {
    "latin-1": (_LATIN_1, ["UTF-8", f"byte {_LATIN_1.index(0xe9)} is 0xe9"]),
    "utf-16": (CASE_A.encode("utf-16"), ["UTF-16", "byte 0"]),
    "binary": (bytes(range(256)) * 4, ["UTF-8", "byte 128"]),
}


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_non_utf8_config(bounded_sspm, tmp_path, command, encoding):
    data, words = ENCODINGS[encoding]
    (tmp_path / "coded.yaml").write_bytes(data)
    result = bounded_sspm(*_call(command, str(tmp_path / "coded.yaml")), cwd=tmp_path)
    _assert_bad_input(result, "coded.yaml", *words, folder=tmp_path)


DUPLICATES = {
    "struts": (CASE_A.replace("struts: 6", "struts: 6\nstruts: 8"), ["'struts' given twice", "lines 4 and 5"]),
    "geometry": (CASE_A + "geometry:\n  r_b: 1\n", ["'geometry' given twice", "lines 5 and"]),
    "nested": (CASE_A.replace("  h: -0.16", "  h: -0.16\n  h: 0.2"), ["'h' given twice"]),
}


@pytest.mark.parametrize("key", sorted(DUPLICATES))
def test_duplicate_keys(bounded_sspm, tmp_path, key):
    text, words = DUPLICATES[key]
    (tmp_path / "twice.yaml").write_text(text)
    _assert_bad_input(bounded_sspm("evaluate", tmp_path / "twice.yaml", cwd=tmp_path), *words, folder=tmp_path)


#: Values that pass the type checks but made a command crash or print nan.
EXTREMES = [
    (["evaluate", "--set", "damping.weights=[1e200, 1, 1, 1, 1]"], ["damping.weights", "w1"]),
    (["evaluate", "--set", "damping.weights=[1e11, 1e-3, 1, 1, 1]"], ["damping.weights", "w2"]),
    (["evaluate", "--set", "legs.stiffness=1e308"], ["legs.stiffness"]),
    (["evaluate", "--set", "payload.mass=1e30"], ["payload.mass"]),
    (["evaluate", "--set", "payload.mass=1e-15"], ["payload.mass"]),
    (["evaluate", "--set", "payload.mass=1e9", "--set", "payload.inertia=[1e-9, 1e-9, 1e-9]"],
     ["payload.inertia", "radius of gyration"]),
    (["evaluate", "--set", "legs.stiffness=5e-324"], ["legs.stiffness"]),
    (["evaluate", "--set", "payload.inertia=[1e20, 1e20, 1e20]"], ["payload.inertia"]),
    (["evaluate", "--set", "geometry.h=1e8"], ["geometry.h"]),
    (["evaluate", "--set", "geometry.r_b=1e-8"], ["geometry"]),
    (["evaluate", "--set", "geometry.alpha=1.04719754", "--set", "geometry.beta=0"], ["geometry.alpha", "pi/p"]),
    (["evaluate", "--set", "struts=66"], ["struts", "64"]),
    (["evaluate", "--set", "struts=" + "9" * 5000], ["--set struts", "4300 digits"]),
    (["evaluate", "--set", "name=" + "[" * 50_000], ["--set name"]),
    (["map", "--params", "n,h", "--range", "h=-1e308:1e308"], ["--range h", "10000"]),
    (["map", "--params", "n,h", "--range", "n=1e-3:1e6"], ["--range n"]),
    (["evaluate", ""], ["empty"]),
    (["evaluate", "--out", ""], ["--out", "empty"]),
    (["init", "x" * 300], ["File name too long"]),
    (["optimize", "--set", "struts=200"], ["struts"]),
]


@pytest.mark.parametrize("args, words", EXTREMES, ids=lambda v: " ".join(v)[:60] if isinstance(v, list) else None)
def test_extreme_values(bounded_sspm, tmp_path, args, words):
    _assert_bad_input(bounded_sspm(*args, cwd=tmp_path), *words, folder=tmp_path)
    assert not any(tmp_path.iterdir())


COMMAND_LINE_ERRORS = [
    (["evaluate", "--bogus"], ["No such option: --bogus", "sspm evaluate --help"]),
    (["evaluate", "case_a", "case_b"], ["unexpected extra argument"]),
    (["map"], ["Missing option '--params'", "sspm map --help"]),
    (["nope"], ["No such command 'nope'"]),
    (["evaluate", "--normalization", "x"], ["--normalization"]),
    (["tolerance", "--seed", "abc"], ["--seed"]),
]


@pytest.mark.parametrize("args, words", COMMAND_LINE_ERRORS, ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_command_line_errors_are_one_line(bounded_sspm, tmp_path, args, words):
    _assert_bad_input(bounded_sspm(*args, cwd=tmp_path), *words, folder=tmp_path)


NAMES = ["Rig [/]", "Rig [v2]", "[bold]Rig[/bold]", "Rig :smile: :b:", "Rig $x$ $\\frac$", "Rig\x1b[31mRED\x07"]


@pytest.mark.parametrize("name", NAMES)
def test_names_are_shown_literally(bounded_sspm, tmp_path, name):
    """A config's name is never markup, an emoji code or terminal control (tables, messages, figures)."""
    import json as json_module

    shown = name.replace("\x1b", "\\x1b").replace("\x07", "\\x07")
    value = json_module.dumps(name)
    result = bounded_sspm("evaluate", "--set", f"name={value}", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert shown in result.stdout and "\x1b" not in result.stdout
    result = bounded_sspm("map", "--set", f"name={value}", "--params", "n,h", "--resolution", "11",
                          "--out", tmp_path / "map", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert shown in result.stdout and "\x1b" not in result.stdout + result.stderr
    assert (tmp_path / "map" / "map.png").stat().st_size > 0


def test_messages_show_user_text_literally(bounded_sspm, tmp_path):
    result = bounded_sspm("map", "--params", "n,h", "--range", "n=a:b:", cwd=tmp_path)
    _assert_bad_input(result, "--range n=a:b:", folder=tmp_path)


# ---------------------------------------------------------------------------------------------
# outputs never replace the input config; a bundled name is never a folder

SUMMARIES = {
    "evaluate": ["evaluate", "{config}", "--out", "{out}"],
    "map": ["map", "{config}", "--params", "n,h", "--resolution", "11", "--out", "{out}"],
    "tolerance": ["tolerance", "{config}", "--samples", "20", "--out", "{out}"],
    "simulate": ["simulate", "{config}", "--duration", "0.05", "--out", "{out}"],
    "export": ["export", "{config}", "--out", "{out}"],
    "optimize": ["optimize", "{config}", *QUICK_OPTIMIZE, "--set", "specs={}", "--out", "{out}"],
}
#: The file of each command that a config copied into the output folder could be named.
CLASHES = {"evaluate": "evaluate.json", "map": "map.json", "tolerance": "tolerance.json",
           "simulate": "simulate.json", "export": "controller.json", "optimize": "optimize.json"}


@pytest.mark.parametrize("link", [False, True], ids=["copy", "symlink"])
@pytest.mark.parametrize("command", sorted(SUMMARIES))
def test_outputs_never_replace_the_config(bounded_sspm, tmp_path, command, link):
    out = tmp_path / "own"
    out.mkdir()
    original = tmp_path / "rig.yaml"
    original.write_text(CASE_A)
    config = out / CLASHES[command]
    if link:
        config.symlink_to(original)
    else:
        config.write_text(CASE_A)
    args = [a.replace("{config}", str(config)).replace("{out}", str(out)) for a in SUMMARIES[command]]
    result = bounded_sspm(*args, cwd=tmp_path)
    assert result.returncode in (0, 3), result.stderr
    assert config.read_text() == CASE_A and original.read_text() == CASE_A
    assert config.is_symlink() == link
    beside = out / f"{config.stem}_{CLASHES[command]}"
    assert beside.exists() and "never writes over" in result.stderr and str(beside) in result.stderr


def test_optimised_yaml_symlink_to_the_config(bounded_sspm, tmp_path):
    original = tmp_path / "rig.yaml"
    original.write_text(CASE_A)
    out = tmp_path / "run"
    out.mkdir()
    (out / "optimised.yaml").symlink_to(original)
    result = bounded_sspm(*[a.replace("{config}", str(original)).replace("{out}", str(out))
                            for a in SUMMARIES["optimize"]], cwd=tmp_path)
    assert result.returncode in (0, 3), result.stderr
    assert original.read_text() == CASE_A and (out / "optimised.yaml").is_symlink()
    assert (out / "rig_optimised.yaml").exists()


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_bundled_name_beside_a_folder_of_that_name(bounded_sspm, tmp_path, command):
    (tmp_path / "case_a").mkdir()
    result = bounded_sspm(*_call(command, "case_a"), cwd=tmp_path)
    assert result.returncode in (0, 3), result.stderr


def test_optimize_into_a_folder_named_like_the_config(bounded_sspm, tmp_path):
    """The config is resolved once, at the start: creating --out case_a does not make it a folder config."""
    result = bounded_sspm("optimize", "case_a", *QUICK_OPTIMIZE, "--set", "specs={}",
                          "--out", "case_a", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "case_a" / "optimize.json").exists()


# ---------------------------------------------------------------------------------------------
# writing fails part-way: exit 4, one line, the folder as it was

def test_a_folder_in_the_way_of_a_file(bounded_sspm, tmp_path):
    (tmp_path / "out" / "evaluate.json").mkdir(parents=True)
    result = bounded_sspm("evaluate", "--out", tmp_path / "out", cwd=tmp_path)
    assert result.returncode == 4, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "is a folder" in result.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["evaluate.json"]


def test_disk_full_leaves_the_previous_run(bounded_sspm, bounded_process, tmp_path):
    out = tmp_path / "out"
    assert bounded_sspm("map", "--params", "n,h", "--resolution", "11", "--out", out, cwd=tmp_path).returncode == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    # a file system that is full after 64 kB: the 301 x 301 grid does not fit
    result = bounded_process("map", "--params", "n,h", "--resolution", "301", "--out", out, cwd=tmp_path,
                             file_bytes=65_536)
    assert result.returncode == 4, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr
    assert "nothing was changed" in result.stderr
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


SWEEP_NAMES = ["sweep.json", "sweep-manifest.json", "pareto.csv", "pareto.png", "sweep.parquet"]


@pytest.mark.parametrize("name", SWEEP_NAMES)
def test_sweep_never_replaces_the_config(bounded_sspm, tmp_path, name):
    """Issue 27: ``sspm sweep d/sweep.json --out d`` wrote its summary over the config; every file a sweep
    writes (the manifest, the Parquet folder, the Pareto CSV and PNG, the summary) goes beside it instead."""
    out = tmp_path / "d"
    out.mkdir()
    config = out / name
    config.write_text(CASE_A)
    args = ["sweep", config, "--param", "geometry.n=0.5:1:3", "--workers", "0", "--pareto", "theta,delta",
            "--out", out]
    for _ in range(2):  # and again: the resumed run finds its own manifest beside the config
        result = bounded_sspm(*args, cwd=tmp_path)
        assert result.returncode == 0, result.stderr
        assert config.read_text() == CASE_A
        beside = out / f"{config.stem}_{name}"
        assert beside.exists() and "never writes over" in result.stderr and str(beside) in result.stderr
    assert {p.name for p in out.iterdir()} == {name, *(n for n in SWEEP_NAMES if n != name), beside.name}


def test_sweep_with_no_room_to_write(bounded_process, tmp_path):
    """A file size limit below the manifest's size (as a full disk): exit 4, one line, no traceback, no folder left half-made."""
    result = bounded_process("sweep", "case_a", "--param", "geometry.n=0.5:1:3", "--workers", "0", "--out",
                             tmp_path / "fs", cwd=tmp_path, file_bytes=1500)  # the streams are files too
    assert result.returncode == 4, result.stderr
    lines = result.stderr.strip().splitlines()
    assert "Traceback" not in result.stderr and "could not write" in lines[-1] and "nothing was changed" in lines[-1]
    assert not any((tmp_path / "fs").iterdir())


SWEEP = ["sweep", "case_a", "--param", "geometry.n=0.5:1:3"]


@pytest.mark.parametrize("address, words", [
    ("", ["--scheduler ''", "HOST:PORT"]), ("nothing", ["HOST:PORT"]), ("inproc://x", ["inproc://", "tcp://"]),
    ("notanaddress:xyz", ["port"]), ("tcp://host:99999", ["port 1-65535"]), ("tcp://127.0.0.1:1", ["cannot connect"]),
])
def test_sweep_scheduler_addresses(bounded_sspm, tmp_path, address, words):
    _assert_bad_input(bounded_sspm(*SWEEP, "--scheduler", address, cwd=tmp_path), "--scheduler", *words,
                      folder=tmp_path)


def _listener(greeting: bytes | None):
    """A TCP server on a free port that accepts connections and sends ``greeting`` (None: stays silent,
    as an HTTP dashboard does until it is sent a request): ``(port, close)``."""
    import socket
    import threading

    server = socket.create_server(("127.0.0.1", 0))
    accepted = []

    def serve():
        while True:
            try:
                connection, _ = server.accept()
            except OSError:
                return
            accepted.append(connection)
            if greeting is not None:
                connection.sendall(greeting)

    threading.Thread(target=serve, daemon=True).start()

    def close():
        server.close()
        for connection in accepted:
            connection.close()

    return server.getsockname()[1], close


@pytest.mark.parametrize("greeting, words", [(None, ["no Dask handshake within 0.5 s"]),
                                             (b"SSH-2.0-OpenSSH_9.0\r\n", ["another protocol"]),
                                             (b"\xff" * 8, ["another protocol"])])
def test_sweep_scheduler_that_is_not_dask(bounded_sspm, tmp_path, monkeypatch, greeting, words):
    """Issue 27: a Dask dashboard's port hung for 10 minutes, a banner gave "Unable to allocate 3.07 EiB":
    the handshake is bounded and anything but Dask is one line (the bound shortened here to 0.5 s)."""
    from sspm_cli.studies import sweep_dask

    monkeypatch.setattr(sweep_dask, "HANDSHAKE_SECONDS", 0.5)
    port, close = _listener(greeting)
    try:
        result = bounded_sspm(*SWEEP, "--scheduler", f"tcp://127.0.0.1:{port}", "--out", tmp_path / "s",
                              cwd=tmp_path, seconds=20)
    finally:
        close()
    _assert_bad_input(result, f"--scheduler tcp://127.0.0.1:{port}", *words)
    assert not (tmp_path / "s").exists()


def test_sweep_duplicate_pareto_objectives(bounded_sspm, tmp_path):
    _assert_bad_input(bounded_sspm(*SWEEP, "--pareto", "theta,theta", cwd=tmp_path), "--pareto", "theta",
                      "twice", folder=tmp_path)


#: Issue 27's tracebacks, one line each now (and the classes they stand for).
ROUND_TWO = [
    *[(["evaluate", "--set", f"name=a{c}b"], ["--set name", f"U+{ord(c):04X}"])
      for c in ("\x1b", "\x00", "\x07", "\x7f", "\x0b", "\ufffe")],
    (["evaluate", "--set", "limits.stroke=1" + "0" * 400], ["limits.stroke", "(401 characters)"]),
    (["evaluate", "--set", "limits.stroke=[1, 1" + "0" * 400 + "]"], ["limits.stroke"]),
    (["evaluate", "--set", "payload.mass=1" + "0" * 400], ["payload.mass"]),
    (["evaluate", "--set", "limits.characteristic_length=1e-300"], ["limits.characteristic_length", "0.000001"]),
    (["evaluate", "--set", "limits.characteristic_length=1e300"], ["limits.characteristic_length"]),
    (["optimize", "--set", "limits.characteristic_length=1e-300"], ["limits.characteristic_length"]),
    (["evaluate", "--set", "payload.inertia.²=1"], ["payload.inertia.²", "index 0 to 2"]),
    (["evaluate", "--set", "payload.inertia.٣=1"], ["index 0 to 2"]),
    (["evaluate", "x" * 5000], ["File name too long", "(5,000 characters)"]),
    (["evaluate", "/proc/self/environ"], ["/proc/self/environ", "U+0000"]),
    (["evaluate", "--set", "geometry={r_b: 1.2, r_a: 0.56, alpha: 0.2343, beta: 0.1886, h: -0.16, h: 3.0, "
                           "constraint: fixed_L, L: 1.83}"], ["'h' given twice on line 1"]),
    (["evaluate", "--set", "payload.mass=1:30"], ["payload.mass", "number", "'1:30'"]),
    (["evaluate", "--set", "struts=0b110"], ["struts", "integer"]),
    (["evaluate", "--pose", "x=1e300"], ["--pose", "max stroke"]),
    (["evaluate", "--pose", "x=1e300,rz=1e300"], ["--pose"]),
]


@pytest.mark.parametrize("args, words", ROUND_TWO, ids=lambda v: ascii(" ".join(v))[:60] if isinstance(v, list) else None)
def test_round_two_inputs_are_one_line(bounded_sspm, tmp_path, args, words):
    result = bounded_sspm(*args, cwd=tmp_path)
    _assert_bad_input(result, *words, folder=tmp_path)   # one line: no RuntimeWarning before it either
    assert len(result.stderr) < 600


@pytest.mark.parametrize("character", ["\x1b", "\x00", "\x07", "\x7f", "\x0b", "\ufffe"])
def test_non_printable_characters_in_a_file_even_in_a_comment(bounded_sspm, tmp_path, character):
    path = tmp_path / "odd.yaml"
    path.write_text(CASE_A.replace("# UCU", f"# U{character}CU", 1))
    assert character in path.read_text()
    _assert_bad_input(bounded_sspm("evaluate", path, cwd=tmp_path), "odd.yaml", f"U+{ord(character):04X}",
                      folder=tmp_path)


def test_duplicate_keys_in_a_flow_mapping_of_a_file(bounded_sspm, tmp_path):
    path = tmp_path / "flow.yaml"
    flow = "legs: {stiffness: 2.0e6, stiffness: 1.0e3}"
    path.write_text(CASE_A.replace("legs:\n  stiffness: 2.0e6", flow))
    assert flow in path.read_text()
    _assert_bad_input(bounded_sspm("evaluate", path, cwd=tmp_path), "flow.yaml", "'stiffness' given twice on line 18",
                      folder=tmp_path)


@pytest.mark.parametrize("text, value", [("010", 10), ("0o10", 8), ("0x10", 16), ("1_0", 10), ("+12", 12)])
def test_integers_read_as_yaml_1_2(text, value):
    """YAML 1.2 integers: 010 is ten (YAML 1.1: the octal eight), 0o10 eight, 0x10 sixteen."""
    from sspm_cli.config.reading import parse_yaml

    assert parse_yaml(f"v: {text}", "t") == {"v": value}


@pytest.mark.parametrize("text", ["1:30", "-1:30:00", "0b101", "190:20:30.15"])
def test_yaml_1_1_sexagesimal_and_binary_are_text(text):
    """YAML 1.1 read 1:30 as ninety; YAML 1.2 (and sspm) reads it as text, which a number key then refuses."""
    from sspm_cli.config.reading import parse_yaml

    assert parse_yaml(f"v: {text}", "t") == {"v": text}
