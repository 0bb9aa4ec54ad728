"""Step (e) indices against independent calculations, the segment distance against analytic cases and a
convex solver, and the spec evaluation end to end (config, report, CLI)."""

from __future__ import annotations


import numpy as np
import pytest
from scipy.linalg import eigh
from scipy.optimize import minimize

import reference_specs
from helpers import config_design, random_designs
from rich.console import Console
from sspm_cli.config.load import ConfigError, load_config
from sspm_cli.config.schema import Specs
from sspm_cli.model.geometry import joint_points
from sspm_cli.model.kinematics import pose_points, rotation_matrix, strut_lengths
from sspm_cli.model.matrices import mass_matrix, stiffness_unit, strut_jacobian
from sspm_cli.model.segments import segment_candidates, segment_distance, segment_minimum
from sspm_cli.model.specs import (QUANTITIES, QUANTITY, evaluate_specs, frequency_spread, homogenised,
                                  pose_jacobian, singular_values, strut_distances, strut_pairs)
from sspm_cli.model.workspace import motion_limits, pose_from_vector
from sspm_cli.render.tables import specs_table
from sspm_cli.config.resolve import config_limits, config_specs
from sspm_cli.reports.specs import specs_report

# ---------------------------------------------------------------------------------------------
# the Jacobian at a pose


def test_pose_jacobian_is_the_derivative_of_the_strut_lengths(rng):
    """At random non-neutral poses, central differences of the explicit strut lengths along each twist
    (c + t v, rotation_matrix(t w) R) reproduce the rows [n, (R a) x n]."""
    design = random_designs(rng, 4)
    c = rng.uniform(-0.1, 0.1, (3, 1, 3))
    R = rotation_matrix(rng.uniform(-0.2, 0.2, (3, 1, 3)))
    J = pose_jacobian(design, c, R)                                      # (3, N, 2p, 6)
    step = 1e-6
    columns = []
    for k in range(6):
        e = np.eye(6)[k] * step
        plus = strut_lengths(design, c + e[:3], rotation_matrix(e[3:]) @ R)
        minus = strut_lengths(design, c - e[:3], rotation_matrix(-e[3:]) @ R)
        columns.append((plus - minus) / (2 * step))
    np.testing.assert_allclose(J, np.stack(columns, axis=-1), atol=1e-8)


def test_pose_jacobian_at_neutral_is_the_model_jacobian(rng):
    design = random_designs(rng, 5)
    np.testing.assert_allclose(pose_jacobian(design, np.zeros(3), np.eye(3)), strut_jacobian(design), atol=1e-14)


def test_neutral_indices_from_singular_values_by_hand():
    """Condition number, manipulability and accuracy of SIMONA at neutral: J_h built strut by strut in a
    loop, its SVD, det(J_h^T J_h) and the pseudo-inverse computed directly."""
    design = config_design("simona")
    L_c = 1.3
    a, b = joint_points(design)
    rows = []
    for i in range(design.struts):
        n = (a[0, i] - b[0, i]) / np.linalg.norm(a[0, i] - b[0, i])
        rows.append(np.concatenate([n, np.cross(a[0, i], n) / L_c]))
    J_h = np.array(rows)
    sigma = np.linalg.svd(J_h, compute_uv=False)
    result = evaluate_specs(design, characteristic_length=L_c)
    assert result.values["condition_number"][0] == pytest.approx(sigma[0] / sigma[-1], rel=1e-12)
    assert result.values["manipulability"][0] == pytest.approx(np.sqrt(np.linalg.det(J_h.T @ J_h)), rel=1e-10)
    assert result.values["accuracy"][0] == pytest.approx(np.linalg.norm(np.linalg.pinv(J_h), 2), rel=1e-10)


def test_neutral_singular_values_from_the_stiffness_matrix(rng):
    """sigma(J_h)^2 are the eigenvalues of diag(I, I/L_c) (J^T J) diag(I, I/L_c), J^T J from the
    symmetric five-entry stiffness of the model (a different route to the same matrix)."""
    design = random_designs(rng, 6)
    L_c = design.r_a
    sigma = singular_values(homogenised(pose_jacobian(design, np.zeros(3), np.eye(3)), L_c))
    scale = np.concatenate([np.ones((6, 3)), np.repeat(1 / L_c[:, None], 3, axis=1)], axis=1)
    K = stiffness_unit(design).dense() * scale[:, :, None] * scale[:, None, :]
    np.testing.assert_allclose(np.sort(sigma**2, axis=-1), np.linalg.eigvalsh(K), rtol=1e-10)


def test_homogenised_jacobian_acts_on_v_and_lc_w(rng):
    design = random_designs(rng, 3)
    J = pose_jacobian(design, np.zeros(3), np.eye(3))
    L_c = np.array([0.5, 1.0, 2.0])
    twist = rng.normal(size=6)
    scaled = np.concatenate([twist[:3], 0.0 * twist[3:]])[None].repeat(3, 0)
    scaled[:, 3:] = L_c[:, None] * twist[3:]
    np.testing.assert_allclose(np.einsum("nij,nj->ni", homogenised(J, L_c), scaled), J @ twist, atol=1e-14)


def test_frequency_spread_against_a_generic_eigensolver(rng):
    """sqrt(lambda_max / lambda_min) of K u = lambda M u by scipy's generalised eigh on the dense
    matrices, for any leg stiffness (the ratio does not depend on k)."""
    design = random_designs(rng, 5)
    spread, _ = frequency_spread(design)
    K, M = stiffness_unit(design).dense(), mass_matrix(design)
    for i in range(design.size):
        for k in (1.0, 3.7e6):
            lam = eigh(k * K[i], M[i], eigvals_only=True)
            assert spread[i] == pytest.approx(np.sqrt(lam[-1] / lam[0]), rel=1e-10)


# ---------------------------------------------------------------------------------------------
# segment distance


@pytest.mark.parametrize("p1, q1, p2, q2, expected", [
    # parallel, overlapping: the offset
    ([0, 0, 0], [2, 0, 0], [1, 0.3, 0], [3, 0.3, 0], 0.3),
    # parallel, disjoint along the line: endpoint to endpoint
    ([0, 0, 0], [1, 0, 0], [4, 0, 0.4], [6, 0, 0.4], np.hypot(3, 0.4)),
    # antiparallel, overlapping
    ([0, 0, 0], [2, 0, 0], [3, 0, 0.5], [1, 0, 0.5], 0.5),
    # crossing at interior points in a plane: 0
    ([-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], 0.0),
    # skew, closest points interior: the common perpendicular
    ([-1, 0, 0], [1, 0, 0], [0, -1, 0.7], [0, 1, 0.7], 0.7),
    # T: the end of one at the middle of the other
    ([-1, 0, 0], [1, 0, 0], [0, 0.25, 0], [0, 2, 0], 0.25),
    # skew, both closest points at endpoints
    ([0, 0, 0], [1, 0, 0], [2, 1, 1], [2, 3, 1], np.sqrt(1 + 1 + 1)),
    # shared endpoint (two struts on one joint)
    ([0, 0, 0], [1, 1, 0], [0, 0, 0], [1, -1, 2], 0.0),
])
def test_segment_distance_analytic_cases(p1, q1, p2, q2, expected):
    for args in ((p1, q1, p2, q2), (p2, q2, p1, q1), (q1, p1, q2, p2)):
        distance, s, t = segment_distance(*(np.array(x, dtype=float) for x in args))
        assert distance == pytest.approx(expected, abs=1e-14)
        assert 0 <= s <= 1 and 0 <= t <= 1


def test_segment_distance_against_a_convex_solver(rng):
    """Random segments (some nearly parallel): the closed form equals the minimum of |P(s) - Q(t)|^2 over
    the unit square found by a bounded quasi-Newton solver, and is never above a dense grid search."""
    count = 24
    p1, q1, p2 = (rng.normal(size=(count, 3)) for _ in range(3))
    q2 = p2 + np.where(np.arange(count)[:, None] % 4 == 0, (q1 - p1) * 0.8 + 1e-7 * rng.normal(size=(count, 3)),
                       rng.normal(size=(count, 3)))
    distance, _, _ = segment_distance(p1, q1, p2, q2)
    grid = np.linspace(0, 1, 201)
    for i in range(count):
        def gap(x, i=i):
            return np.sum((p1[i] + x[0] * (q1[i] - p1[i]) - p2[i] - x[1] * (q2[i] - p2[i])) ** 2)
        best = min(minimize(gap, x0, bounds=[(0, 1), (0, 1)], method="L-BFGS-B", options={"ftol": 1e-15, "gtol": 1e-12}).fun
                   for x0 in ([0.5, 0.5], [0, 0], [1, 1]))
        assert distance[i] == pytest.approx(np.sqrt(best), abs=1e-7)
        points1 = p1[i] + grid[:, None] * (q1[i] - p1[i])
        points2 = p2[i] + grid[:, None] * (q2[i] - p2[i])
        dense = np.min(np.linalg.norm(points1[:, None] - points2[None], axis=-1))
        assert distance[i] <= dense + 1e-12


def test_segment_minimum_is_the_least_of_the_five_candidates_bit_for_bit(rng):
    """segment_minimum (one corner where convexity proves it least) equals the minimum of the five
    candidates of segment_candidates exactly: random segments, segments diverging from two neighbouring
    start points or converging to two neighbouring end points (the corner cases it shortcuts, with the
    corner barely ahead), shared endpoints, (nearly) parallel and crossing ones, and NaN."""
    count = 4000
    p1, p2 = rng.normal(size=(count, 3)), rng.normal(size=(count, 3))
    d1, d2 = rng.normal(size=(count, 3)), rng.normal(size=(count, 3))
    kind = np.arange(count) % 8
    near = p1 + rng.normal(size=(count, 3)) * 10.0 ** rng.uniform(-12, 0, (count, 1))
    p2 = np.where((kind == 1)[:, None], near, p2)                                     # two start points close
    p2 = np.where((kind == 2)[:, None], p1 + d1 - d2 + (near - p1), p2)                # two end points close
    p2 = np.where((kind == 3)[:, None], p1, p2)                                       # a shared start point
    d2 = np.where((kind == 4)[:, None], d1 * rng.uniform(-2, 2, (count, 1)) + 1e-9 * rng.normal(size=(count, 3)), d2)
    d2 = np.where((kind == 5)[:, None], d1 * rng.uniform(0.5, 2, (count, 1)), d2)     # exactly parallel
    p2 = np.where((kind == 6)[:, None], p1 + 0.5 * d1 - 0.5 * d2, p2)                  # crossing mid-way
    d1[7::80, 1] = np.nan
    parts = tuple(tuple(x[:, k] for k in range(3)) for x in (d1, d2, p1 - p2))
    np.testing.assert_array_equal(segment_minimum(*parts), np.min(segment_candidates(*parts)[0], axis=0))
    few = tuple(tuple(x[:5] for x in part) for part in parts)
    np.testing.assert_array_equal(segment_minimum(*few), np.min(segment_candidates(*few)[0], axis=0))
    # the start points closest, but only just: the second segment along the first (scaled by t), the offset
    # across both but for 1e-18..1e-14 of it, the first tilted by 1e-18..1e-13 (without the margin, about
    # 1 in 1,500 of these would take the corner where another candidate computes a few eps below it)
    d, w = rng.normal(size=(20000, 3)), rng.normal(size=(20000, 3))
    across = w - np.sum(w * d, axis=1, keepdims=True) / np.sum(d * d, axis=1, keepdims=True) * d
    tilt = 10.0 ** rng.uniform(-18, -13, (20000, 1)) * across / np.linalg.norm(across, axis=1, keepdims=True)
    offset = across - 10.0 ** rng.uniform(-18, -14, (20000, 1)) * d
    close = tuple(tuple(x[:, k] for k in range(3)) for x in (rng.uniform(0.2, 1.0, (20000, 1)) * d + tilt, d, offset))
    np.testing.assert_array_equal(segment_minimum(*close), np.min(segment_candidates(*close)[0], axis=0))
    # the shortcut's cases are in the draw: two start points closest, the distance theirs
    c, f = np.sum(d1 * (p1 - p2), axis=1), np.sum(d2 * (p1 - p2), axis=1)
    corner = (segment_minimum(*parts) == np.linalg.norm(p1 - p2, axis=1)) & (c > 0) & (f < 0)
    assert np.sum(corner & (kind == 1)) > 100


def strut_clearance_by_brute_force(design, pose):
    """Every pair at every sample pose (Q, N, 6) by segment_distance: per design the smallest distance,
    the first sample (then pair) where it occurs, that pair and how many (sample, pair) entries equal it."""
    c, R = pose_from_vector(pose)
    a, b = joint_points(design)
    upper = pose_points(a, c[..., None, :], R[..., None, :, :])                          # (Q, N, 2p, 3)
    b = np.broadcast_to(b, upper.shape)
    i, j = strut_pairs(design.struts)
    distance = segment_distance(b[..., i, :], upper[..., i, :], b[..., j, :], upper[..., j, :])[0]  # (Q, N, P)
    flat = np.moveaxis(distance, 1, 0).reshape(design.size, -1)                                # sample-major
    best = np.argmin(flat, axis=1)
    value = flat[np.arange(design.size), best]
    where, pair = np.divmod(best, i.size)
    return value, where, np.stack([i[pair], j[pair]], axis=-1), np.sum(flat == value[:, None], axis=1)


def test_strut_clearance_is_the_brute_force_minimum_and_its_first_pose(rng):
    """32 random symmetric designs (p = 3 and 4; many with the minimum at two neighbouring lower joints,
    the same distance at every sample, or at two upper joints): the clearance, its pose and its pair
    are those of every pair at every sample by segment_distance, the pose the first sample in order
    among equal minima."""
    for p in (3, 4):
        design = random_designs(rng, 16, p=p)
        result = evaluate_specs(design, motion_limits(design, 0.17 * design.L, 0.6), strut_diameter=0.05)
        value, where, pair, ties = strut_clearance_by_brute_force(design, result.samples.pose)
        np.testing.assert_array_equal(result.values["strut_clearance"], value - 0.05)
        columns = np.arange(design.size)
        np.testing.assert_array_equal(result.poses["strut_clearance"], result.samples.pose[where, columns])
        np.testing.assert_array_equal(result.causes["strut_clearance"]["pair"], pair)
        assert np.sum(ties > 50) >= 2 and np.any(where > 0), ties   # exact ties over many samples are covered


def test_neutral_strut_distances_of_mirror_pairs(rng):
    """Struts 0 and 1 are mirror images in the xz-plane, so their distance is 2 min |y| over strut 0:
    2 min(r_a sin(alpha), r_b sin(pi/p - beta)); struts 0 and 2p-1 mirror about the plane at azimuth
    pi/p: 2 min(r_b sin(beta), r_a sin(pi/p - alpha))."""
    design = random_designs(rng, 6)
    p = design.p
    distance = strut_distances(design, np.zeros(3), np.eye(3))           # (N, pairs)
    i, j = strut_pairs(design.struts)
    pair01 = np.nonzero((i == 0) & (j == 1))[0][0]
    pair03 = np.nonzero((i == 0) & (j == 3))[0][0]
    np.testing.assert_allclose(distance[:, pair01], 2 * np.minimum(design.r_a * np.sin(design.alpha),
                                                                   design.r_b * np.sin(np.pi / p - design.beta)),
                               atol=1e-12)
    np.testing.assert_allclose(distance[:, pair03], 2 * np.minimum(design.r_b * np.sin(design.beta),
                                                                   design.r_a * np.sin(np.pi / p - design.alpha)),
                               atol=1e-12)


# ---------------------------------------------------------------------------------------------
# the evaluation over the workspace

def case_a_specs(**required):
    design = config_design("case_a")
    return design, evaluate_specs(design, motion_limits(design, 0.30, 0.6), required, strut_diameter=0.1)


def test_workspace_minima_are_attained_at_their_reported_poses():
    """The singularity margin and the clearance are sigma_min and the smallest centre-line distance
    minus the diameter at the pose they report, computed there from scratch, and no sample is lower."""
    design, result = case_a_specs()
    c, R = pose_from_vector(result.poses["singularity_margin"][0])
    a, b = joint_points(design)
    upper = c + a[0] @ R.T
    n = (upper - b[0]) / np.linalg.norm(upper - b[0], axis=-1, keepdims=True)
    J_h = np.concatenate([n, np.cross(upper - c, n) / design.r_a[0]], axis=-1)
    assert result.values["singularity_margin"][0] == pytest.approx(np.linalg.svd(J_h, compute_uv=False)[-1], rel=1e-12)

    c, R = pose_from_vector(result.poses["strut_clearance"][0])
    upper = c + a[0] @ R.T
    i, j = result.causes["strut_clearance"]["pair"][0]
    closest = segment_distance(b[0, i], upper[i], b[0, j], upper[j])[0]
    assert result.values["strut_clearance"][0] == pytest.approx(closest - 0.1, abs=1e-14)
    c_all, R_all = pose_from_vector(result.samples.pose)
    assert np.min(strut_distances(design, c_all, R_all)) - 0.1 == pytest.approx(result.values["strut_clearance"][0])


def test_global_conditioning_against_monte_carlo():
    """The volume mean of 1/cond by the radial quadrature equals a Monte Carlo mean over uniform random
    positions inside the limits (full kinematics for membership, an SVD per point)."""
    from sspm_cli.model.workspace import within_limits

    design, result = case_a_specs()
    limits = motion_limits(design, 0.30, 0.6)
    rng = np.random.default_rng(7)
    c = rng.uniform(-0.6, 0.6, (60_000, 1, 3))
    inside = within_limits(design, limits, c, np.eye(3))[:, 0]
    points = c[inside]
    sigma = singular_values(homogenised(pose_jacobian(design, points, np.eye(3)), design.r_a))
    inverse_cond = sigma[..., -1] / sigma[..., 0]
    mean, error = inverse_cond.mean(), inverse_cond.std() / np.sqrt(inverse_cond.size)
    assert abs(result.values["global_conditioning"][0] - mean) < 4 * error + 1e-3 * mean
    assert inside.sum() > 5000


def test_samples_weights_integrate_the_volume():
    design, result = case_a_specs()
    assert result.samples.weight.sum() == pytest.approx(result.values["workspace_volume"][0], rel=2e-2)


def test_failing_spec_is_reported_failing_with_its_limiting_pose():
    """Ask for more heave than the stroke allows: the spec fails, its margin is negative, and the pose
    is the heave limit (z = -+ the excursion) where a strut reaches its stroke."""
    design, result = case_a_specs(**{"excursions.z": 1.0, "condition_number": 5.0})
    assert not result.ok("excursions.z")[0] and result.ok("condition_number")[0]
    assert not result.passed[0]
    assert result.margins()["excursions.z"][0] == pytest.approx(result.values["excursions.z"][0] - 1.0)
    pose = result.poses["excursions.z"][0]
    assert abs(pose[2]) == pytest.approx(result.values["excursions.z"][0]) and np.all(np.delete(pose, 2) == 0)
    lengths = strut_lengths(design, pose[:3], np.eye(3))[0]
    strut = result.causes["excursions.z"]["strut"][0]
    assert lengths[strut] == pytest.approx(design.L[0] + (0.30 if pose[2] > 0 else -0.30), abs=1e-12)
    assert "stroke" in result.describe("excursions.z")


def test_batch_equals_one_by_one(rng):
    """The optimiser evaluates batches: each member of a batch gets what it gets alone."""
    design = random_designs(rng, 3)
    limits = motion_limits(design, 0.15 * design.L, 0.5)
    batch = evaluate_specs(design, limits, strut_diameter=0.05)
    for k in range(3):
        alone = design.take([k])
        one = evaluate_specs(alone, motion_limits(alone, 0.15 * alone.L, 0.5), strut_diameter=0.05)
        for q in QUANTITIES:
            np.testing.assert_allclose(one.values[q.name][0], batch.values[q.name][k], rtol=1e-10, err_msg=q.name)


def test_a_design_that_does_not_exist_fails_without_spoiling_the_batch():
    """L shorter than the chord: no geometry; its values are NaN or 0 and it fails, the other is intact."""
    from sspm_cli.model.design import make_design

    design = make_design(3, r_a=0.6, r_b=1.1, alpha=0.15, beta=0.1, h=-0.2, mass=300.0, Ixx=40.0, Iyy=45.0,
                         Izz=70.0, weights=np.ones(5), constraint="fixed_L", L=np.array([1.8, 0.3]))
    required = {"workspace_volume": 0.1, "condition_number": 5.0}
    batch = evaluate_specs(design, motion_limits(design, (1.5, 2.1), 0.6), required, strut_diameter=0.1,
                           coupling=True)
    alone = evaluate_specs(design.take([0]), motion_limits(design.take([0]), (1.5, 2.1), 0.6), required,
                           strut_diameter=0.1, coupling=True)
    assert batch.passed.tolist() == [alone.passed[0], False]
    assert batch.values["workspace_volume"][1] == 0.0 and np.isnan(batch.values["condition_number"][1])
    for q in QUANTITIES:
        assert batch.values[q.name][0] == pytest.approx(alone.values[q.name][0], rel=1e-12), q.name


def test_without_limits_only_neutral_quantities():
    result = evaluate_specs(config_design("case_b"))
    for q in QUANTITIES:
        if q.needs:
            assert np.isnan(result.values[q.name][0]) and result.missing[q.name] == q.needs
        else:
            assert np.isfinite(result.values[q.name][0])


def test_config_needs_agree_with_the_quantities():
    for q in QUANTITIES:
        assert Specs.NEEDS.get(q.name.split(".")[0], ()) == q.needs, q.name


# ---------------------------------------------------------------------------------------------
# config and command line

def test_spec_without_its_limit_is_an_error_naming_both():
    with pytest.raises(ConfigError, match=r"specs\.strut_clearance: needs limits\.strut_diameter"):
        load_config("case_a", ["limits.strut_diameter=null"])
    with pytest.raises(ConfigError, match=r"specs\.excursions\.x: needs limits\.stroke"):
        load_config("case_a", ["limits={}", "specs={excursions: {x: 0.1}}"])


@pytest.mark.parametrize("override, key", [
    ("limits.stroke=[2.0, 1.9]", "limits.stroke"), ("limits.stroke=[1.9, 2.1]", "limits.stroke"),
    ("limits.stroke=-0.1", "limits.stroke"), ("limits.stroke=2.5", "limits.stroke"),
    ("limits.joint_angle=1.7", "limits.joint_angle"), ("limits.stroek=0.2", "limits.stroek"),
    ("specs.global_conditioning=1.5", "specs.global_conditioning"), ("specs.excursions.w=1", "specs.excursions.w"),
    ("specs.condition_number=0.5", "specs.condition_number"),
])
def test_bad_limits_and_specs_are_one_line_errors_naming_the_key(override, key):
    with pytest.raises(ConfigError) as error:
        load_config("case_a", [override])
    message = str(error.value)
    assert f": {key}:" in message and "\n" not in message


def test_bad_limits_exit_2_without_output(sspm):
    result = sspm("evaluate", "case_a", "--set", "limits.stroke=[1.9, 2.1]", "--json")
    assert result.returncode == 2 and result.stdout == ""
    assert "limits.stroke" in result.stderr and "neutral strut length" in result.stderr
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) <= 2


def test_evaluate_json_has_specs_and_a_failing_one_fails(sspm):
    result, report = sspm("evaluate", "case_a", "--set", "specs.excursions.z=1.0", "--json", check_json=True)
    specs = report["specs"]
    assert set(specs) == {q.name for q in QUANTITIES}
    for name, entry in specs.items():
        assert {"value", "required", "ok"} <= set(entry)
        assert entry["ok"] == (None if entry["required"] is None else (
            entry["value"] >= entry["required"] if QUANTITY[name].sense == "at least" else entry["value"] <= entry["required"]))
    z = specs["excursions.z"]
    assert z["ok"] is False and z["required"] == 1.0 and "stroke" in z["limited_by"]
    assert report["specs_summary"]["failed"] == ["excursions.z"] and report["specs_summary"]["passed"] is False
    assert "excursions.z" in result.stderr  # reported in full and named on stderr; exit 0 without --check


def test_evaluate_table_shows_step_e(sspm):
    result = sspm("evaluate", "case_a", "--set", "specs.frequency_spread=2")
    assert result.returncode == 0
    assert "Step (e)" in result.stdout and "FAIL" in result.stdout and "frequency_spread" in result.stdout


def test_evaluate_without_limits_says_what_is_needed(sspm):
    result, report = sspm("evaluate", "case_b", "--set", "limits={}", "--set", "specs={}", "--json", check_json=True)
    assert report["specs"]["workspace_volume"]["value"] is None
    assert report["specs"]["workspace_volume"]["note"] == "needs limits.stroke"
    assert report["specs"]["strut_clearance"]["note"] == "needs limits.stroke and limits.strut_diameter"
    assert report["specs"]["condition_number"]["value"] > 1
    console = Console(width=200, record=True)
    console.print(specs_table(report))
    assert "needs limits.stroke" in console.export_text()


@pytest.mark.parametrize("name", ["case_a", "case_b", "simona"])
def test_bundled_designs_meet_their_bundled_specs(name):
    config = load_config(name)
    report = specs_report(config)
    assert report["specs_summary"]["passed"], report["specs_summary"]["failed"]
    assert report["specs_summary"]["star_shaped"]


# ---------------------------------------------------------------------------------------------
# the fast evaluation against the straightforward one it replaced (issue 11, item 5)

def assert_as_reference(new, ref, tolerance=1e-9):
    gaps = reference_specs.differences(new, ref)
    worst = {key: value for key, value in gaps.items() if not value <= tolerance}
    assert not worst, worst
    for name in ref.values:  # NaN in the same places
        np.testing.assert_array_equal(np.isnan(new.values[name]), np.isnan(ref.values[name]), err_msg=name)


@pytest.mark.parametrize("name", ["case_a", "case_b", "simona"])
def test_bundled_configs_evaluate_as_the_reference(name):
    """Every value, pose, cause and underlying result of a bundled config equals the reference
    implementation's to 1e-9 relative (causes exactly)."""
    config = load_config(name)
    design = config_design(name)
    new = config_specs(config, design)
    ref = reference_specs.evaluate_specs(design, config_limits(config, design), config.specs.required(),
                                         strut_diameter=config.limits.strut_diameter,
                                         characteristic_length=config.limits.characteristic_length)
    assert_as_reference(new, ref)


def test_varied_batches_evaluate_as_the_reference(monkeypatch):
    """72 random designs of p = 3, 4, 5, with and without a joint limit, some without geometry and some
    with the neutral length outside the stroke: the same numbers (NaN in the same places), poses and
    causes as the reference, to 1e-9 relative; each batch of 12 in blocks of 5 (as a large batch is)."""
    import sspm_cli.model.specs

    monkeypatch.setattr(sspm_cli.model.specs, "BLOCK", 5)
    rng = np.random.default_rng(11)
    for design, limits, diameter in reference_specs.varied_batches(rng):
        new = evaluate_specs(design, limits, strut_diameter=diameter)
        ref = reference_specs.evaluate_specs(design, limits, strut_diameter=diameter)
        assert np.any(~design.exists) and np.any(np.isfinite(ref.values["strut_clearance"]))
        assert_as_reference(new, ref)


def test_the_quantity_table_gives_the_specs_fields_their_needs_and_the_tie_breaks():
    """Specs, Specs.NEEDS and OPTIMIZE_TIE_BREAKS are built from QUANTITIES: one entry per spec."""
    from sspm_cli.config.schema import OPTIMIZE_TIE_BREAKS, ExcursionSpecs, Specs
    from sspm_cli.model.specs import AT_LEAST, SPEC_QUANTITIES

    top = list(dict.fromkeys(q.name.split(".")[0] for q in SPEC_QUANTITIES))
    assert list(Specs.model_fields) == top
    assert [f"excursions.{axis}" for axis in ExcursionSpecs.model_fields] == [
        q.name for q in SPEC_QUANTITIES if q.name.startswith("excursions.")]
    assert "manipulability" not in Specs.model_fields  # reported, never required
    for q in SPEC_QUANTITIES:
        group, _, key = q.name.rpartition(".")
        model_field = (ExcursionSpecs if group else Specs).model_fields[key]
        assert model_field.description == q.description
        assert Specs.NEEDS.get(q.name.split(".")[0], ()) == q.needs
    assert Specs.NEEDS["strut_clearance"] == ("stroke", "strut_diameter")
    assert OPTIMIZE_TIE_BREAKS == {"strut_clearance": "max", "condition_number": "min", "global_conditioning": "max",
                                   "singularity_margin": "max", "workspace_volume": "max"}
    assert all((sense == "max") == (QUANTITY[name].sense == AT_LEAST) for name, sense in OPTIMIZE_TIE_BREAKS.items())
