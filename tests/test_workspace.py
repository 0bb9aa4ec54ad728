"""The workspace under hardware limits: closed-form rays against the full inverse kinematics, volumes
against analytic solids and Monte Carlo, excursions against hand-derived answers."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import config_design, random_designs
from sspm_cli.model.design import make_design
from sspm_cli.model.kinematics import joint_deflections, rotation_matrix, strut_lengths
from sspm_cli.model.workspace import (MotionLimits, design_ray_limits, excursions, first_exit, motion_limits,
                                      ray_limits, sphere_rule, translation_workspace, within_limits)


def unit_vectors(rng, count):
    v = rng.normal(size=(count, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def simple_design(p=3, alpha=0.15, beta=0.1, r_a=0.6, r_b=1.1, H=1.5, h=-0.2):
    return make_design(p, r_a=r_a, r_b=r_b, alpha=alpha, beta=beta, h=h, mass=300.0, Ixx=40.0, Iyy=45.0,
                       Izz=70.0, weights=np.ones(5), constraint="fixed_H", H=H)


# ---------------------------------------------------------------------------------------------
# closed-form rays == full inverse kinematics


@pytest.mark.parametrize("joint_angle", [None, 0.5])
def test_ray_reach_is_the_first_exit_of_the_full_inverse_kinematics(rng, joint_angle):
    """Just inside r* every strut and joint is within its limits (kinematics.py), just outside one is not;
    and a numerical search along the ray on the full kinematics finds the same r*."""
    design = random_designs(rng, 5)
    limits = motion_limits(design, 0.2 * design.L, joint_angle)
    u = unit_vectors(rng, 40)
    reach = design_ray_limits(design, limits, u).reach                      # (N, K)
    c = reach.T[..., None] * u[:, None, :]                                  # (K, N, 3)
    assert np.all(within_limits(design, limits, c * (1 - 1e-9), np.eye(3)))
    assert not np.any(within_limits(design, limits, c * (1 + 1e-9), np.eye(3)))

    def feasible(t):  # t (M, K, N): along each ray on the full kinematics
        return within_limits(design, limits, t[..., None] * u[:, None, :], np.eye(3))

    searched, exited = first_exit(feasible, np.full(reach.T.shape, 3.0), scan=512, rounds=6, split=10)
    assert np.all(exited)
    np.testing.assert_allclose(searched, reach.T, atol=3.0 / (512 * 10**6) * 2)


def test_joint_deflection_limit_is_the_cone_about_the_neutral_strut(rng):
    """With a tight joint limit and a wide stroke, r* is where the angle between the strut and its
    neutral direction (kinematics.joint_deflections, both joints) reaches the limit."""
    design = random_designs(rng, 3)
    limits = motion_limits(design, 0.9 * design.L, 0.2)
    u = unit_vectors(rng, 30)
    reach = design_ray_limits(design, limits, u).reach
    c = reach.T[..., None] * u[:, None, :]
    deflection = joint_deflections(design, c, np.eye(3))                    # (K, N, 2p, 2)
    binding = np.max(deflection, axis=(-2, -1))
    length = strut_lengths(design, c, np.eye(3))
    stroke_bound = (np.abs(length - limits.stroke_max[:, None]) < 1e-9) | (np.abs(length - limits.stroke_min[:, None]) < 1e-9)
    cone_bound = ~np.any(stroke_bound, axis=-1)
    assert cone_bound.mean() > 0.5
    np.testing.assert_allclose(binding[cone_bound], 0.2, atol=1e-12)
    np.testing.assert_allclose(deflection[..., 0], deflection[..., 1], atol=1e-12)  # R = I: the same angle


def test_first_exit_of_a_known_path():
    t, exited = first_exit(lambda t: t < np.array([0.3, 2.0, 0.0]), np.array([1.0, 1.0, 1.0]), scan=16,
                           rounds=3, split=10)
    assert exited.tolist() == [True, False, True]
    assert 0.3 - 1 / 16 / 1000 <= t[0] < 0.3
    assert t[1] == 1.0 and t[2] == 0.0


# ---------------------------------------------------------------------------------------------
# volumes: analytic solids


def lens_volume(R, r, d):
    """The volume of the intersection of two balls of radii R, r whose centres are d apart."""
    if d >= R + r:
        return 0.0
    if d <= abs(R - r):
        return 4.0 / 3.0 * np.pi * min(R, r) ** 3
    return np.pi * (R + r - d) ** 2 * (d * d + 2 * d * r - 3 * r * r + 2 * d * R + 6 * r * R - 3 * R * R) / (12 * d)


def two_struts(L=1.0, angle=1.0):
    """Two strut vectors of length L, ``angle`` apart: the ball centres (lower joints) are -d_i."""
    d = L * np.array([[[np.sin(angle / 2), 0.0, np.cos(angle / 2)], [-np.sin(angle / 2), 0.0, np.cos(angle / 2)]]])
    return d, 2 * L * np.sin(angle / 2)


def ray_volume(d, lo, hi, gamma, polar, radial=False):
    u, w = sphere_rule(polar)
    rays = ray_limits(d, u, np.array([lo]), np.array([hi]), gamma)
    return float((((rays.reach**3 / 3.0) if radial else rays.measure()) @ w)[0])


def test_volume_of_two_balls_is_the_lens():
    """Upper stroke only: the intersection of two balls of radius stroke_max about the lower joints
    (convex, so the radial and the full measure agree); converges as the directions increase."""
    d, distance = two_struts(1.0, 1.0)
    exact = lens_volume(1.3, 1.3, distance)
    errors = [abs(ray_volume(d, 1e-6, 1.3, None, polar, radial=True) / exact - 1) for polar in (8, 32, 128)]
    assert errors[2] < 2e-4
    assert errors[2] < errors[1] < errors[0]
    assert ray_volume(d, 1e-6, 1.3, None, 128) == pytest.approx(exact, rel=2e-4)


def test_volume_of_two_shells_by_inclusion_exclusion():
    """Both stroke limits: shell_1 and shell_2 = |O1 O2| - |I1 O2| - |O1 I2| + |I1 I2| (lenses of the outer
    and inner balls).  The set is not star-shaped (the inner balls cut holes), so the full measure of
    every ray is needed and the radial volume is smaller."""
    d, distance = two_struts(1.0, 1.2)
    lo, hi = 0.7, 1.3
    exact = (lens_volume(hi, hi, distance) - 2 * lens_volume(lo, hi, distance) + lens_volume(lo, lo, distance))
    assert ray_volume(d, lo, hi, None, 128) == pytest.approx(exact, rel=5e-4)
    assert ray_volume(d, lo, hi, None, 128, radial=True) < 0.99 * exact


def test_volume_of_a_shell_sector():
    """One strut with both stroke limits and a joint cone: the spherical shell sector about the lower
    joint, (2 pi / 3) (1 - cos gamma) (stroke_max^3 - stroke_min^3)."""
    d = np.array([[[0.0, 0.3, 0.9]]])
    L = np.linalg.norm(d)
    lo, hi, gamma = 0.8 * L, 1.25 * L, 0.5
    exact = 2 * np.pi / 3 * (1 - np.cos(gamma)) * (hi**3 - lo**3)
    errors = [abs(ray_volume(d, lo, hi, gamma, polar) / exact - 1) for polar in (16, 64, 256)]
    assert errors[2] < 1e-4 and errors[2] < errors[0]


def test_design_volume_matches_monte_carlo_on_the_full_kinematics(rng):
    """Case A with its bundled limits: the fraction of random positions within the limits (kinematics.py)
    times the box volume, 300,000 points (standard error ~0.35 %)."""
    design = config_design("case_a")
    limits = motion_limits(design, 0.30, 0.6)
    ws = translation_workspace(design, limits)
    u, _ = sphere_rule(32, design.p)
    box = 1.02 * np.max(np.abs(design_ray_limits(design, limits, u).reach[0][:, None] * u), axis=0)
    n = 300_000
    c = rng.uniform(-box, box, (n, 1, 3))
    inside = within_limits(design, limits, c, np.eye(3))
    fraction = inside.mean()
    volume = fraction * np.prod(2 * box)
    sigma = np.sqrt(fraction * (1 - fraction) / n) * np.prod(2 * box)
    assert abs(ws.volume[0] - volume) < 4 * sigma + ws.volume_error[0]
    assert ws.star_shaped[0] and ws.unreached_volume[0] == 0.0
    assert ws.volume_error[0] < 2e-3 * ws.volume[0]


def test_volume_converges_with_resolution():
    """The rule's error (against 1024 polar nodes) falls as the resolution rises (not monotonically:
    the kinks where the binding limit changes make it fluctuate), and the reported estimate
    |V(n) - V(n/2)| is of the size of the error."""
    design = config_design("case_a")
    limits = motion_limits(design, 0.30, 0.6)
    reference = translation_workspace(design, limits, 1024).volume[0]
    result = {polar: translation_workspace(design, limits, polar) for polar in (8, 96, 256)}
    error = {polar: abs(r.volume[0] / reference - 1) for polar, r in result.items()}
    assert error[96] < 1e-3 and error[256] < 1e-4
    assert error[8] > 10 * error[96] > 10 * error[256]
    assert 0.5 * error[96] < result[96].volume_error[0] / reference < 20 * error[96]


def test_symmetric_sphere_rule_equals_the_full_rule():
    """The wedge rule (C_p and mirror symmetry) gives the full rule's volume: the symmetry is real."""
    design = config_design("case_b")
    limits = motion_limits(design, 0.55, 0.6)
    full_u, full_w = sphere_rule(48)
    wedge_u, wedge_w = sphere_rule(48, design.p)
    full = (design_ray_limits(design, limits, full_u).reach ** 3 / 3) @ full_w
    wedge = (design_ray_limits(design, limits, wedge_u).reach ** 3 / 3) @ wedge_w
    assert len(wedge_u) == len(full_u) // (2 * design.p)
    np.testing.assert_allclose(wedge, full, rtol=1e-12)
    np.testing.assert_allclose(full_w.sum(), 4 * np.pi, rtol=1e-13)


def test_unlimited_joints_are_not_star_shaped():
    """Without a joint limit the stroke shells also admit the mirror image of the workspace through the
    lower-joint plane (the platform below the base); the check flags it and leaves it out of the
    volume, which equals the joint-free upper part."""
    design = config_design("case_a")
    free = translation_workspace(design, motion_limits(design, 0.30, None))
    assert not free.star_shaped[0]
    assert free.unreached_volume[0] == pytest.approx(free.volume[0], rel=1e-2)


def test_empty_workspace_when_neutral_is_out_of_stroke():
    design = config_design("case_a")
    limits = MotionLimits(stroke_min=np.array([1.9]), stroke_max=np.array([2.1]), joint_angle=0.6)
    assert translation_workspace(design, limits).volume[0] == 0.0
    assert np.all(excursions(design, limits).value == 0.0)


# ---------------------------------------------------------------------------------------------
# excursions: hand-derived answers


def test_z_excursion_is_set_by_the_stroke_exactly():
    """Heave moves every strut alike: |d + z e_z|^2 = chord^2 + (H + z)^2, so up to
    z = sqrt(max^2 - chord^2) - H and down to H - sqrt(min^2 - chord^2)."""
    design = simple_design()
    lo, hi = 1.45, 1.95
    chord_sq = design.L[0] ** 2 - design.H[0] ** 2
    up = np.sqrt(hi**2 - chord_sq) - design.H[0]
    down = design.H[0] - np.sqrt(lo**2 - chord_sq)
    result = excursions(design, motion_limits(design, (lo, hi), None))
    assert result.reach[0, 2] == pytest.approx(up, rel=1e-12)
    assert result.reach[0, 8] == pytest.approx(down, rel=1e-12)
    assert result.value[0, 2] == pytest.approx(min(up, down), rel=1e-12)
    assert result.sign[0, 2] == (1.0 if up < down else -1.0)


def test_z_excursion_set_by_the_joint_angle():
    """With a wide stroke, heave stops where the strut has turned by the joint limit from its neutral
    inclination atan(chord / H): up to chord / tan(atan(chord/H) - gamma) - H ... """
    design = simple_design()
    gamma = 0.15
    chord = np.sqrt(design.L[0] ** 2 - design.H[0] ** 2)
    neutral = np.arctan2(chord, design.H[0])
    up = chord / np.tan(neutral - gamma) - design.H[0]
    down = design.H[0] - chord / np.tan(neutral + gamma)
    result = excursions(design, motion_limits(design, 0.95 * design.L[0], gamma))
    np.testing.assert_allclose(result.reach[0, [2, 8]], [up, down], rtol=1e-12)


def test_yaw_excursion_is_set_by_the_stroke_exactly():
    """Yaw by phi turns the angular gap of strut 1 from g = pi/p - alpha - beta to g + phi, so it reaches
    the maximum stroke at cos(g + phi) = (r_a^2 + r_b^2 + H^2 - max^2) / (2 r_a r_b) (the shortening
    strut stays above its minimum, which is below sqrt((r_a - r_b)^2 + H^2))."""
    design = simple_design()
    r_a, r_b, H = design.r_a[0], design.r_b[0], design.H[0]
    gap = np.pi / 3 - design.alpha[0] - design.beta[0]
    lo, hi = 0.9 * np.sqrt((r_a - r_b) ** 2 + H**2), 1.08 * design.L[0]
    phi = np.arccos((r_a**2 + r_b**2 + H**2 - hi**2) / (2 * r_a * r_b)) - gap
    result = excursions(design, motion_limits(design, (lo, hi), None))
    np.testing.assert_allclose(result.reach[0, [5, 11]], phi, atol=2e-7)
    # at the reported limit the longest strut is at the stroke, to the search resolution
    longest = strut_lengths(design, np.zeros(3), rotation_matrix(np.array([0.0, 0.0, result.reach[0, 5]]))).max()
    assert longest <= hi and longest == pytest.approx(hi, abs=1e-6)


def test_rotation_excursions_on_the_full_kinematics(rng):
    """For random designs, each rotational excursion is within the limits and a hair beyond is not."""
    design = random_designs(rng, 4)
    limits = motion_limits(design, 0.15 * design.L, 0.5)
    result = excursions(design, limits)
    axes = np.concatenate([np.eye(3), -np.eye(3)])
    angle = np.concatenate([result.reach[:, 3:6], result.reach[:, 9:12]], axis=-1).T  # (6, N)
    R_in = rotation_matrix(angle[..., None] * axes[:, None, :])
    R_out = rotation_matrix((angle + 1e-6)[..., None] * axes[:, None, :])
    assert np.all(within_limits(design, limits, np.zeros(3), R_in))
    assert not np.any(within_limits(design, limits, np.zeros(3), R_out))


def test_batch_equals_one_by_one(rng):
    """One design of a batch gives the same workspace as alone (single code path)."""
    design = random_designs(rng, 3)
    limits = motion_limits(design, 0.2 * design.L, 0.5)
    whole = translation_workspace(design, limits, 24)
    for i in range(3):
        alone = design.take([i])
        one = translation_workspace(alone, motion_limits(alone, 0.2 * alone.L, 0.5), 24)
        assert one.volume[0] == pytest.approx(whole.volume[i], rel=1e-12)
