"""The ``sspm export --format mjcf`` report, made from a :class:`~sspm_cli.studies.mjcf.MjcfModel`: what
the file models, the masses it adds, and how to check it in MuJoCo."""

from __future__ import annotations

import importlib.util

from ..studies.mjcf import MjcfModel


def mujoco_check(path) -> str:
    """How to check the file: MuJoCo loads it (with or without the ``mujoco`` extra installed)."""
    command = f"python -c \"import mujoco; mujoco.MjModel.from_xml_path('{path}')\""
    if importlib.util.find_spec("mujoco") is None:
        return f"mujoco is not installed (pip install 'sspm[mujoco]'); then check the file with {command}"
    return f"check it with {command}; to view and drive it in MuJoCo's viewer see docs/commands/export.md"


def mjcf_report(model: MjcfModel, paths) -> dict:
    """The report: the design, the model's elements and added masses, the files and the check."""
    joints = {body.name.split("_", 1)[1]: [joint.kind for joint in body.joints]
              for body in (model.legs[0], model.legs[0].children[0], model.legs[0].children[0].children[0])}
    return {"name": model.name, "limb": model.limb, "struts": model.struts, "format": "mjcf",
            "leg_stiffness": model.leg_stiffness, "strut_mass_kg": model.strut_mass,
            "mass_matrix_change_bound": model.mass_bound, "upper_joint_mass_kg": model.upper_joint_mass,
            "leg_joints": joints, "closures": f"{len(model.welds)} welds (equality constraints) onto the payload",
            "actuators": list(model.actuators), "source": model.source,
            "files": [str(path) for path in paths], "check": mujoco_check(paths[0])}
