"""The step (e) evaluation as it was before the batched speed-up (issue 11, item 5), kept verbatim as
the reference the fast product code is held to (tests/test_specs.py, benchmarks/bench_specs.py).

Straightforward array code: every sample pose gets its own SVD, every strut pair its segment distance,
every rotational excursion the full inverse kinematics at all scan points.  Not used by the product.
Imports only numpy and the product helpers the speed-up left unchanged (the Jacobian at a pose, the
SVD, the ray closed forms, the sample poses).
"""

from __future__ import annotations

import numpy as np

from sspm_cli.model.design import Design
from sspm_cli.model.geometry import joint_points
from sspm_cli.model.kinematics import pose_points, rotation_matrix
from sspm_cli.model.specs import (AXES, QUANTITIES, QUANTITY, SAMPLE_POLAR, SAMPLE_RADIAL, SpecEvaluation, accuracy,
                            condition_number, frequency_spread, homogenised, manipulability, pose_jacobian,
                            singular_values, workspace_samples)
from sspm_cli.model.workspace import (MAX_ROTATION, VOLUME_POLAR, Excursions, MotionLimits, TranslationWorkspace,
                                binding_limit, design_ray_limits, neutral_within, pose_from_vector, sphere_rule,
                                within_limits)


# ---------------------------------------------------------------------------------------------
# segments


def _dot(u, v):
    return np.einsum("...i,...i->...", u, v)


def segment_distance(p1, q1, p2, q2):
    p1, q1, p2, q2 = (np.asarray(x, dtype=float) for x in (p1, q1, p2, q2))
    d1 = q1 - p1
    d2 = q2 - p2
    r = p1 - p2
    a = _dot(d1, d1)
    e = _dot(d2, d2)
    b = _dot(d1, d2)
    c = _dot(d1, r)
    f = _dot(d2, r)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s_line = np.where(denom > 0, np.clip((b * f - c * e) / np.where(denom > 0, denom, 1.0), 0.0, 1.0), 0.0)
    t_line = np.clip((b * s_line + f) / e, 0.0, 1.0)
    s = np.stack([s_line, np.zeros_like(a), np.ones_like(a), np.clip(-c / a, 0.0, 1.0), np.clip((b - c) / a, 0.0, 1.0)])
    t = np.stack([t_line, np.clip(f / e, 0.0, 1.0), np.clip((b + f) / e, 0.0, 1.0), np.zeros_like(a), np.ones_like(a)])
    distance = np.linalg.norm(r + s[..., None] * d1 - t[..., None] * d2, axis=-1)
    best = np.argmin(distance, axis=0)[None]
    return tuple(np.take_along_axis(x, best, axis=0)[0] for x in (distance, s, t))


# ---------------------------------------------------------------------------------------------
# workspace


def first_exit(feasible, upper, scan: int = 256, rounds: int = 4, split: int = 16):
    upper = np.asarray(upper, dtype=float)
    steps = np.arange(1, scan + 1) / scan
    t = upper * steps.reshape((-1,) + (1,) * upper.ndim)
    inside = feasible(t)
    exited = ~np.all(inside, axis=0)
    first_out = np.argmin(inside, axis=0)
    width = upper / scan
    low = np.where(exited, first_out * width, upper)
    fractions = (np.arange(1, split) / split).reshape((-1,) + (1,) * upper.ndim)
    for _ in range(rounds):
        width = width / split
        trial = low + fractions * width * split
        inside = feasible(np.where(exited, trial, 0.0))
        steps_inside = np.argmin(np.concatenate([inside, np.zeros_like(inside[:1])], axis=0), axis=0)
        low = np.where(exited, low + steps_inside * width, upper)
    return low, exited


def _volumes(design: Design, limits: MotionLimits, polar: int):
    u, w = sphere_rule(polar, design.p)
    rays = design_ray_limits(design, limits, u)
    return u, w, rays.reach, rays.measure()


def translation_workspace(design: Design, limits: MotionLimits, polar: int = VOLUME_POLAR) -> TranslationWorkspace:
    u, w, reach, measure = _volumes(design, limits, polar)
    _, w_coarse, reach_coarse, _ = _volumes(design, limits, max(polar // 2, 2))
    radial = reach**3 / 3.0
    volume = radial @ w
    beyond = measure - radial
    star = np.all(beyond <= 1e-9 * np.maximum(measure, 1e-300), axis=-1)
    nearest = np.argmin(reach, axis=-1)
    return TranslationWorkspace(volume=volume, volume_error=np.abs(volume - (reach_coarse**3 / 3.0) @ w_coarse),
                                unreached_volume=np.maximum(beyond, 0.0) @ w, star_shaped=star,
                                min_reach=np.take_along_axis(reach, nearest[:, None], -1)[:, 0],
                                min_reach_direction=u[nearest], directions=len(u))


def excursions(design: Design, limits: MotionLimits, scan: int = 96, rounds: int = 5, split: int = 12) -> Excursions:
    translations = np.concatenate([np.eye(3), -np.eye(3)])
    reach_t = design_ray_limits(design, limits, translations).reach
    axes = np.concatenate([np.eye(3), -np.eye(3)])

    def feasible(angle):
        c, R = np.zeros(3), rotation_matrix(angle[..., None] * axes[:, None, :])
        return within_limits(design, limits, c, R)

    upper = np.full((6, design.size), MAX_ROTATION)
    angle, exited = first_exit(feasible, upper, scan, rounds, split)
    ok = neutral_within(design, limits)
    reach_r = np.where(ok[:, None], angle.T, 0.0)
    reach = np.concatenate([reach_t[:, :3], reach_r[:, :3], reach_t[:, 3:], reach_r[:, 3:]], axis=-1)
    unlimited = np.concatenate([np.zeros((design.size, 3), bool), ~exited.T[:, :3] & ok[:, None],
                                np.zeros((design.size, 3), bool), ~exited.T[:, 3:] & ok[:, None]], axis=-1)
    plus, minus = reach[:, :6], reach[:, 6:]
    return Excursions(reach=reach, value=np.minimum(plus, minus), sign=np.where(minus < plus, -1.0, 1.0),
                      unlimited=unlimited)


# ---------------------------------------------------------------------------------------------
# specs


def strut_pairs(struts: int):
    return np.triu_indices(struts, k=1)


def strut_distances(design: Design, c, R):
    a, b = joint_points(design)
    upper = pose_points(a, np.asarray(c, dtype=float)[..., None, :], np.asarray(R, dtype=float)[..., None, :, :])
    b = np.broadcast_to(b, upper.shape)
    i, j = strut_pairs(design.struts)
    return segment_distance(b[..., i, :], upper[..., i, :], b[..., j, :], upper[..., j, :])[0]


def _take(array, index):
    return array[index, np.arange(array.shape[1])]


def _binding(design: Design, limits: MotionLimits, pose):
    c, R = pose_from_vector(pose)
    strut, limit = binding_limit(design, limits, c, R)
    return {"strut": strut, "limit": limit}


def evaluate_specs(design: Design, limits: MotionLimits | None = None, required: dict | None = None,
                   strut_diameter: float | None = None, characteristic_length=None,
                   volume_polar: int | None = None, sample_polar: int = SAMPLE_POLAR,
                   sample_radial: int = SAMPLE_RADIAL) -> SpecEvaluation:
    n = design.size
    required = dict(required or {})
    unknown = set(required) - set(QUANTITY)
    if unknown:
        raise ValueError(f"unknown specs: {sorted(unknown)}")
    L_c = design.r_a if characteristic_length is None else np.broadcast_to(
        np.asarray(characteristic_length, dtype=float), (n,))
    neutral = np.zeros((n, 6))
    values, poses, causes = {}, {}, {}

    sigma0 = singular_values(homogenised(pose_jacobian(design, np.zeros(3), np.eye(3)), L_c))
    for name, value in (("condition_number", condition_number(sigma0)), ("manipulability", manipulability(sigma0)),
                        ("accuracy", accuracy(sigma0))):
        values[name], poses[name], causes[name] = value, neutral, {"text": "at neutral"}
    values["frequency_spread"], modes = frequency_spread(design)
    poses["frequency_spread"], causes["frequency_spread"] = neutral, {"modes": modes}

    missing = {}
    workspace = excursion_result = samples = None
    if limits is None:
        for q in QUANTITIES:
            if q.needs:
                values[q.name], poses[q.name] = np.full(n, np.nan), np.full((n, 6), np.nan)
                missing[q.name] = q.needs
    else:
        ok = neutral_within(design, limits)
        workspace = translation_workspace(design, limits, **({"polar": volume_polar} if volume_polar else {}))
        nearest = np.concatenate([workspace.min_reach[:, None] * workspace.min_reach_direction, np.zeros((n, 3))], -1)
        values["workspace_volume"], poses["workspace_volume"] = workspace.volume, nearest
        causes["workspace_volume"] = _binding(design, limits, nearest)
        excursion_result = excursions(design, limits)
        ends = excursion_result.limiting_pose()
        binding = _binding(design, limits, np.moveaxis(ends, 1, 0))
        rotation_free = excursion_result.unlimited.reshape(n, 2, 6)
        for k, axis in enumerate(AXES):
            name = f"excursions.{axis}"
            values[name], poses[name] = excursion_result.value[:, k], ends[:, k]
            free = np.where(excursion_result.sign[:, k] > 0, rotation_free[:, 0, k], rotation_free[:, 1, k])
            causes[name] = {"strut": binding["strut"][k], "limit": binding["limit"][k], "unlimited": free}
        samples = workspace_samples(design, limits, excursion_result, sample_polar, sample_radial)
        c, R = pose_from_vector(samples.pose)
        sigma = singular_values(homogenised(pose_jacobian(design, c, R), L_c))
        inverse_cond = 1.0 / condition_number(sigma)
        with np.errstate(invalid="ignore", divide="ignore"):
            gci = np.sum(samples.weight * inverse_cond, axis=0) / np.sum(samples.weight, axis=0)
        worst = np.argmin(np.where(samples.weight > 0, inverse_cond, np.inf), axis=0)
        values["global_conditioning"], poses["global_conditioning"] = gci, _take(samples.pose, worst)
        causes["global_conditioning"] = {"text": "largest cond"}
        lowest = np.argmin(sigma[..., -1], axis=0)
        values["singularity_margin"] = _take(sigma[..., -1], lowest)
        poses["singularity_margin"], causes["singularity_margin"] = _take(samples.pose, lowest), {"text": "smallest sigma_min"}
        if strut_diameter is None:
            values["strut_clearance"], poses["strut_clearance"] = np.full(n, np.nan), np.full((n, 6), np.nan)
            missing["strut_clearance"] = ("strut_diameter",)
        else:
            distance = strut_distances(design, c, R)
            pair = np.argmin(distance, axis=-1)
            closest = np.take_along_axis(distance, pair[..., None], -1)[..., 0]
            where = np.argmin(closest, axis=0)
            i, j = strut_pairs(design.struts)
            best = _take(pair, where)
            values["strut_clearance"] = _take(closest, where) - strut_diameter
            poses["strut_clearance"] = _take(samples.pose, where)
            causes["strut_clearance"] = {"pair": np.stack([i[best], j[best]], axis=-1)}
        for name in ("global_conditioning", "singularity_margin", "strut_clearance"):
            values[name] = np.where(ok, values[name], np.nan)
    return SpecEvaluation(values=values, poses=poses, causes=causes, required=required,
                          characteristic_length=np.asarray(L_c, dtype=float), limits=limits,
                          strut_diameter=strut_diameter, workspace=workspace, excursions=excursion_result,
                          samples=samples, missing=missing)


# ---------------------------------------------------------------------------------------------
# agreement of two evaluations


def relative_difference(x, y, axis=None):
    """Elementwise ``|x - y| / max(|x|, |y|)`` (the scale taken over ``axis`` when given, e.g. a pose
    vector's largest entry); 0 where both are equal (infinities too) or both NaN, inf where only one is
    NaN."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    scale = np.maximum(np.abs(x), np.abs(y))
    if axis is not None:
        scale = np.broadcast_to(np.max(np.where(np.isfinite(scale), scale, 0.0), axis=axis, keepdims=True), x.shape)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.abs(x - y) / scale
    out = np.where((x == y) | (np.isnan(x) & np.isnan(y)), 0.0, out)
    return np.where(np.isnan(x) != np.isnan(y), np.inf, np.nan_to_num(out, nan=np.inf))


def differences(new: SpecEvaluation, ref: SpecEvaluation) -> dict:
    """name -> the largest relative difference of everything two evaluations report: values, poses (relative
    to each pose vector's largest entry), causes (0 when equal, inf when not), the workspace, excursions and
    samples."""
    out = {}
    for name in ref.values:
        out[f"value {name}"] = np.max(relative_difference(new.values[name], ref.values[name]))
        out[f"pose {name}"] = np.max(relative_difference(new.poses[name], ref.poses[name], axis=-1))
    for name, cause in ref.causes.items():
        for key, value in cause.items():
            same = value == new.causes[name][key] if key == "text" else np.array_equal(value, new.causes[name][key])
            out[f"cause {name} {key}"] = 0.0 if same else np.inf
    if ref.workspace is not None:
        for key in ("volume", "volume_error", "unreached_volume", "min_reach"):
            out[f"workspace {key}"] = np.max(relative_difference(getattr(new.workspace, key), getattr(ref.workspace, key)))
        for key in ("star_shaped", "min_reach_direction", "directions"):
            out[f"workspace {key}"] = 0.0 if np.array_equal(getattr(new.workspace, key), getattr(ref.workspace, key)) else np.inf
        for key in ("reach", "value", "sign"):
            out[f"excursions {key}"] = np.max(relative_difference(getattr(new.excursions, key), getattr(ref.excursions, key)))
        out["excursions unlimited"] = 0.0 if np.array_equal(new.excursions.unlimited, ref.excursions.unlimited) else np.inf
        out["samples pose"] = np.max(relative_difference(new.samples.pose, ref.samples.pose, axis=-1))
        out["samples weight"] = np.max(relative_difference(new.samples.weight, ref.samples.weight))
    return {key: float(value) for key, value in out.items()}


def varied_batches(rng, per_batch: int = 12):
    """Random batches ``(design, limits, strut_diameter)`` for p = 3, 4, 5, each with and without a joint
    limit: varied radii, angles, heights and strokes, a sixth of the designs without geometry (L shorter
    than the chord) and some whose neutral length is outside the stroke."""
    from sspm_cli.model.design import make_design
    from sspm_cli.model.workspace import motion_limits

    out = []
    for p in (3, 4, 5):
        for joint_angle in (None, float(rng.uniform(0.3, 1.2))):
            size = per_batch
            Ixx = rng.uniform(20, 60, size)
            Iyy = rng.uniform(20, 60, size)
            r_a, r_b = rng.uniform(0.3, 1.5, size), rng.uniform(0.6, 1.6, size)
            alpha = rng.uniform(0.0, 0.9, size) * np.pi / p
            beta = rng.uniform(0.0, 0.9, size) * np.pi / p
            chord = np.sqrt(r_a**2 + r_b**2 - 2 * r_a * r_b * np.cos(np.pi / p - alpha - beta))
            H = rng.uniform(0.6, 2.5, size)
            L = np.sqrt(chord**2 + H**2)
            L[::6] = 0.8 * chord[::6]                                          # no geometry
            design = make_design(p, r_a=r_a, r_b=r_b, alpha=alpha, beta=beta, h=rng.uniform(-0.6, 0.6, size),
                                 mass=rng.uniform(50, 800, size), Ixx=Ixx, Iyy=Iyy,
                                 Izz=rng.uniform(0.6, 1.6, size) * (Ixx + Iyy) / 2,
                                 weights=rng.uniform(0.05, 1.0, (size, 5)), constraint="fixed_L", L=L)
            stroke = rng.uniform(0.05, 0.35, size) * L
            lo = L - stroke * rng.uniform(0.5, 1.5, size)
            hi = L + stroke * rng.uniform(0.5, 1.5, size)
            lo[3::7] = L[3::7] + 0.1 * stroke[3::7]                            # neutral below the stroke
            hi[3::7] = lo[3::7] + stroke[3::7]
            out.append((design, motion_limits(design, (lo, hi), joint_angle), float(rng.uniform(0.02, 0.12))))
    return out
