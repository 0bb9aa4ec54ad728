"""Run the bundled studies through the CLI and keep what they print and write, to compare two revisions.

    python benchmarks/snapshot_outputs.py save /tmp/before      # on the old revision
    python benchmarks/snapshot_outputs.py save /tmp/after       # on the new one
    python benchmarks/snapshot_outputs.py compare /tmp/before /tmp/after

Each run's ``--json`` object (times removed, its output folder written as ``OUT``), its table output
(times written as ``T s``) and the bytes of every text file it wrote are kept; ``compare`` lists every
difference.  A refactoring that changes no behaviour shows none.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

#: name -> the arguments of one ``sspm`` command (its ``--out`` and ``--json`` are added).
RUNS = {
    "optimize-case_a": ["optimize", "case_a"],
    "optimize-case_a-free": ["optimize", "case_a", "--set", "optimize.h=free"],
    "optimize-case_b": ["optimize", "case_b"],
    "optimize-case_b-free": ["optimize", "case_b", "--set", "optimize.h=free"],
    "optimize-simona": ["optimize", "simona"],
    "optimize-simona-free": ["optimize", "simona", "--set", "optimize.h=free"],
    "optimize-case_a-p90": ["optimize", "case_a", "--set", "optimize.objective=weights_p90",
                            "--set", "tolerance.weights={distribution: uniform, range: [0, 1]}"],
    "optimize-case_b-10-struts": ["optimize", "case_b", "--set", "struts=10", "--set", "optimize.h=free"],
    "evaluate-case_a": ["evaluate", "case_a"],
    "evaluate-case_b": ["evaluate", "case_b"],
    "evaluate-simona": ["evaluate", "simona"],
    "map-n-h": ["map", "case_a", "--params", "n,h", "--resolution", "101"],
    "map-alpha-beta-parts": ["map", "case_b", "--params", "alpha,beta", "--resolution", "41", "--parts"],
    "map-pose": ["map", "case_a", "--params", "x,z", "--resolution", "21"],
    "tolerance": ["tolerance", "case_a", "--samples", "500"],
    "sweep": ["sweep", "case_a", "--param", "geometry.n=0.5:1:4", "--param", "geometry.h=-0.3:0:3",
              "--specs", "--workers", "0"],
    "simulate": ["simulate", "case_a"],
    "export": ["export", "case_a"],
}

TIME = re.compile(r"\b\d+(\.\d+)? s\b")
RATE = re.compile(r"[\d,.]+ designs/s")
#: Table rules and padding whose width follows a time or a rate printed elsewhere in the table.
PADDING = re.compile(r"[ ─━]+")


def _timing(key: str) -> bool:
    return "second" in key or key in ("elapsed",)


def _scrub(value, out: str):
    if isinstance(value, dict):
        return {k: ("T" if _timing(k) else _scrub(v, out)) for k, v in value.items()}
    if isinstance(value, list):
        return [_scrub(v, out) for v in value]
    if isinstance(value, str):
        return value.replace(out, "OUT")
    return value


def _run(name: str, args: list[str], keep: Path) -> None:
    # the sspm of this checkout, whatever is installed
    env = dict(os.environ, COLUMNS="120", NO_COLOR="1", TERM="dumb", PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    record: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        for form in ("json", "table"):
            out = str(Path(tmp) / form)
            extra = ["--json"] if form == "json" else []
            done = subprocess.run([sys.executable, "-m", "sspm_cli", *args, "--out", out, *extra], capture_output=True, text=True, env=env,
                                  cwd=tmp)
            record[f"{form}_exit"] = done.returncode
            if form == "json":
                try:
                    record["json"] = _scrub(json.loads(done.stdout), out)
                except json.JSONDecodeError:
                    record["json_stdout"] = done.stdout
                record["stderr"] = TIME.sub("T s", done.stderr.replace(out, "OUT"))
                files = {}
                for path in sorted(Path(out).rglob("*")) if Path(out).exists() else []:
                    if path.is_file():
                        data = path.read_bytes()
                        key = str(path.relative_to(out))
                        if path.suffix in (".yaml", ".csv", ".txt", ".md"):
                            files[key] = TIME.sub("T s", data.decode().replace(out, "OUT"))
                        elif path.suffix == ".json":
                            files[key] = _scrub(json.loads(data), out)
                        else:
                            files[key] = "sha256:" + hashlib.sha256(data).hexdigest()[:16]
                record["files"] = files
            else:
                record["table"] = TIME.sub("T s", done.stdout.replace(out, "OUT"))
    (keep / f"{name}.json").write_text(json.dumps(record, indent=1, sort_keys=True))
    print(f"{name}: exit {record['json_exit']}/{record['table_exit']}", file=sys.stderr)


def save(folder: str) -> None:
    keep = Path(folder)
    keep.mkdir(parents=True, exist_ok=True)
    with ThreadPoolExecutor(2) as pool:
        list(pool.map(lambda item: _run(item[0], item[1], keep), RUNS.items()))


def _diff(a, b, where: str, out: list) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if key not in a or key not in b:
                out.append(f"{where}.{key}: only in {'after' if key not in a else 'before'}")
            else:
                _diff(a[key], b[key], f"{where}.{key}", out)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for k, (x, y) in enumerate(zip(a, b)):
            _diff(x, y, f"{where}[{k}]", out)
    elif a != b:
        out.append(f"{where}: {str(a)[:200]!r} -> {str(b)[:200]!r}")


def _normal(record: dict) -> dict:
    """A saved record with times, rates and the table padding they widen made neutral."""
    record = _scrub(record, "OUT")
    for key in ("table", "stderr"):
        if isinstance(record.get(key), str):
            record[key] = PADDING.sub(" ", RATE.sub("R designs/s", record[key])).splitlines()
    return record


def compare(before: str, after: str) -> int:
    differences: list[str] = []
    for path in sorted(Path(before).glob("*.json")):
        other = Path(after) / path.name
        if not other.exists():
            differences.append(f"{path.stem}: missing after")
            continue
        _diff(_normal(json.loads(path.read_text())), _normal(json.loads(other.read_text())), path.stem, differences)
    print("\n".join(differences) or "no differences")
    return 1 if differences else 0


if __name__ == "__main__":
    if sys.argv[1:2] == ["save"]:
        save(sys.argv[2])
    elif sys.argv[1:2] == ["compare"]:
        sys.exit(compare(sys.argv[2], sys.argv[3]))
    else:
        sys.exit(__doc__)
