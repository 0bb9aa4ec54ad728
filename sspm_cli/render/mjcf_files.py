"""The MJCF text of a :class:`~sspm_cli.studies.mjcf.MjcfModel` (MuJoCo's XML model format).

Plain text, written without MuJoCo; numbers with 17 significant digits (the design's own doubles).
Comments say which sspm version, config and design the file came from and what each element models.
"""

from __future__ import annotations

import json
from pathlib import Path
from xml.sax.saxutils import quoteattr

from rich.table import Table

from ..studies.mjcf import TIMESTEP, WELD_SOLIMP, WELD_SOLREF, MjcfBody, MjcfJoint, MjcfModel
from .output import RunFolder, write_text
from .text import literal


def _num(x: float) -> str:
    """The shortest text that reads back as the same double."""
    return repr(float(x)).removesuffix(".0")


def _nums(values) -> str:
    return " ".join(_num(v) for v in values)


def _comment(text: str) -> str:
    if "--" in text:
        raise ValueError(f"an XML comment cannot hold '--': {text!r}")
    return "<!-- " + text + " -->"


def _joint(joint: MjcfJoint) -> str:
    if joint.kind == "free":
        return f'<freejoint name="{joint.name}"/>'
    attributes = [f'name="{joint.name}"', f'type="{joint.kind}"']
    if joint.kind != "ball":
        attributes.append(f'axis="{_nums(joint.axis)}"')
    attributes.append(f'damping="{_num(joint.damping)}"')
    if joint.stiffness:
        attributes += [f'stiffness="{_num(joint.stiffness)}"', 'springref="0"']
    return f"<joint {' '.join(attributes)}/>  {_comment(joint.note)}"


def _geoms(body: MjcfBody, model: MjcfModel) -> list[str]:
    """Visual shapes only (no contacts, no mass: every body's inertial is given)."""
    r = model.strut_radius
    if body.name == "payload":
        return [f'<geom type="cylinder" size="{_num(4 * r)} {_num(r)}" rgba="0.2 0.4 0.8 0.6"/>']
    if body.name.endswith("_upper"):
        return [f'<geom type="sphere" size="{_num(1.5 * r)}" rgba="0.9 0.6 0.1 1"/>']
    return [f'<geom type="capsule" fromto="0 0 0 0 0 {_num(2.0 * body.com[2])}" size="{_num(r)}" '
            f'rgba="{"0.5 0.5 0.5 1" if body.name.endswith("_lower") else "0.8 0.8 0.8 1"}"/>']


def _body(body: MjcfBody, model: MjcfModel, indent: str) -> list[str]:
    frame = f' xyaxes="{_nums(body.xyaxes)}"' if body.xyaxes is not None else ""
    lines = [f"{indent}{_comment(body.note)}", f'{indent}<body name="{body.name}" pos="{_nums(body.pos)}"{frame}>']
    inner = indent + "  "
    lines.append(f'{inner}<inertial pos="{_nums(body.com)}" mass="{_num(body.mass)}" diaginertia="{_nums(body.inertia)}"/>')
    lines += [inner + _joint(joint) for joint in body.joints]
    lines += [inner + geom for geom in _geoms(body, model)]
    for child in body.children:
        lines += _body(child, model, inner)
    lines.append(f"{indent}</body>")
    return lines


def mjcf_text(model: MjcfModel) -> str:
    """The MJCF document of ``model``."""
    source = model.source
    header = [
        f"sspm {source['sspm_version']}, sspm export (format mjcf): {model.name} ({model.limb}, {model.struts} struts)",
        f"config: {source['config']}",
        "design: " + json.dumps(source["design"], sort_keys=False),
        "frame: z up, origin at the payload COG at the neutral pose (docs/model.md); units SI (m, kg, s, rad).",
        "The linearised sspm model has no gravity (the neutral pose is the equilibrium): gravity is 0 here.",
        f"Each strut: {_num(model.strut_mass)} kg (changes the task-space mass matrix by at most "
        f"{model.mass_bound:.2g} relative); each upper joint's platform side carries {_num(model.upper_joint_mass)} kg "
        "of the payload (the payload body has the rest), which keeps MuJoCo's soft welds stiff.",
        "Joint damping = the passive-joint weights w1..w5; slide stiffness = legs.stiffness at the neutral length.",
        "Check: python -c \"import mujoco; mujoco.MjModel.from_xml_path('FILE')\"; open it in mujoco.viewer "
        "and drive it: docs/commands/export.md.",
    ]
    lines = [f'<mujoco model={quoteattr(model.name)}>']
    lines += ["  " + _comment(text) for text in header]
    lines += ['  <compiler angle="radian" autolimits="true"/>',
              f'  <option timestep="{_num(TIMESTEP)}" gravity="0 0 0" integrator="implicitfast"/>',
              '  <default>', '    <geom contype="0" conaffinity="0"/>',
              f'    <equality solref="{_nums(WELD_SOLREF)}" solimp="{_nums(WELD_SOLIMP)}"/>', '  </default>',
              '  <worldbody>', "    " + _comment("the base: the lower joints' plane"),
              f'    <geom name="base" type="cylinder" pos="0 0 {_num(model.base_height - model.strut_radius)}" '
              f'size="{_num(1.1 * model.base_radius)} {_num(model.strut_radius)}" rgba="0.3 0.3 0.3 0.5"/>']
    lines += _body(model.payload, model, "    ")
    for leg in model.legs:
        lines += _body(leg, model, "    ")
    lines += ["  </worldbody>", "  <equality>",
              "    " + _comment("each leg closed onto the payload at its upper joint centre")]
    lines += [f'    <weld name="{w.body1}_weld" body1="{w.body1}" body2="{w.body2}" anchor="{_nums(w.anchor)}"/>'
              for w in model.welds]
    lines.append("  </equality>")
    lines += ["  <sensor>", "    " + _comment("the strut length errors e (m) and rates, then the payload frame's (the COG's) pose and twist"),
              *(f'    <jointpos name="{w.body1.replace("_upper", "_extension")}" joint="{w.body1.replace("_upper", "_slide")}"/>'
                for w in model.welds),
              *(f'    <jointvel name="{w.body1.replace("_upper", "_extension_rate")}" joint="{w.body1.replace("_upper", "_slide")}"/>'
                for w in model.welds),
              '    <framepos name="payload_position" objtype="xbody" objname="payload"/>',
              '    <framequat name="payload_orientation" objtype="xbody" objname="payload"/>',
              '    <framelinvel name="payload_velocity" objtype="xbody" objname="payload"/>',
              '    <frameangvel name="payload_angular_velocity" objtype="xbody" objname="payload"/>',
              "  </sensor>"]
    if model.actuators:
        lines += ["  <actuator>", "    " + _comment("a force (N) along every strut, ready for a controller")]
        lines += [f'    <motor name="{name.replace("_slide", "_force")}" joint="{name}" gear="1"/>'
                  for name in model.actuators]
        lines.append("  </actuator>")
    lines.append("</mujoco>")
    return "\n".join(lines) + "\n"


def mjcf_file_name(name: str) -> str:
    """``<name>.xml`` from the design's name (spaces and path characters as underscores)."""
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in name).strip("._") or "design"
    return f"{safe}.xml"


def write_mjcf_file(out: RunFolder, model: MjcfModel, file_name: str) -> list[Path]:
    """Write the MJCF file into ``out``; returns where it ends up."""
    write_text(out.file(file_name), mjcf_text(model))
    return [out.final(file_name)]


def mjcf_table(report: dict) -> Table:
    """The ``sspm export --format mjcf`` table: what the file holds, the masses it adds, the check."""
    table = Table(title=f"{literal(report['name'])}: MuJoCo model (mjcf)", title_justify="left")
    table.add_column("item")
    table.add_column("value")
    legs = ", ".join(f"{body} {'+'.join(kinds)}" for body, kinds in report["leg_joints"].items())
    rows = [("limb, struts", f"{report['limb']}, {report['struts']}"), ("leg bodies and joints", legs),
            ("closures", report["closures"]), ("strut stiffness", f"{report['leg_stiffness']:.6g} N/m"),
            ("strut mass", f"{report['strut_mass_kg']:.3g} kg (M changes by at most "
                           f"{report['mass_matrix_change_bound']:.2g} relative)"),
            ("upper joint share of the payload", f"{report['upper_joint_mass_kg']:.4g} kg each"),
            ("actuators", f"{len(report['actuators'])} force actuators on the slides" if report["actuators"] else "none")]
    for item, value in rows:
        table.add_row(item, literal(value))
    table.caption = literal("files: " + ", ".join(report["files"])) + "\n" + literal(report["check"])
    return table
