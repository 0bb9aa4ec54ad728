"""The ``sspm export`` header and report, made from a :class:`~sspm_cli.studies.controller.ControllerExport`:
the design, the conventions of the matrices (normalisation, pose and strut order) and the files written.
"""

from __future__ import annotations

import numpy as np

from ..config.schema import Config
from ..studies.controller import MATRICES, ControllerExport, controller_export


def export_header(result: ControllerExport) -> dict:
    """The header of every exported file: the design, its leg stiffness and theta, the normalisation and
    the pose and strut orders."""
    return {"name": result.name, "limb": result.limb, "struts": result.struts, "leg_stiffness": result.leg_stiffness,
            "theta_deg": result.theta_deg,
            "normalization": "stiffness (U^T J^T J U = I, eq. 14)",
            "pose_order": "x, y, z, rx, ry, rz (m, rad); origin at the payload COG at the neutral pose",
            "strut_order": "s0 .. s(2p-1): strut 2k from the upper joint at azimuth 2 pi k/p + alpha, "
                           "strut 2k+1 its mirror image (docs/model.md)"}


def config_controller_matrices(config: Config) -> tuple[dict, dict[str, np.ndarray]]:
    """One config's design: the :func:`export_header` of every exported file and its controller matrices."""
    result = controller_export(config)
    return export_header(result), result.matrices


def export_report(header: dict, fmt: str, matrices: dict[str, np.ndarray], paths) -> dict:
    """The ``sspm export`` report: the header, the format, each matrix's shape, unit and definition,
    and the files written."""
    return header | {"format": fmt,
                     "matrices": {name: {"shape": list(matrices[name].shape[1:]), "unit": info.unit,
                                         "definition": info.definition} for name, info in MATRICES.items()},
                     "files": [str(path) for path in paths]}
