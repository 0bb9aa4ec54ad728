"""sspm sweep: the rows against sspm evaluate, a real Dask LocalCluster against the in-process path (bit
for bit), the Pareto front against a brute-force dominance check, resuming, and bad input.

Needs the sweep extra (dask, distributed, pyarrow): skipped only when it is absent.
"""

from __future__ import annotations

import itertools
import json
import math
import sys

import numpy as np
import pytest

pytest.importorskip("dask")
pytest.importorskip("distributed")
pq = pytest.importorskip("pyarrow.parquet")

from typer.testing import CliRunner  # noqa: E402

from sspm_cli.cli import app  # noqa: E402
from sspm_cli.config.load import ConfigError, load_config  # noqa: E402
from sspm_cli.model.specs import AT_LEAST, QUANTITIES, QUANTITY  # noqa: E402
from sspm_cli.render.sweep_files import DATASET, SweepFolder, sweep_into  # noqa: E402
from sspm_cli.reports.evaluate import evaluate_report  # noqa: E402
from sspm_cli.studies import sweep_dask  # noqa: E402
from sspm_cli.studies.sweep import (SweepError, SweepKey, evaluate_chunk, non_dominated, objective,  # noqa: E402
                                    plan_sweep)

runner = CliRunner()


@pytest.fixture(scope="module")
def client():
    """A real dask.distributed LocalCluster on loopback: two single-threaded workers."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp://", host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as c:
        yield c


def read_columns(folder) -> dict:
    table = pq.read_table(folder / DATASET)
    return {name: table.column(name).to_numpy(zero_copy_only=False) for name in table.column_names}


def assert_bit_identical(a: dict, b: dict):
    assert list(a) == list(b)
    for name in a:
        x, y = a[name], b[name]
        if x.dtype.kind == "f":
            assert np.array_equal(x.view(np.int64), y.view(np.int64)), name  # NaNs too, bit for bit
        else:
            assert np.array_equal(x, y), name


def spec_plan(chunk_size=4):
    """Case A over n (some geometries invalid at high alpha), w2 and the strut count, with specs."""
    config = load_config("case_a")
    keys = [SweepKey("geometry.n", 0.35, 0.9, 3), SweepKey("geometry.alpha", 0.1, 0.95, 2),
            SweepKey("struts", 6, 8, 2), SweepKey("damping.weights.1", 0.5, 2.0, 2)]
    return plan_sweep(config, keys, chunk_size=chunk_size, specs=True)


# ---------------------------------------------------------------------------------------------
# the points

def test_grid_points_are_the_product_first_key_slowest():
    plan = plan_sweep(load_config("case_a"), [SweepKey("geometry.n", 0.2, 1.0, 3), SweepKey("geometry.h", -1, 1, 4),
                                              SweepKey("struts", 6, 10, 3)], chunk_size=5)
    expected = np.array(list(itertools.product(np.linspace(0.2, 1.0, 3), np.linspace(-1, 1, 4), [6, 8, 10])))
    assert plan.designs == 36 and plan.chunks == 8
    got = np.concatenate([plan.values(*plan.chunk_range(c)) for c in range(plan.chunks)])
    assert np.array_equal(got, expected)


def test_sobol_points_do_not_depend_on_the_chunking():
    from scipy.stats import qmc

    config = load_config("case_a")
    keys = [SweepKey("geometry.n", 0.3, 1.0), SweepKey("payload.mass", 100, 400)]
    small = plan_sweep(config, keys, samples=100, seed=7, chunk_size=7)
    got = np.concatenate([small.values(*small.chunk_range(c)) for c in range(small.chunks)])
    unit = qmc.Sobol(2, scramble=True, rng=np.random.default_rng(7)).random(128)[:100]  # the whole sequence
    assert np.array_equal(got, np.array([0.3, 100]) + unit * np.array([0.7, 300]))
    other = plan_sweep(config, keys, samples=100, seed=8, chunk_size=7)
    assert not np.array_equal(other.values(0, 100), got)


# ---------------------------------------------------------------------------------------------
# rows against sspm evaluate

def _evaluate_at(plan, rows, i):
    sets = [f"{key}={rows[key][i].item()!r}" for key in plan.names]
    return load_config("case_a", sets), sets


def test_rows_agree_with_evaluate_at_the_same_keys():
    plan = spec_plan(chunk_size=24)
    rows, _ = evaluate_chunk(plan.manifest(), 0)
    assert rows["valid"].any() and not rows["valid"].all()
    for i in range(plan.designs):
        try:
            config, sets = _evaluate_at(plan, rows, i)
        except ConfigError as exc:  # what sspm evaluate refuses is a row that says why
            assert not rows["valid"][i] and not rows["feasible"][i]
            assert rows["reason"][i] and rows["reason"][i] in str(exc)
            assert math.isnan(rows["theta_deg"][i])
            continue
        report = evaluate_report(config)
        assert rows["valid"][i], sets
        assert rows["theta_deg"][i] == pytest.approx(report["theta_deg"], rel=1e-12, abs=1e-12), sets
        assert rows["delta"][i] == pytest.approx(report["delta"], rel=1e-12, abs=1e-14), sets
        for q in QUANTITIES:
            entry = report["specs"][q.name]
            if entry["value"] is None:
                assert math.isnan(rows[q.name][i])
            else:
                assert rows[q.name][i] == pytest.approx(entry["value"], rel=1e-12, abs=1e-14), (q.name, sets)
            margin = rows[f"margin.{q.name}"][i]
            if entry["required"] is None:
                assert math.isnan(margin)
            else:  # the relative margin from evaluate's own value and requirement
                ratio = entry["value"] / entry["required"]
                expected = ratio - 1 if QUANTITY[q.name].sense == AT_LEAST else 1 - ratio
                assert margin == pytest.approx(expected, rel=1e-10, abs=1e-12)
        passed = report["specs_summary"]["passed"]
        assert bool(rows["feasible"][i]) == passed, sets
        if not passed:
            assert rows["reason"][i] == "fails " + ", ".join(report["specs_summary"]["failed"])


def test_config_data_of_a_design_is_the_base_with_the_keys_set():
    """Setting n drops r_a, setting H makes a fixed_L config fixed_H, list entries by index."""
    plan = plan_sweep(load_config("case_a"), [SweepKey("geometry.H", 1.2, 1.6, 2), SweepKey("payload.inertia.2", 60, 70, 2)])
    rows, _ = evaluate_chunk(plan.manifest(), 0)
    for i in range(4):
        config = load_config("case_a", [f"geometry.H={rows['geometry.H'][i].item()!r}",
                                        f"payload.inertia.2={rows['payload.inertia.2'][i].item()!r}"])
        assert config.geometry.constraint == "fixed_H"
        assert rows["theta_deg"][i] == pytest.approx(evaluate_report(config)["theta_deg"], rel=1e-12)


# ---------------------------------------------------------------------------------------------
# Dask against in-process

def test_local_cluster_gives_bit_identical_results(tmp_path, client):
    plan = spec_plan(chunk_size=4)  # 24 designs, 6 chunks over 2 workers
    objectives = [objective(plan, "theta"), objective(plan, "workspace_volume")]
    here, _ = sweep_into(tmp_path / "here", plan, objectives, client=None)
    there, _ = sweep_into(tmp_path / "there", plan, objectives, client=client)
    assert there["executor"].startswith("dask") and there["workers"] == 2
    assert here["chunks_run"] == there["chunks_run"] == plan.chunks
    assert_bit_identical(read_columns(tmp_path / "here"), read_columns(tmp_path / "there"))
    assert json.dumps(here["pareto"], default=str) == json.dumps(there["pareto"], default=str)
    assert (tmp_path / "there" / "pareto.png").stat().st_size > 0


def _worker_settings():
    import os

    import dask

    return ({name: os.environ.get(name) for name in ("MALLOC_TRIM_THRESHOLD_", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")},
            dask.config.get("distributed.worker.profile.enabled"))


def test_local_cluster_workers_keep_glibc_malloc_and_one_blas_thread():
    """sspm's own local cluster (a real worker process): Dask's default MALLOC_TRIM_THRESHOLD_=65536 (2.3x
    the CPU a design costs) is not set in its workers, the BLAS pools have one thread, the profiler is
    off, everything listens on 127.0.0.1, and a chunk gives the rows it gives in this process."""
    plan = plan_sweep(load_config("case_a"), [SweepKey("geometry.n", 0.3, 0.9, 3)], chunk_size=3)
    with sweep_dask.dask_client(workers=1) as remote:
        settings = remote.run(_worker_settings)
        rows, _ = remote.submit(evaluate_chunk, plan.manifest(), 0).result()
        addresses = [remote.scheduler.address, *settings]
    assert list(settings.values()) == [({"MALLOC_TRIM_THRESHOLD_": None, "OPENBLAS_NUM_THREADS": "1",
                                         "OMP_NUM_THREADS": "1"}, False)]
    assert all(address.startswith("tcp://127.0.0.1:") for address in addresses), addresses
    assert_bit_identical(rows, evaluate_chunk(plan.manifest(), 0)[0])


def test_chunk_size_changes_rows_only_at_round_off():
    """Chunks are a setting of the sweep; another chunking gives the same rows to round-off."""
    one = evaluate_chunk(spec_plan(chunk_size=24).manifest(), 0)[0]
    plan = spec_plan(chunk_size=5)
    parts = [evaluate_chunk(plan.manifest(), c)[0] for c in range(plan.chunks)]
    for name, values in one.items():
        joined = np.concatenate([p[name] for p in parts])
        if values.dtype.kind == "f":
            np.testing.assert_allclose(joined, values, rtol=1e-12, atol=1e-15, err_msg=name)
        else:
            assert np.array_equal(joined, values), name


# ---------------------------------------------------------------------------------------------
# Pareto

def brute_force_front(values: np.ndarray) -> set:
    """Rows (all objectives minimised, finite) that no other row dominates: the O(N^2) definition."""
    front = set()
    for i, v in enumerate(values):
        if not np.all(np.isfinite(v)):
            continue
        dominated = any(np.all(np.isfinite(u)) and np.all(u <= v) and np.any(u < v)
                        for j, u in enumerate(values) if j != i)
        if not dominated:
            front.add(i)
    return front


def test_non_dominated_against_brute_force():
    rng = np.random.default_rng(3)
    for m in (2, 3):
        values = rng.integers(0, 6, size=(150, m)).astype(float)  # many ties and equal rows
        values[rng.integers(0, 150, 10), rng.integers(0, m, 10)] = np.nan
        assert set(non_dominated(values).tolist()) == brute_force_front(values)


def test_pareto_of_a_sweep_against_brute_force(tmp_path):
    import pandas as pd

    plan = plan_sweep(load_config("case_a"), [SweepKey("geometry.n", 0.3, 1.0), SweepKey("geometry.h", -0.6, 0.3),
                                              SweepKey("geometry.beta", 0.0, 1.2)], samples=300, seed=1, chunk_size=64)
    objectives = [objective(plan, "theta"), objective(plan, "geometry.n", "max"), objective(plan, "delta", "max")]
    report, _ = sweep_into(tmp_path, plan, objectives)
    frame = pd.read_parquet(tmp_path / DATASET)  # what a data scientist opens
    assert len(frame) == 300 and list(frame["design"]) == list(range(300))
    assert (~frame["feasible"]).any()  # beta >= pi/3 is not a config: rows, not a crash
    feasible = frame[frame["feasible"]].reset_index(drop=True)
    values = np.column_stack([feasible["theta_deg"], -feasible["geometry.n"], -feasible["delta"]])
    expected = {int(feasible["design"][i]) for i in brute_force_front(values)}
    assert {row["design"] for row in report["pareto"]} == expected
    csv = pd.read_csv(tmp_path / "pareto.csv")
    assert set(csv["design"]) == expected and list(csv.columns) == list(frame.columns)


# ---------------------------------------------------------------------------------------------
# resuming

def test_resume_after_an_interrupted_run(tmp_path):
    plan = plan_sweep(load_config("case_a"), [SweepKey("geometry.n", 0.3, 1.0, 10), SweepKey("geometry.h", -0.5, 0.5, 9)],
                      chunk_size=16)
    assert plan.chunks == 6
    fresh, _ = sweep_into(tmp_path / "fresh", plan, [objective(plan, "theta"), objective(plan, "delta", "max")])
    folder = tmp_path / "resumed"
    partial, files = sweep_into(folder, plan, chunk_limit=2)  # stopped after two chunks
    assert not partial["complete"] and files == [] and partial["chunks_run"] == 2
    assert len(list((folder / DATASET).iterdir())) == 2
    (folder / DATASET / "chunk-000000.parquet").unlink()  # as if that chunk never finished
    report, _ = sweep_into(folder, plan, [objective(plan, "theta"), objective(plan, "delta", "max")])
    assert report["chunks_skipped"] == 1 and report["chunks_run"] == 5 and report["complete"]
    assert_bit_identical(read_columns(tmp_path / "fresh"), read_columns(folder))
    assert report["pareto"] == fresh["pareto"] or json.dumps(report["pareto"], default=str) == json.dumps(
        fresh["pareto"], default=str)
    again, _ = sweep_into(folder, plan)
    assert again["chunks_skipped"] == plan.chunks and again["chunks_run"] == 0


def _cli(*args):
    return runner.invoke(app, list(args))


def _one_line_error(result, *words):
    assert result.exit_code == 2, (result.exit_code, result.output)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    for word in words:
        assert word in lines[0], lines[0]


def test_cli_run_resume_and_a_different_sweep_refused(tmp_path):
    out = str(tmp_path / "run")
    args = ["sweep", "case_a", "--param", "geometry.n=0.3:1:6", "--param", "geometry.h=-0.5:0.5:4", "--workers", "0",
            "--chunk-size", "10", "--pareto", "theta,delta:max", "--out", out, "--json"]
    first = _cli(*args)
    assert first.exit_code == 0, first.output
    report = json.loads(first.stdout)
    assert report["chunks"] == 3 and report["chunks_skipped"] == 0 and report["designs"] == 24
    assert json.loads((tmp_path / "run" / "sweep.json").read_text())["pareto"] == report["pareto"]
    second = json.loads(_cli(*args).stdout)
    assert second["chunks_skipped"] == 3 and second["pareto"] == report["pareto"]
    different = [a.replace("geometry.h=-0.5:0.5:4", "geometry.h=-0.5:0.5:5") for a in args]
    _one_line_error(_cli(*different), "holds a different sweep", "keys")


def test_ctrl_c_keeps_finished_chunks(tmp_path, monkeypatch):
    calls = []

    def interrupted_after_two(manifest, chunk):
        if len(calls) == 2:
            raise KeyboardInterrupt
        calls.append(chunk)
        return evaluate_chunk(manifest, chunk)

    monkeypatch.setattr(sweep_dask, "evaluate_chunk", interrupted_after_two)
    out = tmp_path / "run"
    result = _cli("sweep", "--param", "geometry.n=0.3:1:30", "--workers", "0", "--chunk-size", "8", "--out", str(out))
    assert result.exit_code == 130 and "run the same command again" in result.stderr
    assert sorted(p.name for p in (out / DATASET).iterdir()) == ["chunk-000000.parquet", "chunk-000001.parquet"]
    assert not (out / "sweep.json").exists()


# ---------------------------------------------------------------------------------------------
# bad input

@pytest.mark.parametrize("args, words", [
    (["--param", "geometry.nn=0.3:1:5"], ["geometry.nn", "unknown key"]),
    (["--param", "geometry.constraint=0:1:3"], ["geometry.constraint", "not a numeric key"]),
    (["--param", "payload.inertia.5=1:2:3"], ["payload.inertia.5"]),
    (["--param", "geometry.n=0.3:1"], ["--param geometry.n=0.3:1", "KEY=LO:HI:N"]),
    (["--param", "geometry.n=1:0.3:5"], ["geometry.n", "lo < hi"]),
    (["--param", "geometry.n=0.3:1:1"], ["geometry.n", "N >= 2"]),
    (["--param", "struts=6:11:3"], ["struts", "whole"]),
    (["--param", "geometry.n=0.3:1:5", "--param", "geometry.n=0.2:1:5"], ["geometry.n", "twice"]),
    (["--param", "geometry.n=0.3:1:5", "--param", "geometry.r_a=0.2:1:5"], ["geometry.n", "geometry.r_a"]),
    (["--param", "geometry.n=0.3:1", "--samples", "1e2", "--param", "struts=6:8"], ["struts", "grid"]),
    (["--param", "geometry.n=0.3:1:5", "--pareto", "theta,workspace_volume"], ["workspace_volume", "specs"]),
    (["--param", "geometry.n=0.3:1:5", "--pareto", "theta,bogus"], ["bogus", "not a column"]),
    (["--param", "geometry.n=0.3:1:5", "--specs", "--pareto", "theta,manipulability"], ["manipulability:max"]),
    (["--param", "geometry.n=0.3:1:5", "--pareto", "theta"], ["--pareto", "two or more"]),
    (["--param", "geometry.n=0.3:1:1001", "--param", "geometry.h=-1:1:1001"], ["1_002_001", "--yes"]),
    (["--param", "geometry.n=0.3:1:5", "--chunk-size", "2000", "--specs"], ["chunk size", "1,024"]),
    (["--param", "geometry.n=0.3:1:5", "--set", "geometry.betta=0"], ["geometry.betta"]),
    (["--param", "geometry.n=0.3:1:5", "--scheduler", "tcp://127.0.0.1:1"], ["--workers", "--scheduler"]),
    ([], ["--param"]),
])
def test_bad_input_is_one_line_exit_2(tmp_path, args, words):
    out = tmp_path / "out"
    _one_line_error(_cli("sweep", *args, "--workers", "0", "--out", str(out)), *words)
    assert not out.exists()


def test_without_the_extra_it_says_how_to_install(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed now raises ImportError
    _one_line_error(_cli("sweep", "--param", "geometry.n=0.3:1:5", "--out", str(tmp_path / "x")),
                    "pip install 'sspm[sweep]'", "distributed")


def test_api_errors_name_the_key(tmp_path):
    config = load_config("case_a")
    with pytest.raises(SweepError, match=r"^limits\.stroke\.0: "):
        plan_sweep(config, [SweepKey("limits.stroke.0", 1.0, 2.0, 3)])
    with pytest.raises(SweepError, match=r"^samples: "):
        plan_sweep(config, [SweepKey("geometry.n", 0.3, 1.0)], samples=0)
    plan = spec_plan()
    folder = SweepFolder.open(tmp_path, plan)
    assert folder.pending() == list(range(plan.chunks))
