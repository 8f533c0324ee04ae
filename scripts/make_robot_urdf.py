#!/usr/bin/env python3
"""Generate SATI's robot descriptions from pybullet_data's Franka Panda.

Writes, under ``python/sati/robots/``:

* ``dual_panda.urdf``: the dual-arm stand-in for the paper's Olivia: a world-fixed torso
  (``base_link``), two Pandas with grippers prefixed ``left_`` / ``right_``, tool frames
  ``left_hand`` / ``right_hand`` between the fingertips and a ``head`` carrying the
  ``head_camera`` optical frame (z along the view, x right, y down) aimed at the table.
* ``panda.urdf``: pybullet_data's stock single Panda with mesh paths made relative, so that
  ``panda.srdf`` (written by hand) sits beside a URDF the core can read.
* ``dual_panda.srdf`` and ``panda.srdf`` (MoveIt format): planning groups, the ``ready``
  states, end effectors and the disabled collision pairs of adjacent links (the core adds
  the sampled never/always-colliding pairs itself).
* ``meshes/franka_panda/{visual,collision}/``: the meshes, copied unchanged (Apache-2.0,
  see ``LICENSE-franka_panda.txt``).

Run ``python scripts/make_robot_urdf.py`` after changing the constants below; the output is
deterministic.
"""

from __future__ import annotations

import argparse
import copy
import math
import shutil
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet_data

REPO = Path(__file__).resolve().parents[1]
OUT_DIR = REPO / "python" / "sati" / "robots"
PANDA_DIR = Path(pybullet_data.getDataPath()) / "franka_panda"
MESH_SUBDIR = "meshes/franka_panda"


@dataclass(frozen=True)
class DualPandaGeometry:
    """Where the parts of the dual-arm robot sit, in ``base_link`` (world) frame, metres.

    The table the robot works at (top at ``table_top_z``, x in ``table_x``, y in
    ``table_y``) is used only to aim the head camera; the simulation's scene files place
    the actual table and must agree.
    """

    torso_size: tuple[float, float, float] = (0.20, 0.30, 1.59)
    torso_center: tuple[float, float, float] = (-0.20, 0.0, 0.795)
    shoulder_plate_size: tuple[float, float, float] = (0.30, 0.20, 0.04)
    arm_mount_x: float = 0.10
    arm_mount_y: float = 0.25  # left arm at +y, right arm at -y
    arm_mount_z: float = 0.82  # top of the shoulder plates; Panda link0 sits here, upright
    head_position: tuple[float, float, float] = (-0.12, 0.0, 1.65)
    head_size: tuple[float, float, float] = (0.12, 0.20, 0.12)
    camera_offset: tuple[float, float, float] = (0.07, 0.0, 0.05)  # in head frame
    camera_look_at: tuple[float, float, float] = (0.55, 0.0, 0.75)
    table_top_z: float = 0.75
    table_x: tuple[float, float] = (0.35, 0.90)
    table_y: tuple[float, float] = (-0.50, 0.50)
    tcp_offset: float = 0.1034  # panda_hand origin -> point between the fingertips, along z


GEOMETRY = DualPandaGeometry()

# Arm joints 1..7 (rad) of the named ``ready`` state: elbows out, hands beside the shoulders,
# clear of the head camera's view of the table and of the volume 0.3 m above it. The right
# arm mirrors the left through the x-z plane (joints 1, 3, 5 negated; the gripper is
# symmetric under a half turn, so joint 7 stays).
READY_LEFT = (0.10, -1.00, 1.60, -2.60, 0.45, 2.00, 0.785)
READY_RIGHT = (-0.10, -1.00, -1.60, -2.60, -0.45, 2.00, 0.785)
# pybullet_data's single Panda: the usual franka_ros "ready".
READY_PANDA = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)
FINGER_OPEN = 0.04  # m per finger: 8 cm between the fingers


def _fmt(values: tuple[float, ...] | np.ndarray) -> str:
    return " ".join(f"{float(v) + 0.0:.6g}" for v in values)  # + 0.0 turns -0 into 0


def rpy_from_matrix(r: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw (fixed axes x, y, z) of a rotation matrix."""
    pitch = math.asin(-max(-1.0, min(1.0, r[2, 0])))
    if abs(math.cos(pitch)) < 1e-9:
        return 0.0, pitch, math.atan2(-r[0, 1], r[1, 1])
    return math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0])


def camera_rotation(position: np.ndarray, look_at: np.ndarray) -> np.ndarray:
    """Optical-frame rotation (columns x right, y down, z along the view) in the parent frame.

    The parent frame is z-up; the camera has no roll (its x axis stays horizontal).
    """
    z = look_at - position
    z = z / np.linalg.norm(z)
    x = np.cross(z, np.array([0.0, 0.0, 1.0]))
    x = x / np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def _origin(parent: ET.Element, xyz, rpy=(0.0, 0.0, 0.0)) -> None:
    ET.SubElement(parent, "origin", xyz=_fmt(xyz), rpy=_fmt(rpy))


def _box_link(name: str, boxes: list[tuple[tuple, tuple]], mass: float, material: str):
    """A link made of boxes [(center xyz, size xyz)], visual and collision alike."""
    link = ET.Element("link", name=name)
    inertial = ET.SubElement(link, "inertial")
    # Inertial frame at the link origin: pybullet reports a base's pose as its inertial frame.
    _origin(inertial, (0, 0, 0))
    ET.SubElement(inertial, "mass", value=f"{mass:g}")
    ET.SubElement(inertial, "inertia", ixx="1", ixy="0", ixz="0", iyy="1", iyz="0", izz="1")
    for tag in ("visual", "collision"):
        for center, size in boxes:
            el = ET.SubElement(link, tag)
            _origin(el, center)
            geom = ET.SubElement(el, "geometry")
            ET.SubElement(geom, "box", size=_fmt(size))
            if tag == "visual":
                ET.SubElement(el, "material", name=material)
    return link


def _frame_link(name: str) -> ET.Element:
    """A massless link without geometry: a named frame."""
    link = ET.Element("link", name=name)
    inertial = ET.SubElement(link, "inertial")
    _origin(inertial, (0, 0, 0))
    ET.SubElement(inertial, "mass", value="0")
    ET.SubElement(inertial, "inertia", ixx="0", ixy="0", ixz="0", iyy="0", iyz="0", izz="0")
    return link


def _fixed_joint(name: str, parent: str, child: str, xyz, rpy=(0.0, 0.0, 0.0)) -> ET.Element:
    joint = ET.Element("joint", name=name, type="fixed")
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    _origin(joint, xyz, rpy)
    return joint


def _clean_panda_element(el: ET.Element, prefix: str) -> ET.Element:
    """Prefix names, make mesh paths relative, move colours to top-level materials."""
    el = copy.deepcopy(el)
    el.set("name", prefix + el.get("name"))
    for tag in ("parent", "child"):
        for ref in el.findall(tag):
            ref.set("link", prefix + ref.get("link"))
    for mimic in el.findall("mimic"):
        mimic.set("joint", prefix + mimic.get("joint"))
    for mesh in el.iter("mesh"):
        mesh.set("filename", mesh.get("filename").replace("package://meshes", MESH_SUBDIR))
    for collision in el.findall("collision"):
        for mat in collision.findall("material"):
            collision.remove(mat)  # not URDF: collisions carry no material
    for visual in el.findall("visual"):
        for mat in visual.findall("material"):
            mat.set("name", "panda_white")
            for child in list(mat):
                mat.remove(child)
    return el


def _panda_parts(prefix: str) -> list[ET.Element]:
    """The Panda's links and joints with ``prefix``, minus its own grasp-target frame."""
    src = ET.parse(PANDA_DIR / "panda.urdf").getroot()
    parts = []
    for el in src:
        if el.tag not in ("link", "joint"):
            continue
        if el.get("name") in ("panda_grasptarget", "panda_grasptarget_hand"):
            continue
        parts.append(_clean_panda_element(el, prefix))
    return parts


def _material(name: str, rgba: tuple[float, ...]) -> ET.Element:
    mat = ET.Element("material", name=name)
    ET.SubElement(mat, "color", rgba=_fmt(rgba))
    return mat


def build_dual_panda(geo: DualPandaGeometry) -> ET.Element:
    """The dual-arm robot as a URDF element tree."""
    robot = ET.Element("robot", name="dual_panda")
    robot.append(ET.Comment(" Generated by scripts/make_robot_urdf.py: do not edit by hand. "))
    robot.append(_material("panda_white", (1, 1, 1, 1)))
    robot.append(_material("torso_grey", (0.35, 0.37, 0.40, 1)))
    robot.append(_material("head_black", (0.1, 0.1, 0.12, 1)))
    plate_z = geo.arm_mount_z - geo.shoulder_plate_size[2] / 2
    plate_x = geo.arm_mount_x - 0.05
    boxes = [(geo.torso_center, geo.torso_size)]
    for side in (1, -1):
        boxes.append(((plate_x, side * geo.arm_mount_y, plate_z), geo.shoulder_plate_size))
    robot.append(_box_link("base_link", boxes, 40.0, "torso_grey"))

    robot.append(_box_link("head", [((0, 0, 0), geo.head_size)], 1.0, "head_black"))
    robot.append(_fixed_joint("head_joint", "base_link", "head", geo.head_position))
    cam_pos = np.add(geo.head_position, geo.camera_offset)
    rot = camera_rotation(cam_pos, np.asarray(geo.camera_look_at, float))
    robot.append(_frame_link("head_camera"))
    robot.append(
        _fixed_joint(
            "head_camera_joint", "head", "head_camera", geo.camera_offset, rpy_from_matrix(rot)
        )
    )

    for side, prefix in ((1, "left_"), (-1, "right_")):
        robot.extend(_panda_parts(prefix))
        robot.append(
            _fixed_joint(
                f"{prefix}panda_mount_joint",
                "base_link",
                f"{prefix}panda_link0",
                (geo.arm_mount_x, side * geo.arm_mount_y, geo.arm_mount_z),
            )
        )
        tool = f"{prefix}hand"
        robot.append(_frame_link(tool))
        robot.append(
            _fixed_joint(f"{tool}_joint", f"{prefix}panda_hand", tool, (0, 0, geo.tcp_offset))
        )
    return robot


def build_single_panda() -> ET.Element:
    """pybullet_data's panda.urdf with mesh paths relative to our robots directory."""
    robot = ET.parse(PANDA_DIR / "panda.urdf").getroot()
    robot.insert(
        0,
        ET.Comment(
            " pybullet_data franka_panda/panda.urdf; mesh paths rewritten "
            "by scripts/make_robot_urdf.py. "
        ),
    )
    for mesh in robot.iter("mesh"):
        mesh.set("filename", mesh.get("filename").replace("package://meshes", MESH_SUBDIR))
    return robot


def adjacent_pairs(robot: ET.Element) -> list[tuple[str, str]]:
    """Pairs of links with collision geometry joined by one joint.

    Links without collision geometry (``panda_link8``, tool and camera frames) are looked
    through, so ``panda_link7`` and ``panda_hand`` count as adjacent, as in MoveIt.
    """
    with_geometry = {
        link.get("name") for link in robot.findall("link") if link.find("collision") is not None
    }
    parent_of = {
        j.find("child").get("link"): j.find("parent").get("link") for j in robot.findall("joint")
    }
    pairs = []
    for child, parent in parent_of.items():
        if child not in with_geometry:
            continue
        while parent is not None and parent not in with_geometry:
            parent = parent_of.get(parent)
        if parent is not None:
            pairs.append((parent, child))
    return pairs


def _srdf_group_state(srdf: ET.Element, state: str, group: str, values: dict[str, float]):
    el = ET.SubElement(srdf, "group_state", name=state, group=group)
    for joint, value in values.items():
        ET.SubElement(el, "joint", name=joint, value=f"{value:g}")


def _srdf_arm(srdf: ET.Element, *, arm: str, gripper: str, prefix: str, base: str, tip: str):
    group = ET.SubElement(srdf, "group", name=arm)
    ET.SubElement(group, "chain", base_link=base, tip_link=tip)
    group = ET.SubElement(srdf, "group", name=gripper)
    for finger in ("leftfinger", "rightfinger"):
        ET.SubElement(group, "link", name=f"{prefix}panda_{finger}")
    for k in (1, 2):
        ET.SubElement(group, "joint", name=f"{prefix}panda_finger_joint{k}")


def _srdf_arm_states(srdf, arm: str, gripper: str, prefix: str, ready: tuple[float, ...]):
    _srdf_group_state(
        srdf, "ready", arm, {f"{prefix}panda_joint{i + 1}": v for i, v in enumerate(ready)}
    )
    for state, value in (("open", FINGER_OPEN), ("closed", 0.0)):
        _srdf_group_state(
            srdf, state, gripper, {f"{prefix}panda_finger_joint{k}": value for k in (1, 2)}
        )


def _srdf_disable(srdf: ET.Element, robot: ET.Element, extra: list[tuple[str, str]]) -> None:
    for a, b in adjacent_pairs(robot):
        ET.SubElement(srdf, "disable_collisions", link1=a, link2=b, reason="Adjacent")
    for a, b in extra:
        # Both fingers hang off the hand and slide on one axis: they meet only when closed
        # on nothing, which the gripper controller, not the planner, handles.
        ET.SubElement(srdf, "disable_collisions", link1=a, link2=b, reason="Never")


def build_dual_panda_srdf(robot: ET.Element) -> ET.Element:
    """The SRDF of the dual-arm robot (MoveIt format)."""
    srdf = ET.Element("robot", name="dual_panda")
    srdf.append(ET.Comment(" Generated by scripts/make_robot_urdf.py: do not edit by hand. "))
    ET.SubElement(
        srdf,
        "virtual_joint",
        name="world_joint",
        type="fixed",
        parent_frame="world",
        child_link="base_link",
    )
    sides = (("left_", READY_LEFT), ("right_", READY_RIGHT))
    for prefix, _ in sides:
        _srdf_arm(
            srdf,
            arm=f"{prefix}arm",
            gripper=f"{prefix}gripper",
            prefix=prefix,
            base="base_link",
            tip=f"{prefix}hand",
        )
    both = ET.SubElement(srdf, "group", name="both_arms")
    for prefix, _ in sides:
        ET.SubElement(both, "group", name=f"{prefix}arm")
    for prefix, ready in sides:
        _srdf_arm_states(srdf, f"{prefix}arm", f"{prefix}gripper", prefix, ready)
    values = {}
    for prefix, ready in sides:
        values.update({f"{prefix}panda_joint{i + 1}": v for i, v in enumerate(ready)})
    _srdf_group_state(srdf, "ready", "both_arms", values)
    for prefix, _ in sides:
        ET.SubElement(
            srdf,
            "end_effector",
            name=f"{prefix}hand",
            parent_link=f"{prefix}panda_hand",
            group=f"{prefix}gripper",
            parent_group=f"{prefix}arm",
        )
    for prefix, _ in sides:
        ET.SubElement(srdf, "passive_joint", name=f"{prefix}panda_finger_joint2")
    fingers = [(f"{p}panda_leftfinger", f"{p}panda_rightfinger") for p, _ in sides]
    _srdf_disable(srdf, robot, fingers)
    return srdf


def build_single_panda_srdf(robot: ET.Element) -> ET.Element:
    """The SRDF of pybullet_data's stock Panda: group ``panda_arm`` to ``panda_grasptarget``."""
    srdf = ET.Element("robot", name="panda")
    srdf.append(ET.Comment(" Generated by scripts/make_robot_urdf.py: do not edit by hand. "))
    ET.SubElement(
        srdf,
        "virtual_joint",
        name="world_joint",
        type="fixed",
        parent_frame="world",
        child_link="panda_link0",
    )
    _srdf_arm(
        srdf,
        arm="panda_arm",
        gripper="hand",
        prefix="",
        base="panda_link0",
        tip="panda_grasptarget",
    )
    _srdf_arm_states(srdf, "panda_arm", "hand", "", READY_PANDA)
    ET.SubElement(
        srdf,
        "end_effector",
        name="hand",
        parent_link="panda_hand",
        group="hand",
        parent_group="panda_arm",
    )
    ET.SubElement(srdf, "passive_joint", name="panda_finger_joint2")
    _srdf_disable(srdf, robot, [("panda_leftfinger", "panda_rightfinger")])
    return srdf


def write_urdf(robot: ET.Element, path: Path) -> None:
    """Write a URDF or SRDF element tree, indented, with an XML declaration."""
    ET.indent(robot, space="  ")
    tree = ET.ElementTree(robot)
    with path.open("wb") as f:
        tree.write(f, encoding="utf-8", xml_declaration=True)
        f.write(b"\n")


def copy_meshes(out_dir: Path) -> None:
    dest = out_dir / MESH_SUBDIR
    for kind in ("visual", "collision"):
        shutil.copytree(PANDA_DIR / "meshes" / kind, dest / kind, dirs_exist_ok=True)
    licence = (PANDA_DIR / "LICENSE.txt").read_text()
    header = (
        "The Franka Emika Panda meshes in meshes/franka_panda/ (visual and collision) and the\n"
        "kinematic, inertial and limit data in dual_panda.urdf and panda.urdf come from\n"
        "pybullet_data/franka_panda (bullet3, examples/pybullet/gym/pybullet_data/franka_panda,\n"
        "https://github.com/bulletphysics/bullet3), itself derived from Franka Emika's\n"
        "franka_ros (franka_description). They are distributed under the Apache License 2.0,\n"
        "reproduced below from pybullet_data/franka_panda/LICENSE.txt. The meshes are copied\n"
        "unchanged by scripts/make_robot_urdf.py.\n\n"
    )
    (out_dir / "LICENSE-franka_panda.txt").write_text(header + licence)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT_DIR, help="output directory")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    copy_meshes(args.out)
    dual, single = build_dual_panda(GEOMETRY), build_single_panda()
    write_urdf(dual, args.out / "dual_panda.urdf")
    write_urdf(build_dual_panda_srdf(dual), args.out / "dual_panda.srdf")
    write_urdf(single, args.out / "panda.urdf")
    write_urdf(build_single_panda_srdf(single), args.out / "panda.srdf")
    print(f"wrote dual_panda.{{urdf,srdf}} and panda.{{urdf,srdf}} to {args.out}")


if __name__ == "__main__":
    main()
