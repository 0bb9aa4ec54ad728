"""``sspm export --format mjcf`` checked in MuJoCo (``pip install .[mujoco]``; skipped only without it).

The exported file is loaded by MuJoCo and MuJoCo's own model is compared with sspm's:

- the joint-space mass matrix (``mj_fullM``), joint damping (``dof_damping``) and joint stiffness
  (``jnt_stiffness``) projected through the null space of MuJoCo's constraint Jacobian ``efc_J``
  (every leg coordinate follows from the platform twist; the SPS strut spins are condensed out with
  the damping, where they settle) give ``B`` and ``K = k J^T J`` to round-off, and ``M`` to the order
  of the strut mass (the model's stated bound);
- at a moved pose (the legs assembled onto it) the same projection gives sspm's ``B(pose)`` and
  ``K(pose)``: each joint axis is fixed in the body docs/model.md says carries it;
- the eigenvalues of MuJoCo's linearised step (``mjd_transitionFD``, ``s = log(mu) / dt``) contain
  sspm's twelve damped roots;
- a free response from a small displacement along one mode follows ``sspm simulate`` for one second.

Tolerances (docs/commands/export.md): the struts' mass moves each root by at most half the model's
``mass_bound`` relative (``|ds| / |s| <= 1/2 max eig(M^-1 dM)``); measured 3.5e-5 with the default
``mass_bound`` 5e-4, so roots to 2.5e-4 of ``|s|``.  The decay rates ``Re s`` (damping ratios near 4e-4)
also see the welds' soft-constraint damping (time constant 2e-4 s, damping ratio 1): measured 3 % of
themselves, tolerance 6 %.  Over one second a frequency error ``dw`` drifts the phase by ``dw * 1 s``
(at most 3.5e-5 * 222 rad/s = 0.8 % of the amplitude at the default strut mass; measured 0.25 %):
tolerance 2 % of the initial modal amplitude, and 10 % of the other modes' cross-talk peak (measured 4 %).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import linear_sum_assignment

from sspm_cli.config.load import load_config
from sspm_cli.config.resolve import design_from_config
from sspm_cli.model.dynamics import damped_modes, dense_matrices
from sspm_cli.model.evaluate import evaluate
from sspm_cli.render.mjcf_files import mjcf_text
from sspm_cli.studies.mjcf import mjcf_model

mujoco = pytest.importorskip("mujoco")

#: One design of every limb type, unequal weights, 6 and 8 struts.
DESIGNS = {
    "UCU": ("case_a", "damping.weights=[0.3, 1.7, 0.9, 2.1, 0.6]"),
    "UPS": ("case_a", "limb=UPS", "damping.weights=[0.3, 1.7, 0.9, 0.9, 0.9]"),
    "SPU": ("case_a", "limb=SPU", "damping.weights=[0.6, 0.6, 0.9, 2.1, 0.6]"),
    "SPS": ("case_a", "limb=SPS", "damping.weights=[0.6, 0.6, 1.5, 1.5, null]"),
    "UCU, 8 struts": ("case_b", "legs.stiffness=2e6", "struts=8", "geometry.alpha=0.3", "geometry.beta=0.2",
                      "damping.weights=[1.0, 0.2, 0.5, 1.5, 0.0]"),
    "SPS, 8 struts": ("case_a", "limb=SPS", "struts=8", "geometry.alpha=0.3", "geometry.beta=0.2",
                      "damping.weights=[2.0, 2.0, 0.5, 0.5, null]"),
}


def load(name, **options):
    config = load_config(DESIGNS[name][0], list(DESIGNS[name][1:]))
    description = mjcf_model(config, **options)
    return config, description, mujoco.MjModel.from_xml_string(mjcf_text(description))


def sspm_matrices(config):
    evaluation = evaluate(design_from_config(config))
    M, B, K = (X[0] for X in dense_matrices(evaluation, config.legs.stiffness))
    return evaluation, M, B, K


def null_space_maps(model):
    """The platform twist's map onto every joint rate through the null space of ``efc_J``, with any
    internal motion (the SPS strut spins) settled where the damping puts it; and the internal basis."""
    model.opt.jacobian = mujoco.mjtJacobian.mjJAC_DENSE
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    jacobian = data.efc_J[: data.nefc * model.nv].reshape(data.nefc, model.nv)
    null = scipy.linalg.null_space(jacobian, rcond=1e-10)
    platform = null[:6]                                    # the free joint's dofs: [v_COG, omega]
    P = null @ np.linalg.pinv(platform)
    Z = null @ scipy.linalg.null_space(platform)           # motions that leave the platform still
    B = np.diag(model.dof_damping)
    if Z.shape[1]:
        P = P - Z @ np.linalg.solve(Z.T @ B @ Z, Z.T @ B @ P)
    return data, jacobian, P, Z


def joint_matrices(model, data):
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    K = np.zeros((model.nv, model.nv))
    for j in range(model.njnt):
        if int(model.jnt_type[j]) in (int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_HINGE)):
            K[model.jnt_dofadr[j], model.jnt_dofadr[j]] = model.jnt_stiffness[j]
    return M, np.diag(model.dof_damping), K


def relative(X, Y):
    return np.max(np.abs(X - Y)) / np.max(np.abs(Y))


@pytest.mark.parametrize("name", list(DESIGNS))
def test_the_file_loads_and_the_projected_matrices_are_sspms(name):
    config, description, model = load(name)
    struts = config.struts
    assert model.neq == struts and model.nbody == 1 + 1 + 3 * struts and model.nu == 0
    data, jacobian, P, Z = null_space_maps(model)
    assert np.linalg.matrix_rank(jacobian) == 6 * struts           # every weld independent
    assert Z.shape[1] == (struts if config.limb == "SPS" else 0)   # only SPS struts spin freely
    M_joint, B_joint, K_joint = joint_matrices(model, data)
    evaluation, M, B, K = sspm_matrices(config)
    assert relative(P.T @ B_joint @ P, B) < 1e-8
    assert relative(P.T @ K_joint @ P, K) < 1e-8
    change = np.max(np.abs(np.linalg.eigvals(np.linalg.solve(M, P.T @ M_joint @ P - M))))
    assert 1e-3 * description.mass_bound < change <= description.mass_bound < 1e-3
    heavier = load(name, strut_mass=10 * description.strut_mass)[2]
    data, _, P, _ = null_space_maps(heavier)
    change_10 = np.max(np.abs(np.linalg.eigvals(np.linalg.solve(M, P.T @ joint_matrices(heavier, data)[0] @ P - M))))
    assert change_10 == pytest.approx(10 * change, rel=1e-6)       # the change is the struts' mass


def mujoco_roots(model):
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    A = np.zeros((2 * model.nv, 2 * model.nv))
    mujoco.mjd_transitionFD(model, data, 1e-6, True, A, None, None, None)
    return np.log(np.linalg.eigvals(A).astype(complex)) / model.opt.timestep


@pytest.mark.parametrize("name", ["UCU", "SPS", "UCU, 8 struts"])
def test_mujocos_linearisation_has_sspms_damped_roots(name):
    config, description, model = load(name)
    modes = damped_modes(evaluate(design_from_config(config)), config.legs.stiffness).exact
    ours = np.concatenate([modes.eigenvalues[0], modes.partners[0]])
    roots = mujoco_roots(model)
    distance = np.abs(ours[:, None] - roots[None, :])
    rows, columns = linear_sum_assignment(distance)
    assert np.max(distance[rows, columns] / np.abs(ours[rows])) < 0.5 * description.mass_bound
    assert np.allclose(roots[columns].real, ours[rows].real, rtol=0.06, atol=0)
    others = np.delete(roots, columns)
    # the legs' and welds' own motions: stable and far above the platform's (or the SPS spins' zero)
    assert np.all(others.real < 1e-6) and np.all((np.abs(others) > 10 * np.abs(ours).max()) | (np.abs(others) < 1e-6))


def platform_pose(data):
    """The payload's pose [x, y, z, rx, ry, rz] (position of the COG, rotation vector)."""
    rotation = np.zeros(3)
    mujoco.mju_quat2Vel(rotation, data.qpos[3:7], 1.0)
    return np.concatenate([data.qpos[:3], rotation])


def test_a_free_response_in_mujoco_follows_sspm_simulate():
    """From a small displacement along the first (y, rx) mode (every leg coordinate where the constraints
    put it, every velocity 0), one second of MuJoCo against ``sspm simulate`` of the same design."""
    from sspm_cli.studies.simulate import simulate_configs

    config, description, model = load("UCU")
    mode = 1
    _, times, responses = simulate_configs([config], mode, 1.0)
    basis = evaluate(design_from_config(config)).basis
    U = basis.mass_normalised_U()[0] / np.sqrt(basis.eigenvalues[0])[None, :]   # eq. 14, as sspm simulate
    scale = 1e-5 / np.linalg.norm(U[:, mode])                                    # 10 um: linear
    data, _, P, _ = null_space_maps(model)
    mujoco.mj_integratePos(model, data.qpos, P @ (scale * U[:, mode]), 1.0)
    data.qvel[:] = 0.0
    steps = round(times[-1] / model.opt.timestep)
    poses = [platform_pose(data)]
    for _ in range(steps):
        mujoco.mj_step(model, data)
        poses.append(platform_pose(data))
    step_times = np.arange(steps + 1) * model.opt.timestep
    x = np.stack([np.interp(times, step_times, column) for column in np.array(poses).T], axis=-1)
    q = np.linalg.solve(U, x.T).T / scale
    expected = responses[0].q[0]
    assert times[-1] == 1.0 and q.shape == expected.shape
    assert np.max(np.abs(q - expected)) < 0.02
    # the other modes' cross-talk is resolved as well, not only the excited mode
    others = np.delete(np.arange(6), mode)
    assert np.max(np.abs(q[:, others] - expected[:, others])) < 0.1 * np.max(np.abs(expected[:, others]))


def test_the_cli_writes_a_file_mujoco_loads_with_its_actuators_and_its_source(sspm, tmp_path):
    out = tmp_path / "model"
    result, report = sspm("export", "case_a", "--format", "mjcf", "--actuators", "--out", str(out), "--json",
                          check_json=True)
    assert report["files"] == [str(out / "case_a.xml")] and sorted(out.iterdir()) == [out / "case_a.xml"]
    text = (out / "case_a.xml").read_text()
    from sspm_cli import __version__

    assert f"sspm {__version__}" in text and "config: case_a" in text and '"alpha": 0.2343' in text
    model = mujoco.MjModel.from_xml_path(report["files"][0])
    assert model.nu == 6 and report["actuators"] == [f"leg{i}_slide" for i in range(6)]
    assert [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, model.actuator_trnid[i, 0]) for i in range(6)] \
        == report["actuators"]
    assert report["strut_mass_kg"] > 0 and report["mass_matrix_change_bound"] == pytest.approx(5e-4)
    # sensors: the strut length errors and rates, the payload's pose and twist
    data = mujoco.MjData(model)
    data.ctrl[:] = 50.0
    mujoco.mj_step(model, data, 20)
    mujoco.mj_forward(model, data)                      # sensors at the current state
    extension = data.sensor("leg3_extension").data[0]
    assert extension == data.joint("leg3_slide").qpos[0] != 0
    assert np.array_equal(data.sensor("payload_position").data, data.qpos[:3])
    assert model.nsensor == 2 * 6 + 4 and "check it with python -c" in report["check"]


def test_without_mujoco_the_report_says_how_to_check_the_file(monkeypatch):
    import importlib.util

    from sspm_cli.reports.mjcf import mujoco_check

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "mujoco" else real(name, *a))
    line = mujoco_check("out/case_a.xml")
    assert line.startswith("mujoco is not installed (pip install 'sspm[mujoco]')")
    assert "mujoco.MjModel.from_xml_path('out/case_a.xml')" in line


@pytest.mark.parametrize("args, message", [
    (("case_b", "--format", "mjcf"), "legs.stiffness is not set"),
    (("case_a", "--format", "mjcf", "--strut-mass", "0"), "--strut-mass 0: give the mass of each strut"),
    (("case_a", "--strut-mass", "0.1"), "--strut-mass is for --format mjcf"),
    (("case_a", "--actuators"), "--actuators is for --format mjcf"),
])
def test_the_cli_refuses_bad_mjcf_input_in_one_line(sspm, tmp_path, args, message):
    from helpers import assert_bad_input

    assert_bad_input(sspm("export", *args, "--out", str(tmp_path / "out")), message, tmp_path / "out")


def test_the_docs_example_drives_the_model(tmp_path, monkeypatch):
    """The MuJoCo example of docs/commands/export.md: 100 N in every strut heaves the platform towards
    K^-1 J^T f."""
    from pathlib import Path

    from sspm_cli.model.matrices import strut_jacobian

    text = (Path(__file__).parents[1] / "docs" / "commands" / "export.md").read_text()
    blocks = [block.split("```", 1)[0] for block in text.split("```python\n")[1:]]
    (code,) = [block for block in blocks if block.startswith("import mujoco")]
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(code, "docs/commands/export.md", "exec"), namespace)
    data, model = namespace["data"], namespace["model"]
    assert model.nu == 6                                 # --actuators: one force per strut
    assert (tmp_path / "case_a.xml").exists() and data.time == pytest.approx(0.2)
    config = load_config("case_a")
    design = design_from_config(config)
    J = strut_jacobian(design)[0]
    static = np.linalg.solve(config.legs.stiffness * J.T @ J, J.T @ np.full(6, 100.0))
    assert static[2] > 0 and np.allclose(static[[0, 1, 3, 4, 5]], 0, atol=1e-12)
    heave = data.qpos[2]
    assert 0 < heave < 2.05 * static[2]                  # a lightly damped step: between 0 and twice static
    assert np.max(np.abs(data.qpos[:2])) < 1e-6 * heave  # symmetric loads: no sideways motion


def assemble(model, pose, iterations=30):
    """MuJoCo data with the payload at ``pose`` [x, y, z, rx, ry, rz] and every leg coordinate closing
    its weld (Newton steps on the welds' residuals ``efc_pos`` through ``efc_J``, the payload held)."""
    model.opt.jacobian = mujoco.mjtJacobian.mjJAC_DENSE
    data = mujoco.MjData(model)
    angle = np.linalg.norm(pose[3:])
    mujoco.mju_axisAngle2Quat(data.qpos[3:7], pose[3:] / angle, angle)
    data.qpos[:3] = pose[:3]
    for _ in range(iterations):
        mujoco.mj_forward(model, data)
        jacobian = data.efc_J[: data.nefc * model.nv].reshape(data.nefc, model.nv)
        step = np.zeros(model.nv)
        step[6:] = -np.linalg.lstsq(jacobian[:, 6:], data.efc_pos[: data.nefc], rcond=None)[0]
        mujoco.mj_integratePos(model, data.qpos, step, 1.0)
    mujoco.mj_forward(model, data)
    assert np.max(np.abs(data.efc_pos[: data.nefc])) < 1e-12
    return data


@pytest.mark.parametrize("name", ["UCU", "UPS", "SPU", "SPS"])
def test_at_a_moved_pose_mujocos_damping_is_sspms_each_axis_fixed_in_its_body(name):
    """Away from neutral the U axes are no longer where A6/A9 would rebuild them: each stays in the body
    that carries it (docs/model.md, "The model at a moved pose").  MuJoCo's joints, assembled at a moved
    pose, give sspm's ``B(pose)`` and ``K(pose)``."""
    from sspm_cli.model.kinematics import rotation_matrix
    from sspm_cli.model.pose import pose_rows

    config, _, model = load(name)
    pose = np.array([0.03, -0.02, 0.04, 0.05, -0.08, 0.1])
    data = assemble(model, pose)
    jacobian = data.efc_J[: data.nefc * model.nv].reshape(data.nefc, model.nv)
    null = scipy.linalg.null_space(jacobian, rcond=1e-10)
    P, Z = null @ np.linalg.pinv(null[:6]), null @ scipy.linalg.null_space(null[:6])
    B_joint = np.diag(model.dof_damping)
    if Z.shape[1]:
        P = P - Z @ np.linalg.solve(Z.T @ B_joint @ Z, Z.T @ B_joint @ P)
    # sspm's twist [v_COG, omega] in the base frame; the free joint's angular rates are in the payload frame
    P = P @ scipy.linalg.block_diag(np.eye(3), rotation_matrix(pose[3:]).T)
    design = design_from_config(config)
    rows = pose_rows(design, pose[None, None, :])
    assert relative(P.T @ B_joint @ P, rows.B[0, 0]) < 1e-8
    assert relative(P.T @ joint_matrices(model, data)[2] @ P, config.legs.stiffness * rows.K_unit[0, 0]) < 1e-8
    assert relative(pose_rows(design, np.zeros((1, 1, 6))).B[0, 0], rows.B[0, 0]) > 1e-2   # the pose matters
