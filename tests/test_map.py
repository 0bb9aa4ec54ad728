"""sspm map: grid values against direct evaluation, masking against the geometry's own formulas,
the refined optimum against brute force and an independent root of D's off-diagonal pair, the
alpha + beta invariance, and the command's files and JSON."""

from __future__ import annotations

import json
import math
import struct

import numpy as np
import pytest
from scipy.optimize import brentq

from helpers import assert_bad_input
from sspm_cli.config.load import load_config
from sspm_cli.studies.maps import (MASK_REASONS, acceptable_region, coupling_map, evaluate_points, refine_map,
                                   refine_optimum)
from sspm_cli.model.design import horizontal_chord_sq, make_design
from sspm_cli.model.evaluate import evaluate

CASE_A_FLAT = ["geometry.alpha=0", "geometry.beta=0"]


@pytest.mark.parametrize("name, sets, params", [
    ("case_a", [], ("n", "h")),
    ("case_b", [], ("alpha", "L")),
    ("simona", [], ("H", "Izz")),
    ("case_a", [], ("r_a", "mass")),
    ("case_b", [], ("beta", "Ixx")),
])
def test_map_values_equal_direct_evaluation(direct_theta_deg, rng, name, sets, params):
    config = load_config(name, sets)
    result = coupling_map(config, params, resolution=(37, 23))
    for _ in range(12):
        i, j = int(rng.integers(37)), int(rng.integers(23))
        x, y = result.axes[0][i], result.axes[1][j]
        expected = direct_theta_deg(config, **{params[0]: x, params[1]: y})
        inertia = dict(zip(("Ixx", "Iyy", "Izz"), config.payload.inertia)) | {params[0]: x, params[1]: y}
        a, b, c = inertia["Ixx"], inertia["Iyy"], inertia["Izz"]
        if math.isnan(expected) or a + b < c or b + c < a or c + a < b:
            assert result.reason[i, j] != 0 and math.isnan(result.theta_deg[i, j])
        else:
            assert abs(result.theta_deg[i, j] - expected) < 1e-9


def test_chunking_does_not_change_values():
    config = load_config("case_a")
    whole = coupling_map(config, ("n", "h"), resolution=(41, 29), chunk=10_000)
    pieces = coupling_map(config, ("n", "h"), resolution=(41, 29), chunk=97)
    np.testing.assert_array_equal(whole.theta_deg, pieces.theta_deg)


def test_masked_cells_are_exactly_the_impossible_geometry():
    """fixed_L with L shorter than the strut's horizontal chord has no real H: those cells, and only
    those, are masked (chord from the L formula of docs/model.md, computed here)."""
    config = load_config("case_a")
    result = coupling_map(config, ("n", "L"), {"L": (0.3, 2.0)}, resolution=(51, 61))
    n, L = np.meshgrid(*result.axes, indexing="ij")
    g = config.geometry
    chord_sq = horizontal_chord_sq(config.p, n * g.r_b, g.r_b, g.alpha, g.beta)
    impossible = L**2 <= chord_sq
    assert impossible.any() and not impossible.all()
    np.testing.assert_array_equal(result.reason != 0, impossible)
    assert np.all(np.isnan(result.theta_deg[impossible]))
    assert np.all(np.isfinite(result.theta_deg[~impossible]))
    assert result.masked == int(impossible.sum())
    assert result.masked_by_reason() == {"no_geometry": int(impossible.sum())}


def test_vertical_strut_and_singular_stiffness_are_masked():
    gap_closing_beta = math.pi / 3 - 0.1
    # r_a = r_b with alpha + beta = pi/p: the strut is vertical (the U-joint axes are undefined)
    values = evaluate_points(load_config("case_a", [f"geometry.beta={gap_closing_beta!r}"]),
                             ("n", "alpha"), [np.array([1.0, 0.5, 0.5]), np.array([0.1, 0.1, 0.05])])
    assert MASK_REASONS[values.reason[0] - 1] == "vertical_strut"
    # r_a != r_b with alpha + beta = pi/p: every strut in a plane through the axis, no yaw stiffness
    assert MASK_REASONS[values.reason[1] - 1] == "singular_K"
    assert values.reason[2] == 0 and np.isfinite(values.theta_deg[2])
    assert np.all(np.isnan(values.theta_deg[:2]))


def test_inertia_violating_the_triangle_inequality_is_masked():
    config = load_config("case_a")  # Ixx = 36.7, Iyy = 40.0: Izz > 76.8 is not a rigid body
    result = coupling_map(config, ("Izz", "h"), {"Izz": (30.0, 120.0)}, resolution=(31, 5))
    izz = result.axes[0][:, None] * np.ones((1, 5))
    ixx, iyy, _ = config.payload.inertia
    np.testing.assert_array_equal(result.reason != 0, izz > ixx + iyy)


def test_alpha_beta_map_is_constant_along_alpha_plus_beta():
    config = load_config("case_b")
    result = coupling_map(config, ("alpha", "beta"), {"alpha": (0.0, 0.4), "beta": (0.0, 0.4)}, resolution=41)
    theta = result.theta_deg
    for shift in range(1, 40):
        # theta[i, j] against theta[i + shift, j - shift]: the same alpha + beta
        a = theta[shift:, :-shift]
        b = theta[:-shift, shift:]
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-11)
    assert np.ptp(theta) > 1.0  # and it is not constant across the lines


def test_alpha_beta_optimum_is_a_line(direct_theta_deg):
    config = load_config("case_b")
    result = coupling_map(config, ("alpha", "beta"), resolution=81)
    best = refine_map(result)
    line = best["line"]
    s = best["alpha_plus_beta"]
    assert line["alpha_plus_beta"] == s
    for end in (line["from"], line["to"]):
        assert abs(end["alpha"] + end["beta"] - s) < 1e-12
        assert 0.0 <= end["alpha"] <= 0.5 and 0.0 <= end["beta"] <= 0.5
        assert abs(direct_theta_deg(config, alpha=end["alpha"], beta=end["beta"]) - best["theta_deg"]) < 1e-9
    # docs/model.md "Reproduction": Case B's minimum is 0.222 deg on alpha + beta = 0.210
    assert abs(s - 0.210) < 5e-4 and abs(best["theta_deg"] - 0.222) < 5e-4
    # a grid over s alone, far finer than the map, finds nothing lower
    s_fine = np.linspace(s - 1e-4, s + 1e-4, 2001)
    fine = evaluate_points(config, ("alpha", "beta"), [s_fine / 2, s_fine / 2]).theta_deg
    assert np.nanmin(fine) >= best["theta_deg"] - 1e-12
    # the map's typed refined optimum is the same line
    refined = result.refined
    assert refined is not None and refined.theta_deg == best["theta_deg"] and refined.alpha_plus_beta == s
    assert refined.line is not None and (refined.line.start, refined.line.end) == (line["from"], line["to"])
    assert refined.point == {"alpha": best["alpha"], "beta": best["beta"]}


def test_a_map_gives_its_refined_optimum_typed():
    """``coupling_map(...).refined``: the refined optimum as a frozen dataclass, the same as refine_map's;
    a pose map has none (the largest theta matters there)."""
    import dataclasses

    result = coupling_map(load_config("case_a"), ("n", "h"), resolution=21)
    best = refine_map(result)
    refined = result.refined
    assert refined is result.refined  # computed once
    assert refined.theta_deg == best["theta_deg"] and refined.start_theta_deg == best["start_theta_deg"]
    assert refined.point == {"n": best["n"], "h": best["h"]} and refined.line is None
    assert refined.grid_point | {"theta_deg": refined.grid_theta_deg} == best["grid"]
    assert refined.theta_deg <= refined.grid_theta_deg == float(np.nanmin(result.theta_deg))
    with pytest.raises(dataclasses.FrozenInstanceError):
        refined.theta_deg = 0.0
    assert coupling_map(load_config("case_a"), ("x", "z"), resolution=5).refined is None


def off_diagonal_pair_sums(config, params, x):
    """The signed sums of D's two off-diagonal pairs (the terms whose |.| make theta's V-shapes)."""
    values = {params[0]: np.atleast_1d(x)}
    g = config.geometry
    design = make_design(config.p, r_a=values.get("n", g.radius_a / g.r_b) * g.r_b, r_b=g.r_b, alpha=g.alpha,
                         beta=g.beta, h=g.h, mass=config.payload.mass, Ixx=config.payload.inertia[0],
                         Iyy=config.payload.inertia[1], Izz=config.payload.inertia[2],
                         weights=np.asarray(config.effective_weights()), constraint=g.constraint, L=g.L)
    coupling = evaluate(design).D.coupling[0]
    return coupling[0] + coupling[1], coupling[2] + coupling[3]


def test_refined_optimum_beats_a_coarse_grid_by_orders_of_magnitude(direct_theta_deg):
    """Case A, alpha = beta = 0, h fixed, n in [0.2, 1.2]: theta's minimum is a sharp V that a
    101-point grid misses; the refined optimum is >= 10 times lower and sits on the zero of an
    off-diagonal pair of D, found independently by Brent's root finder, to 1e-6."""
    config = load_config("case_a", CASE_A_FLAT)
    result = coupling_map(config, ("n",), {"n": (0.2, 1.2)}, resolution=101)
    best = refine_map(result)
    grid_best = float(np.nanmin(result.theta_deg))
    assert best["grid"]["theta_deg"] == grid_best
    assert best["theta_deg"] <= grid_best / 10
    n_star = best["n"]
    step = result.spacing()[0]
    roots = []
    for k in (0, 1):
        f = lambda n, k=k: off_diagonal_pair_sums(config, ("n",), n)[k]  # noqa: E731
        a, b = max(0.2, n_star - step), min(1.2, n_star + step)
        if f(a) * f(b) < 0:
            roots.append(brentq(f, a, b, xtol=1e-14))
    assert roots and min(abs(n_star - r) for r in roots) < 1e-6
    # and nothing on a fine grid around it is lower
    fine = np.linspace(n_star - 1e-5, n_star + 1e-5, 4001)
    assert np.min([direct_theta_deg(config, n=v) for v in fine[::40]]) >= best["theta_deg"] - 1e-12


@pytest.mark.parametrize("name, sets, params", [
    ("case_a", [], ("n", "h")),
    ("case_b", [], ("h", "mass")),
    ("case_a", [], ("alpha", "h")),
])
def test_refined_2d_optimum_is_a_local_minimum_to_1e_6(name, sets, params):
    """No point of a dense grid (step 1e-8 of each range) within 1e-6 of each range around the
    refined optimum is lower, and it is below every grid point."""
    config = load_config(name, sets)
    result = coupling_map(config, params, resolution=101)
    best = refine_map(result)
    assert best["theta_deg"] <= np.nanmin(result.theta_deg)
    axes = []
    for name_, (low, high) in zip(params, result.ranges):
        span = high - low
        axes.append(np.clip(best[name_] + np.linspace(-1e-6, 1e-6, 201) * span, low, high))
    X, Y = np.meshgrid(*axes, indexing="ij")
    around = evaluate_points(config, params, [X.ravel(), Y.ravel()]).theta_deg
    assert np.nanmin(around) >= best["theta_deg"] * (1 - 1e-9) - 1e-13


def test_refine_optimum_from_a_start(direct_theta_deg):
    config = load_config("case_a")
    best = refine_optimum(config, ("n", "h"), [(0.2, 1.0), (-0.8, 0.8)], {"n": 0.43, "h": 0.79})
    assert best["theta_deg"] < best["start_theta_deg"]
    assert abs(direct_theta_deg(config, n=best["n"], h=best["h"]) - best["theta_deg"]) < 1e-12


def test_acceptable_region_counts_and_extents():
    config = load_config("case_a", CASE_A_FLAT)
    result = coupling_map(config, ("n", "h"), resolution=(61, 41))
    region = acceptable_region(result, 10.0)
    inside = result.theta_deg <= 10.0
    assert region["acceptable_points"] == int(inside.sum()) > 0
    assert region["acceptable_fraction"] == inside.sum() / inside.size
    n_inside = result.axes[0][inside.any(axis=1)]
    assert region["acceptable_extent"]["n"] == [n_inside.min(), n_inside.max()]


def png_size(path):
    data = open(path, "rb").read(32)
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_cli_writes_valid_files_and_json(direct_theta_deg, sspm, tmp_path):
    out = tmp_path / "map"
    result, report = sspm("map", "--params", "n,h", "--resolution", "41x31", "--parts", "--surface",
                              "--set", "geometry.alpha=0", "--set", "geometry.beta=0", "--out", str(out),
                              "--json", check_json=True)
    for key in ("params", "ranges", "resolution", "theta_at_config_deg", "best", "acceptable_fraction",
                "masked", "files"):
        assert key in report
    assert report["params"] == ["n", "h"] and report["resolution"] == [41, 31]
    assert set(report["best"]) == {"n", "h", "theta_deg", "at_edge"}
    config = load_config("case_a", CASE_A_FLAT)
    assert abs(report["theta_at_config_deg"] - direct_theta_deg(config)) < 1e-9
    assert abs(report["theta_at_config_deg"] - 26.38) < 0.01  # docs/model.md's Case A at alpha = beta = 0
    assert abs(direct_theta_deg(config, n=report["best"]["n"], h=report["best"]["h"])
               - report["best"]["theta_deg"]) < 1e-12
    names = {entry["path"].rsplit("/", 1)[-1] for entry in report["file_details"]}
    assert names == {"map.png", "map-parts.png", "map-surface.png", "map-grid.csv", "map-grid.npz", "map.json"}
    for entry in report["file_details"]:
        assert (out / entry["path"].rsplit("/", 1)[-1]).is_file()
        if entry["path"].endswith(".png"):
            assert png_size(entry["path"]) == (entry["width"], entry["height"])
            import matplotlib.image
            assert matplotlib.image.imread(entry["path"]).shape[:2] == (entry["height"], entry["width"])
    assert sorted(report["files"]) == sorted(entry["path"] for entry in report["file_details"])
    assert json.loads((out / "map.json").read_text())["best"] == report["best"]
    # the data files hold the same grid
    data = np.load(out / "map-grid.npz")
    assert data["theta_deg"].shape == (41, 31) and data["theta_parts_deg"].shape == (41, 31, 5)
    rows = np.genfromtxt(out / "map-grid.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert rows.size == 41 * 31
    np.testing.assert_array_equal(rows["theta_deg"], data["theta_deg"].ravel())
    np.testing.assert_array_equal(rows["n"], np.repeat(data["n"], 31))
    assert abs(np.nanmin(data["theta_deg"]) - report["grid_best"]["theta_deg"]) == 0


def test_cli_tables_and_default_folder(sspm, tmp_path):
    result = sspm("map", "case_b", "--params", "alpha,beta", "--resolution", "21", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "optimal line" in result.stdout and "alpha + beta" in result.stdout
    folder = tmp_path / "sspm-out" / "case_b" / "map-alpha-beta"
    assert (folder / "map.png").is_file() and (folder / "map.json").is_file()
    assert str(folder.relative_to(tmp_path)) in result.stderr


def test_cli_bad_input(sspm, tmp_path):
    out = tmp_path / "never"
    assert_bad_input(sspm("map", "--params", "n,H", "--out", str(out)), "--set geometry.H=", out)
    assert_bad_input(sspm("map", "--params", "n,h", "--range", "h=1:-1", "--out", str(out)), "--range h", out)
    assert_bad_input(sspm("map", "--params", "n,h", "--range", "alpha=0:0.1", "--out", str(out)),
                     "not a mapped parameter", out)
    assert_bad_input(sspm("map", "--params", "alpha,beta", "--range", "alpha=0:2", "--out", str(out)),
                     "pi/p", out)
    assert_bad_input(sspm("map", "--params", "n,q", "--out", str(out)), "unknown parameter", out)
    assert_bad_input(sspm("map", "--params", "n,h", "--resolution", "1x9", "--out", str(out)),
                     "--resolution", out)
    assert_bad_input(sspm("map", "--params", "n,h", "--threshold", "-3", "--out", str(out)), "--threshold", out)
    assert_bad_input(sspm("map", "--params", "n,h", "--resolution", "6000", "--out", str(out)),
                     "lower the resolution", out)
    assert_bad_input(sspm("map", "case_a", "--config", "case_b", "--params", "n,h", "--out", str(out)),
                     "two configs", out)


def test_cli_config_as_argument_or_option(direct_theta_deg, sspm, tmp_path):
    """The design comes from the CONFIG argument or --config alike (both only when they agree):
    each form maps case_b, whose own theta is worked out here by hand."""
    case_b = load_config("case_b")
    expected = direct_theta_deg(case_b)
    assert abs(expected - direct_theta_deg(load_config("case_a"))) > 1.0  # the default would show
    grids = []
    for form in (["case_b"], ["--config", "case_b"], ["case_b", "--config", "case_b"]):
        _, report = sspm("map", *form, "--params", "n,h", "--resolution", "9", "--json", cwd=tmp_path,
                             check_json=True)
        assert report["name"] == case_b.display_name
        assert math.isclose(report["theta_at_config_deg"], expected, rel_tol=1e-9, abs_tol=1e-9)
        grids.append(np.load(tmp_path / "sspm-out" / "case_b" / "map-n-h" / "map-grid.npz")["theta_deg"])
    np.testing.assert_array_equal(grids[0], grids[1])
    np.testing.assert_array_equal(grids[0], grids[2])


def test_cli_two_different_configs_are_refused(sspm, tmp_path):
    for form in (["case_b", "--config", "case_a"], ["--config", "case_a", "case_b"]):
        result = sspm("map", *form, "--params", "n,h", "--resolution", "9", cwd=tmp_path)
        assert_bad_input(result, "two configs given", tmp_path / "sspm-out")
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert list(tmp_path.iterdir()) == []


def test_equal_inertia_gives_curves_of_zeros_and_says_so():
    """SIMONA (Ixx = Iyy): the two coupled blocks are alike, so theta reaches 0 at one h for each of
    several H (a curve of optima), and the report says the optimum is not unique."""
    for H in (1.5, 2.0, 2.5):
        config = load_config("simona", [f"geometry.H={H}"])
        result = coupling_map(config, ("h",), {"h": (-1.5, -0.6)}, resolution=401)
        best = refine_map(result)
        assert best["theta_deg"] < 1e-9 < result.theta_deg.min()
    from sspm_cli.reports.map import map_report
    config = load_config("simona")
    result = coupling_map(config, ("H", "h"), resolution=21)
    report = map_report(result, 10.0)
    assert report["zero_curves"] and "Ixx = Iyy" in report["note"]
    assert not map_report(coupling_map(load_config("case_a"), ("n", "h"), resolution=11), 10.0)["zero_curves"]


def test_the_map_command_imports_only_what_it_uses_and_restores_the_switch_interval(tmp_path):
    """The command loads SciPy's optimiser and matplotlib in a background thread while the grid runs
    (issue 30): none of the other studies (the API door imports them all), and the interpreter's switch
    interval is Python's own again once the command has run."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    script = ("import json, sys; from sspm_cli.cli import main; "
              f"code = main(['map', '-q', 'case_a', '--params', 'n,h', '--resolution', '5', '--out', {str(tmp_path / 'm')!r}]); "
              "print(json.dumps([code, sys.getswitchinterval(), sorted(sys.modules)]))")
    root = Path(__file__).resolve().parents[1]
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path, check=True,
                          env=dict(os.environ, PYTHONPATH=str(root)))
    code, interval, modules = json.loads(done.stdout.splitlines()[-1])
    assert code == 0 and interval == 0.005 and {"scipy.optimize", "matplotlib"} <= set(modules)
    unused = {"sspm_cli.api", "sspm_cli.studies.optimize", "sspm_cli.studies.tolerance", "sspm_cli.studies.simulate",
              "sspm_cli.studies.tradeoff", "sspm_cli.model.dynamics"}
    assert not unused & set(modules), unused & set(modules)
    assert (tmp_path / "m" / "map.png").exists()
