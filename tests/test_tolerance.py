"""`sspm tolerance`: draws, ties, statistics and files, checked against direct per-sample loops."""

import csv
import json

import numpy as np
import pytest
from scipy import stats

from sspm_cli.config.resolve import design_from_config
from sspm_cli.config.load import load_config
from sspm_cli.model.limbs import series_weight
from sspm_cli.model.evaluate import evaluate
from sspm_cli.cli.options import parse_samples, parse_weight_range
from sspm_cli.render.samples import CSV_MAX_ROWS, samples_file_name
from sspm_cli.studies.tolerance import (BLOCK, MAX_SAMPLES, STATUS_NO_GEOMETRY, Draws, WeightSampling,
                                        evaluate_samples, nominal_values, run_tolerance, sample_block,
                                        theta_statistics, weight_sampling, wilson_interval)

TOLERANCES = ["tolerance.r_a={uniform: 0.01}", "tolerance.alpha={normal: 0.02}", "tolerance.h={uniform: 0.1}",
              "tolerance.L={normal: 0.02}", "tolerance.mass={uniform: 0.2, relative: true}",
              "tolerance.inertia={normal: 0.15, relative: true}"]


def read_csv(path):
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    return rows[0], np.array([[float(x) for x in row] for row in rows[1:]])


# ---------------------------------------------------------------------------------------------
# draws

def test_same_seed_same_draws_and_different_seed_different_draws():
    config = load_config("case_a", TOLERANCES)
    weights = WeightSampling()
    first = sample_block(config, weights, config.tolerance, Draws(500, 7), 0)
    again = sample_block(config, weights, config.tolerance, Draws(500, 7), 0)
    other = sample_block(config, weights, config.tolerance, Draws(500, 8), 0)
    assert np.array_equal(first.weights, again.weights)
    assert all(np.array_equal(first.offsets[k], again.offsets[k]) for k in first.offsets)
    assert not np.any(first.weights == other.weights)
    assert not any(np.any(first.offsets[k] == other.offsets[k]) for k in first.offsets)
    # the streams are independent of each other: no two perturbations share their numbers
    columns = np.column_stack([first.weights, *first.offsets.values()])
    correlation = np.corrcoef(columns.T) - np.eye(columns.shape[1])
    assert np.abs(correlation).max() < 0.2


def test_sample_i_does_not_depend_on_the_sample_count_or_on_other_tolerances():
    config = load_config("case_a", TOLERANCES)
    only_r_a = load_config("case_a", TOLERANCES[:1])
    small = sample_block(config, WeightSampling(), config.tolerance, Draws(100, 3), 0)
    large = sample_block(config, WeightSampling(), config.tolerance, Draws(BLOCK + 50, 3), 0)
    alone = sample_block(only_r_a, WeightSampling(), only_r_a.tolerance, Draws(100, 3), 0)
    assert np.array_equal(small.weights, large.weights[:100])
    assert all(np.array_equal(small.offsets[k], large.offsets[k][:100]) for k in small.offsets)
    assert np.array_equal(small.offsets["r_a"], alone.offsets["r_a"])
    assert np.array_equal(small.weights, alone.weights)
    # the second block is drawn by its own generator
    second = sample_block(config, WeightSampling(), config.tolerance, Draws(BLOCK + 50, 3), 1)
    assert second.weights.shape == (50, 5) and second.start == BLOCK
    assert not np.any(np.isin(second.weights, large.weights))


def test_weight_and_perturbation_distributions():
    n = 40000
    config = load_config("case_a", ["tolerance.r_a={uniform: 0.01}", "tolerance.alpha={normal: 0.02}",
                                    "tolerance.inertia={normal: 0.1, relative: true}"])
    draws = Draws(n, 11)
    uniform = sample_block(config, WeightSampling("uniform", 0.2, 0.7), config.tolerance, draws, 0)
    for column in uniform.weights.T:
        assert stats.kstest(column, stats.uniform(0.2, 0.5).cdf).pvalue > 1e-3
    assert uniform.weights.min() >= 0.2 and uniform.weights.max() < 0.7
    log = sample_block(config, WeightSampling("loguniform", 0.01, 1.0), config.tolerance, draws, 0)
    for column in log.weights.T:
        assert stats.kstest(np.log(column), stats.uniform(np.log(0.01), np.log(100.0)).cdf).pvalue > 1e-3
    d = uniform.offsets
    assert stats.kstest(d["r_a"], stats.uniform(-0.01, 0.02).cdf).pvalue > 1e-3
    assert stats.kstest(d["alpha"], stats.norm(0, 0.02).cdf).pvalue > 1e-3
    ixx, iyy, izz = config.payload.inertia
    for key, nominal in (("Ixx", ixx), ("Iyy", iyy), ("Izz", izz)):
        assert stats.kstest(d[key], stats.norm(0, 0.1 * nominal).cdf).pvalue > 1e-3
    assert abs(np.corrcoef(d["Ixx"], d["Iyy"])[0, 1]) < 0.03  # each moment independently


@pytest.mark.parametrize("limb, weights, free", [("UPS", "[1, 1, 1, 1, 1]", 3), ("SPU", "[1, 1, 1, 1, 1]", 3),
                                                 ("SPS", "[1, 1, 1, 1, null]", 2), ("UCU", "[1, 1, 1, 1, 1]", 5)])
def test_tied_limbs_draw_only_their_free_weights(limb, weights, free):
    config = load_config("case_b", [f"limb={limb}", f"damping.weights={weights}"])
    w = sample_block(config, WeightSampling(), config.tolerance, Draws(2000, 5), 0).weights
    if limb == "UPS":
        assert np.array_equal(w[:, 2], w[:, 3]) and np.array_equal(w[:, 2], w[:, 4])
    if limb == "SPU":
        assert np.array_equal(w[:, 0], w[:, 1]) and np.array_equal(w[:, 0], w[:, 4])
    if limb == "SPS":
        assert np.array_equal(w[:, 0], w[:, 1]) and np.array_equal(w[:, 2], w[:, 3])
        assert np.allclose(w[:, 4], w[:, 0] * w[:, 2] / (w[:, 0] + w[:, 2]), rtol=1e-14)
    # exactly `free` independent random numbers per sample: the distinct columns
    distinct = np.unique(np.round(w[:, :4 if limb == "SPS" else 5], 15), axis=1)
    assert distinct.shape[1] == free
    # SPS's w_up and UCU's w3 are the same draws: designs with different limbs share joints' numbers
    ucu = load_config("case_b")
    w_ucu = sample_block(ucu, WeightSampling(), ucu.tolerance, Draws(2000, 5), 0).weights
    assert np.array_equal(w[:, 0], w_ucu[:, 0]) and np.array_equal(w[:, 2], w_ucu[:, 2])


def test_sps_samples_through_the_command(sspm, tmp_path):
    result, report = sspm("tolerance", "case_b", "--set", "limb=SPS", "--set", "damping.weights=[1, 1, 1, 1, null]",
                              "--samples", "300", "--json", "--out", str(tmp_path), check_json=True)
    header, rows = read_csv(tmp_path / "samples.csv")
    w = rows[:, 1:6]
    assert np.array_equal(w[:, 0], w[:, 1]) and np.array_equal(w[:, 2], w[:, 3])
    assert np.allclose(w[:, 4], series_weight(w[:, 0], w[:, 2]), rtol=1e-14)
    assert report["free_weights"] == ["w_low", "w_up"]
    worst = report["worst"]
    assert set(worst["free_weights"]) == {"w_low", "w_up"}
    assert worst["weights"][4] == pytest.approx(series_weight(worst["weights"][0], worst["weights"][2]))


# ---------------------------------------------------------------------------------------------
# evaluation and statistics against independent computations

@pytest.mark.parametrize("name", ["case_a", "case_b", "simona"])
def test_equal_weights_reproduce_evaluate_with_w_one(name):
    config = load_config(name)
    expected = np.degrees(evaluate(design_from_config(config, weights=np.ones(5))).theta[0])
    scale = np.linspace(0.1, 3.0, 7)[:, None]  # theta does not depend on the common scale of the weights
    theta, status = evaluate_samples(config, {}, scale * np.ones((7, 5)))
    assert np.all(status == 0)
    assert np.allclose(theta, expected, rtol=1e-12, atol=0)


def test_one_geometry_broadcast_equals_one_design_per_sample(direct_theta_deg, rng):
    """Without perturbations the model builds the matrices once and broadcasts them over the weights:
    the same numbers as a separate design per sample."""
    config = load_config("case_b")
    weights = rng.uniform(0, 1, (50, 5))
    theta, _ = evaluate_samples(config, {}, weights)
    each = [direct_theta_deg(config, w) for w in weights]
    assert np.allclose(theta, each, rtol=1e-12, atol=1e-12)


def test_fraction_statistics_and_worst_match_a_direct_loop(direct_theta_deg, sspm, tmp_path):
    overrides = TOLERANCES + ["tolerance.inertia={normal: 0.3, relative: true}"]  # some not buildable
    args = ["tolerance", "case_a"] + [x for o in overrides for x in ("--set", o)]
    _, report = sspm(*args, "--set", "geometry.alpha=0.1", "--set", "geometry.beta=0.05", "--samples", "400",
                         "--seed", "5", "--threshold", "40", "--json", "--out", str(tmp_path), check_json=True)
    config = load_config("case_a", overrides + ["geometry.alpha=0.1", "geometry.beta=0.05"])
    header, rows = read_csv(tmp_path / "samples.csv")
    nominal = nominal_values(config)
    theta = []
    for row in rows:
        values = {name[2:]: nominal[name[2:]] + row[header.index(name)] for name in header if name.startswith("d_")}
        ixx, iyy, izz = (values.get(k, nominal[k]) for k in ("Ixx", "Iyy", "Izz"))
        rigid = min(ixx, iyy, izz) > 0 and ixx + iyy >= izz and iyy + izz >= ixx and izz + ixx >= iyy
        theta.append(direct_theta_deg(config, row[1:6], **values) if rigid and values["mass"] > 0 else np.nan)
    theta = np.array(theta)
    assert np.allclose(rows[:, header.index("theta_deg")], theta, rtol=1e-10, equal_nan=True)
    evaluated = theta[np.isfinite(theta)]
    assert 0 < report["not_buildable"]["count"] == np.count_nonzero(~np.isfinite(theta)) < 400
    assert report["evaluated"] == evaluated.size
    below = np.count_nonzero(evaluated <= 40.0)
    assert 0 < below < evaluated.size
    assert report["count_below"] == below
    assert report["fraction_below"] == pytest.approx(below / evaluated.size, rel=1e-15)
    ordered = np.sort(evaluated)
    assert report["stats"]["min"] == pytest.approx(ordered[0], rel=1e-10)
    assert report["stats"]["max"] == pytest.approx(ordered[-1], rel=1e-10)
    assert report["stats"]["mean"] == pytest.approx(evaluated.sum() / evaluated.size, rel=1e-10)
    assert report["stats"]["median"] == pytest.approx(np.median(evaluated), rel=1e-10)
    position = 0.9 * (evaluated.size - 1)  # linear interpolation between order statistics
    low = int(np.floor(position))
    p90 = ordered[low] + (position - low) * (ordered[low + 1] - ordered[low])
    assert report["stats"]["p90"] == pytest.approx(p90, rel=1e-10)
    worst = int(np.nanargmax(theta))
    assert report["worst"]["index"] == worst
    assert report["worst"]["weights"] == pytest.approx(list(rows[worst, 1:6]), rel=1e-15)
    assert report["worst"]["values"]["r_a"] == pytest.approx(nominal["r_a"] + rows[worst, header.index("d_r_a")])


def test_wilson_interval_against_scipy():
    for k, n in [(0, 10), (3, 10), (81, 263), (999, 1000), (1000, 1000), (500000, 1000000)]:
        expected = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        low, high = wilson_interval(k, n)
        assert low == pytest.approx(expected.low, abs=1e-12)
        assert high == pytest.approx(expected.high, abs=1e-12)


def test_statistics_of_known_values():
    s = theta_statistics(np.arange(101.0))
    assert s == {"min": 0.0, "median": 50.0, "mean": 50.0, "p90": 90.0, "p99": 99.0, "max": 100.0}


def test_geometry_that_does_not_exist_is_counted_not_dropped():
    # Case A's strut is 1.83 m against a 0.9 m chord; +-1.2 m of L leaves some samples without an H
    config = load_config("case_a", ["tolerance.L={uniform: 1.2}"])
    run = run_tolerance(config, WeightSampling(), config.tolerance, Draws(2000, 1))
    block = run.block(0)
    g = config.geometry
    chord_sq = g.radius_a**2 + g.r_b**2 - 2 * g.radius_a * g.r_b * np.cos(np.pi / 3 - g.alpha - g.beta)
    missing = (g.L + block.offsets["L"]) ** 2 <= chord_sq
    assert 0 < missing.sum() < 2000
    assert np.array_equal(run.status != 0, missing)
    assert np.all(run.status[missing] == STATUS_NO_GEOMETRY)
    assert np.all(np.isnan(run.theta_deg[missing])) and np.all(np.isfinite(run.theta_deg[~missing]))


# ---------------------------------------------------------------------------------------------
# the command

def test_json_report_files_and_repeatability(sspm, tmp_path):
    result, report = sspm("tolerance", "--config", "case_b", "--samples", "500", "--json", cwd=tmp_path,
                              check_json=True)
    for key in ("samples", "seed", "threshold_deg", "stats", "fraction_below", "worst", "files",
                "fraction_below_ci95", "ci_method", "not_buildable", "evaluated"):
        assert key in report
    assert set(report["stats"]) == {"min", "median", "mean", "p90", "p99", "max"}
    assert (report["samples"], report["seed"], report["threshold_deg"]) == (500, 0, 15.0)
    folder = tmp_path / "sspm-out" / "case_b" / "tolerance"
    assert sorted(p.name for p in folder.iterdir()) == ["samples.csv", "tolerance.json", "tolerance.png"]
    assert report["files"] == [str(folder.relative_to(tmp_path) / n)
                               for n in ("samples.csv", "tolerance.png", "tolerance.json")]
    assert (folder / "tolerance.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads((folder / "tolerance.json").read_text())["stats"] == report["stats"]
    assert str(folder.relative_to(tmp_path)) in result.stderr
    low, high = report["fraction_below_ci95"]
    assert low < report["fraction_below"] < high
    # the same seed again: the same numbers; another seed: other draws
    _, again = sspm("tolerance", "case_b", "--samples", "500", "--json", "--out", str(tmp_path / "again"),
                        check_json=True)
    assert again["stats"] == report["stats"] and again["worst"] == report["worst"]
    assert (tmp_path / "again" / "samples.csv").read_text() == (folder / "samples.csv").read_text()
    _, other = sspm("tolerance", "case_b", "--samples", "500", "--seed", "1", "--json", "--out",
                        str(tmp_path / "other"), check_json=True)
    assert other["stats"]["mean"] != report["stats"]["mean"]
    _, first = read_csv(folder / "samples.csv")
    _, second = read_csv(tmp_path / "other" / "samples.csv")
    assert not np.any(first[:, 1:6] == second[:, 1:6])


def test_the_configs_weight_distribution_is_the_default_and_the_flags_override_it(sspm, tmp_path):
    """tolerance.weights: {distribution: loguniform, range: [0.05, 2]} draws as --weights loguniform
    --weight-range 0.05:2 does; either flag replaces the section."""
    def run(name, *args):
        return sspm("tolerance", "case_b", "--samples", "100", "--json", "--out", str(tmp_path / name), *args,
                    check_json=True)[1]

    section = ("--set", "tolerance.weights={distribution: loguniform, range: [0.05, 2]}")
    from_config = run("config", *section)
    from_flags = run("flags", "--weights", "loguniform", "--weight-range", "0.05:2")
    assert from_config["weights"] == {"distribution": "loguniform", "range": [0.05, 2.0]}
    assert from_config["stats"] == from_flags["stats"] and from_config["worst"] == from_flags["worst"]
    overridden = run("override", *section, "--weight-range", "0:1")
    assert overridden["weights"] == {"distribution": "uniform", "range": [0.0, 1.0]}
    assert overridden["stats"] == run("default")["stats"]


def test_table_output(sspm, tmp_path):
    result = sspm("tolerance", "case_b", "--samples", "200", "--set", "tolerance.h={uniform: 0.05}",
                      cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    for text in ("200 samples", "median", "99th percentile", "at or below 15 deg", "Wilson", "Worst sample",
                 "tolerance h", "uniform +- 0.05 m"):
        assert text in result.stdout


def test_compare_uses_the_same_draws(direct_theta_deg, sspm, tmp_path):
    _, report = sspm("tolerance", "case_b", "--compare", "case_b", "--samples", "300", "--json",
                         "--set", "tolerance.r_b={uniform: 0.01}", "--out", str(tmp_path), check_json=True)
    assert report["compare"]["stats"] == report["stats"]
    assert report["compare"]["name"] == "Case B (compare)"
    a = (tmp_path / "samples.csv").read_text()
    assert a == (tmp_path / "samples_compare.csv").read_text()
    _, mixed = sspm("tolerance", "case_b", "--compare", "simona", "--samples", "300", "--json",
                        "--out", str(tmp_path / "mixed"), check_json=True)
    h1, first = read_csv(tmp_path / "mixed" / "samples.csv")
    h2, second = read_csv(tmp_path / "mixed" / "samples_compare.csv")
    assert np.array_equal(first[:, 1:6], second[:, 1:6])
    simona = load_config("simona")
    assert np.allclose(second[:, h2.index("theta_deg")],
                       [direct_theta_deg(simona, w) for w in second[:, 1:6]], rtol=1e-10)
    assert len(mixed["files"]) == 4


def test_large_runs_write_npz(direct_theta_deg, sspm, tmp_path):
    samples = BLOCK + 1000
    assert samples > CSV_MAX_ROWS
    assert samples_file_name("samples", CSV_MAX_ROWS) == "samples.csv"
    assert samples_file_name("samples", CSV_MAX_ROWS + 1) == "samples.npz"
    _, report = sspm("tolerance", "case_b", "--samples", f"{samples}", "--set", "tolerance.mass={normal: 500}",
                         "--json", "--out", str(tmp_path), check_json=True)
    data = np.load(tmp_path / "samples.npz")
    assert set(data.files) == {"sample", "w1", "w2", "w3", "w4", "w5", "d_mass", "theta_deg", "status"}
    assert data["theta_deg"].shape == (samples,)
    assert np.array_equal(data["sample"], np.arange(samples))
    assert report["stats"]["max"] == pytest.approx(np.nanmax(data["theta_deg"]), rel=1e-15)
    config = load_config("case_b", ["tolerance.mass={normal: 500}"])
    for i in (0, BLOCK - 1, samples - 1):  # both blocks, written column by column
        w = [data[f"w{k}"][i] for k in range(1, 6)]
        assert data["theta_deg"][i] == pytest.approx(
            direct_theta_deg(config, w, mass=config.payload.mass + data["d_mass"][i]), rel=1e-10)


@pytest.mark.parametrize("args, words", [
    (["--samples", "0"], "--samples 0"),
    (["--samples", "-5"], "--samples -5"),
    (["--samples", "30000000"], "20_000_000"),
    (["--samples", "abc"], "--samples abc"),
    (["--samples", "2.5"], "whole number"),
    (["--seed", "-1"], "--seed"),
    (["--threshold", "0"], "--threshold"),
    (["--threshold", "95"], "--threshold"),
    (["--weight-range", "1:0"], "lo < hi"),
    (["--weight-range", "0.5:0.5"], "lo < hi"),
    (["--weight-range", "-1:1"], "lo >= 0"),
    (["--weight-range", "a:b"], "lo:hi"),
    (["--weight-range", "1"], "lo:hi"),
    (["--weights", "loguniform", "--weight-range", "0:1"], "lo > 0"),
    (["--compare", "no_such_config"], "no_such_config"),
    (["--set", "tolerance.H={uniform: 0.01}"], "tolerance.H"),
    (["--set", "tolerance.alpha={uniform: 0.1, relative: true}"], "tolerance.alpha.relative"),
    (["--set", "tolerance.r_a={uniform: 0.1, normal: 0.1}"], "tolerance.r_a"),
    (["--set", "tolerance.L={uniform: 0.01}", "--compare", "simona"], "fixed_H"),
    (["--config", "case_b"], "two configs"),
])
def test_bad_input_is_one_line_and_writes_nothing(sspm, tmp_path, args, words):
    result = sspm("tolerance", "case_a", *args, cwd=tmp_path)
    assert result.returncode == 2, result.stdout + result.stderr
    assert words in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "Traceback" not in result.stderr and result.stdout == ""
    assert list(tmp_path.iterdir()) == []


def test_option_parsers():
    assert parse_samples("1e6", MAX_SAMPLES) == 1_000_000 and parse_samples("1_000", MAX_SAMPLES) == 1000
    assert parse_samples(str(MAX_SAMPLES), MAX_SAMPLES) == MAX_SAMPLES
    assert weight_sampling("loguniform").low == 0.01
    assert weight_sampling("loguniform", parse_weight_range("0.1:10")).high == 10


def test_no_buildable_sample_gives_empty_statistics_not_a_crash(sspm, tmp_path):
    # alpha +- 100 rad: the one sample of seed 0 has |alpha| >= pi/3
    result, report = sspm("tolerance", "case_b", "--samples", "1", "--set", "tolerance.alpha={uniform: 100}",
                              "--json", "--out", str(tmp_path), check_json=True)
    assert report["not_buildable"] == {"count": 1, "reasons": {"|alpha| or |beta| >= pi/p (joint pairs overlap)": 1}}
    assert report["evaluated"] == 0 and report["worst"] is None and report["fraction_below"] is None
    assert set(report["stats"].values()) == {None}
    assert "no sample of Case B is a buildable machine" in result.stderr
    header, rows = read_csv(tmp_path / "samples.csv")
    alpha = load_config("case_b").geometry.alpha + rows[0, header.index("d_alpha")]
    assert abs(alpha) >= np.pi / 3 and rows[0, header.index("status")] == 2


def test_the_summary_is_typed_and_the_report_is_made_from_it():
    """``run.summary(threshold)`` is a frozen ToleranceSummary; ``sspm tolerance --json`` shows its numbers."""
    import dataclasses

    from sspm_cli.reports.tolerance import tolerance_report
    from sspm_cli.studies.tolerance import ToleranceSummary, run_tolerance, weight_sampling

    config = load_config("case_b", ["tolerance.r_a={uniform: 0.01}"])
    run = run_tolerance(config, weight_sampling(), config.tolerance, Draws(400, 3))
    summary = run.summary(15.0)
    assert isinstance(summary, ToleranceSummary) and dataclasses.is_dataclass(summary)
    valid = run.theta_deg[run.status == 0]
    assert summary.evaluated == valid.size and summary.count_below == int(np.sum(valid <= 15.0))
    assert summary.fraction_below == summary.count_below / valid.size
    assert summary.worst is not None and summary.worst.theta_deg == float(np.nanmax(run.theta_deg))
    report = tolerance_report([run], 15.0)
    assert (report["evaluated"], report["count_below"], report["fraction_below"]) == (
        summary.evaluated, summary.count_below, summary.fraction_below)
    assert report["fraction_below_ci95"] == list(summary.fraction_below_ci95)
    assert report["worst"]["index"] == summary.worst.index and report["stats"] == summary.stats
