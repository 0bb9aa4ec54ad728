"""Benchmark of the whole ``sspm map`` process against the same command of a reference revision.

The command (default: Case A, ``--params n,h --resolution 1001``, what issue 15 item 11 times) runs in
a new interpreter each time, alternately from this working tree and from the reference revision
(``git archive`` of ``--reference`` into a temporary folder, put first on ``sys.path``), so that other
processes' load weighs on both alike.  Each run's wall time and CPU time (user + sys of the child)
are printed side by side with the medians and the best of each, beside the interpreter's own
start-up; then where the time of this tree's command goes (imports, model, refinement, files; one
run in this process), and a check that both wrote the same files with the same grid.

``--reference`` is a git revision or a checkout's folder (``git worktree add --detach /tmp/map-base main``
then ``--reference /tmp/map-base``: today's code beside this tree's).

Run: python benchmarks/bench_map_command.py [--reference REV|FOLDER] [--repeats 5] [-- map arguments...]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: The last commit before the map command was sped up (issue 15, item 11).
REFERENCE = "9ed7117"
ARGS = ["map", "-q", "case_a", "--params", "n,h", "--resolution", "1001"]
#: The process as the ``sspm`` entry point runs it (``run`` where the tree has it: it skips Python's shutdown).
BOOT = ("import sys; sys.path.insert(0, sys.argv[1]); sys.argv = ['sspm', *sys.argv[2:]]; import sspm_cli.cli as cli; "
        "cli.run() if hasattr(cli, 'run') else sys.exit(cli.main())")


def reference_tree(revision: str, into: Path) -> Path:
    """The files of ``revision`` (its ``sspm_cli`` and ``configs``) under ``into``."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", revision, "sspm_cli", "configs"],
                             check=True, capture_output=True).stdout
    into.mkdir(parents=True)
    with tempfile.TemporaryFile() as handle:
        handle.write(archive)
        handle.seek(0)
        with tarfile.open(fileobj=handle) as tar:
            tar.extractall(into, filter="data")
    return into


def timed(command: list[str], cwd: Path) -> tuple[float, float]:
    """(wall, CPU) seconds of one child process: CPU is its user + sys time."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command, cwd=cwd, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def phases(args: list[str]) -> list[tuple[str, float, float]]:
    """Where this tree's command spends its time, in this process: (phase, wall, CPU)."""
    rows = []
    mark = [time.perf_counter(), time.process_time()]

    def done(name):
        wall, cpu = time.perf_counter(), time.process_time()
        rows.append((name, wall - mark[0], cpu - mark[1]))
        mark[:] = [wall, cpu]

    from sspm_cli.config.load import load_config  # noqa: E402  (timed: the imports are a phase)
    from sspm_cli.reports.map import map_report
    from sspm_cli.studies.maps import coupling_map
    from sspm_cli.render.output import RunFolder
    from sspm_cli.render.map_files import write_map_files
    done("imports: pydantic, the model, the map study")
    config = load_config("case_a")
    result = coupling_map(config, ("n", "h"), None, int(args[args.index("--resolution") + 1]))
    done(f"model only: {result.points:,} designs")
    import scipy.optimize  # noqa: F401
    done("import scipy.optimize (the refinement's SLSQP)")
    report = map_report(result, 10.0)
    done("refinement of the optimum")
    from sspm_cli.render import map_plot  # noqa: F401
    done("import matplotlib (the figure)")
    with tempfile.TemporaryDirectory() as folder:
        out = RunFolder(Path(folder) / "run", "map.json")
        with out:
            write_map_files(out, result, report, False, False)
    done("files: PNG, NPZ, JSON")
    return rows


def same_output(first: Path, second: Path) -> str:
    """What differs between two runs' folders (empty when the files and the grid are the same)."""
    names = sorted(p.name for p in first.iterdir()), sorted(p.name for p in second.iterdir())
    if names[0] != names[1]:
        return f"files differ: {names[0]} vs {names[1]}"
    a, b = np.load(first / "map-grid.npz"), np.load(second / "map-grid.npz")
    if sorted(a.files) != sorted(b.files):
        return f"NPZ keys differ: {sorted(a.files)} vs {sorted(b.files)}"
    for key in a.files:
        if a[key].dtype != b[key].dtype or not np.array_equal(a[key], b[key], equal_nan=a[key].dtype.kind == "f"):
            return f"NPZ {key} differs"
    best = [json.loads((folder / "map.json").read_text())["best"] for folder in (first, second)]
    return "" if best[0] == best[1] else f"refined optimum differs: {best[0]} vs {best[1]}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reference", default=REFERENCE,
                        help="the revision to compare with (git), or the folder of a checkout of it")
    parser.add_argument("--repeats", type=int, default=5, help="runs of each, alternating")
    parser.add_argument("args", nargs="*", help="the sspm command line (default: %(default)s)", default=ARGS)
    options = parser.parse_args()
    args = options.args
    load = os.getloadavg()
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        given = Path(options.reference)
        reference = (given.resolve() if (given / "sspm_cli").is_dir()
                     else reference_tree(options.reference, scratch / "reference"))
        trees = {"reference": reference, "this tree": ROOT}
        runs: dict[str, list[tuple[float, float]]] = {name: [] for name in trees}
        startup = [timed([sys.executable, "-c", "pass"], scratch) for _ in range(3)]
        for round_ in range(options.repeats):
            for name in (list(trees) if round_ % 2 == 0 else list(trees)[::-1]):
                folder = scratch / f"{name.replace(' ', '-')}-{round_}"
                runs[name].append(timed([sys.executable, "-c", BOOT, str(trees[name]), *args, "--out", str(folder)],
                                        scratch))
        difference = same_output(scratch / "reference-0", scratch / "this-tree-0")
        for folder in scratch.glob("*-[0-9]*"):
            shutil.rmtree(folder)
    after = os.getloadavg()

    print(f"sspm {' '.join(args)}: whole process, {options.repeats} runs each, alternating; "
          f"{os.cpu_count()} cores; load average before {', '.join(f'{v:.2f}' for v in load)}, "
          f"after {', '.join(f'{v:.2f}' for v in after)} (other processes share the cores)")
    print(f"interpreter start-up (python -c pass): {min(w for w, _ in startup):.3f} s wall")
    print(f"{'':>14} {'reference ' + options.reference:>34} {'this tree':>34}")
    print(f"{'run':>14} {'wall s':>16} {'CPU s':>17} {'wall s':>16} {'CPU s':>17}")
    for k in range(options.repeats):
        (rw, rc), (tw, tc) = runs["reference"][k], runs["this tree"][k]
        print(f"{k + 1:>14} {rw:16.3f} {rc:17.3f} {tw:16.3f} {tc:17.3f}")
    for label, pick in (("median", statistics.median), ("best", min)):
        (rw, rc), (tw, tc) = ((pick(w for w, _ in runs[n]), pick(c for _, c in runs[n])) for n in trees)
        print(f"{label:>14} {rw:16.3f} {rc:17.3f} {tw:16.3f} {tc:17.3f}   this / reference: wall {tw / rw:.2f}, "
              f"CPU {tc / rc:.2f}")
    print("same files, same grid and optimum: " + ("yes" if not difference else f"NO: {difference}"))
    print("this tree, where the time goes (one run in this process; imports are cold only on a first run):")
    for name, wall, cpu in phases(args):
        print(f"  {name:<52} wall {wall:6.3f} s  CPU {cpu:6.3f} s")


if __name__ == "__main__":
    main()
