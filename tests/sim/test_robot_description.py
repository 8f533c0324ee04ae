"""The robot description: URDF and SRDF load, match pybullet_data's Panda, and the ready pose
is collision-free and leaves the head camera a clear view of the table."""

from __future__ import annotations

import filecmp
import itertools
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pybullet
import pybullet_data
import pytest

from sati.sim import ROBOTS_DIR, Simulation

REPO = Path(__file__).resolve().parents[2]
DUAL_URDF = ROBOTS_DIR / "dual_panda.urdf"
DUAL_SRDF = ROBOTS_DIR / "dual_panda.srdf"
STOCK_URDF = Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf"


@pytest.fixture()
def client():
    cid = pybullet.connect(pybullet.DIRECT)
    yield cid
    pybullet.disconnect(physicsClientId=cid)


def _joints(client: int, body: int) -> dict[str, tuple]:
    out = {}
    for j in range(pybullet.getNumJoints(body, physicsClientId=client)):
        info = pybullet.getJointInfo(body, j, physicsClientId=client)
        out[info[1].decode()] = info
    return out


def test_urdf_loads_with_prefixed_pandas_and_original_limits(client):
    dut = pybullet.loadURDF(str(DUAL_URDF), useFixedBase=True, physicsClientId=client)
    stock = pybullet.loadURDF(str(STOCK_URDF), useFixedBase=True, physicsClientId=client)
    joints, stock_joints = _joints(client, dut), _joints(client, stock)
    links = {info[12].decode() for info in joints.values()}
    assert {"head", "head_camera", "left_hand", "right_hand"} <= links
    for side in ("left", "right"):
        for name, ref in stock_joints.items():
            if name == "panda_grasptarget_hand":
                continue
            got = joints[f"{side}_{name}"]
            assert got[2] == ref[2], name  # joint type
            assert got[8:12] == ref[8:12], name  # lower, upper, effort, velocity
    movable = [n for n, info in joints.items() if info[2] != pybullet.JOINT_FIXED]
    assert len(movable) == 18


def test_mesh_paths_are_relative_and_exist():
    root = ET.parse(DUAL_URDF).getroot()
    meshes = [m.get("filename") for m in root.iter("mesh")]
    assert meshes
    for name in meshes:
        assert not name.startswith(("package://", "/")), name
        assert (ROBOTS_DIR / name).is_file(), name
    assert (ROBOTS_DIR / "LICENSE-franka_panda.txt").read_text().count("Apache License") >= 1


def test_generator_reproduces_the_checked_in_files(tmp_path):
    subprocess.run(
        [sys.executable, str(REPO / "scripts" / "make_robot_urdf.py"), "--out", str(tmp_path)],
        check=True, capture_output=True,
    )  # fmt: skip
    for name in ("dual_panda.urdf", "dual_panda.srdf", "panda.urdf", "panda.srdf"):
        assert filecmp.cmp(tmp_path / name, ROBOTS_DIR / name, shallow=False), name


@pytest.mark.parametrize("stem", ["dual_panda", "panda"])
def test_srdf_refers_to_existing_links_and_joints_within_limits(client, stem):
    urdf = ROBOTS_DIR / f"{stem}.urdf"
    body = pybullet.loadURDF(str(urdf), useFixedBase=True, physicsClientId=client)
    joints = _joints(client, body)
    links = {info[12].decode() for info in joints.values()} | {
        pybullet.getBodyInfo(body, physicsClientId=client)[0].decode()
    }
    srdf = ET.parse(ROBOTS_DIR / f"{stem}.srdf").getroot()
    for chain in srdf.iter("chain"):
        assert chain.get("base_link") in links and chain.get("tip_link") in links
    for pair in srdf.iter("disable_collisions"):
        assert pair.get("link1") in links and pair.get("link2") in links
    states = srdf.findall("group_state")
    assert any(s.get("name") == "ready" for s in states)
    for state in states:
        for j in state.iter("joint"):
            info = joints[j.get("name")]
            assert info[8] <= float(j.get("value")) <= info[9], j.get("name")


def _disabled_pairs() -> set[frozenset[str]]:
    root = ET.parse(DUAL_SRDF).getroot()
    return {frozenset((p.get("link1"), p.get("link2"))) for p in root.iter("disable_collisions")}


def _link_names(sim: Simulation) -> list[str]:
    body, c = sim.robot.body_id, sim.client
    return ["base_link"] + [
        pybullet.getJointInfo(body, j, physicsClientId=c)[12].decode()
        for j in range(pybullet.getNumJoints(body, physicsClientId=c))
    ]


def test_ready_pose_is_free_of_self_collision_and_clear_of_the_table(sim: Simulation):
    sim.reset()
    rb = sim.robot
    names = _link_names(sim)
    disabled = _disabled_pairs()
    clearance = 0.01  # m: no two checked links closer than 1 cm
    for a, b in itertools.combinations(names, 2):
        if frozenset((a, b)) in disabled:
            continue
        pts = pybullet.getClosestPoints(
            rb.body_id, rb.body_id, clearance, linkIndexA=rb.link_index(a),
            linkIndexB=rb.link_index(b), physicsClientId=sim.client,
        )  # fmt: skip
        assert not pts, f"{a} and {b} are closer than {clearance} m in ready"
    table = pybullet.getClosestPoints(rb.body_id, sim.world.table_id, 0.10,
                                      physicsClientId=sim.client)  # fmt: skip
    assert not table, "an arm is within 10 cm of the table in ready"


def test_head_camera_sees_the_whole_table_with_arms_in_ready(sim: Simulation):
    sim.reset()
    t = sim.scene.table
    h, w = sim.params.camera.height, sim.params.camera.width
    top = (t.center_xy[0], t.center_xy[1], t.top_z)
    corners = _projected_corners(sim, top, (t.size[0] / 2, t.size[1] / 2, 0.0))
    margin = 10  # px
    assert np.all((corners[:, 0] > margin) & (corners[:, 0] < w - margin)), corners
    assert np.all((corners[:, 1] > margin) & (corners[:, 1] < h - margin)), corners
    # A visual-only box over the whole table top, 0.3 m high: the workspace. No arm pixel
    # may lie inside its outline (an arm there would hide part of it).
    half = (t.size[0] / 2, t.size[1] / 2, 0.15)
    vis = pybullet.createVisualShape(pybullet.GEOM_BOX, halfExtents=half,
                                     physicsClientId=sim.client)  # fmt: skip
    center = (t.center_xy[0], t.center_xy[1], t.top_z + 0.15)
    volume = pybullet.createMultiBody(0, -1, vis, basePosition=center, physicsClientId=sim.client)
    try:
        body, link = sim.capture_labels()
        arm_links = [
            sim.robot.link_index(name)
            for name in _link_names(sim)
            if name.startswith(("left_panda", "right_panda"))
        ]
        arm = (body == sim.robot.body_id) & np.isin(link, arm_links)
        hull = _inside_convex(_projected_corners(sim, center, half), body.shape)
        assert (body == volume).sum() > 0.25 * body.size, "the workspace fills much of the view"
        assert not np.any(arm & hull), "an arm hides part of the table workspace in ready"
    finally:
        pybullet.removeBody(volume, physicsClientId=sim.client)


def _projected_corners(sim: Simulation, center, half) -> np.ndarray:
    pos, orn = sim.camera_pose()
    rot = np.array(pybullet.getMatrixFromQuaternion(orn)).reshape(3, 3)
    fx, fy, cx, cy = sim.params.camera.intrinsics
    out = []
    for signs in itertools.product((-1, 1), repeat=3):
        p = np.asarray(center) + np.asarray(signs) * np.asarray(half)
        c = rot.T @ (p - np.asarray(pos))
        out.append((fx * c[0] / c[2] + cx, fy * c[1] / c[2] + cy))
    return np.array(out)


def _inside_convex(points: np.ndarray, shape) -> np.ndarray:
    """Pixels (centres) inside the convex hull of 2D points, shrunk by 2 px."""
    h, w = shape
    vv, uu = np.mgrid[0:h, 0:w]
    uv = np.stack([uu + 0.5, vv + 0.5], axis=-1)
    mask = np.ones(shape, bool)
    # A pixel is inside when it is on the inner side of every hull edge: brute force over
    # point pairs whose line has all points on one side.
    for i, j in itertools.combinations(range(len(points)), 2):
        a, b = points[i], points[j]
        d = b - a
        normal = np.array([-d[1], d[0]])
        side = (points - a) @ normal
        if np.all(side >= -1e-9) or np.all(side <= 1e-9):
            sign = 1.0 if np.all(side >= -1e-9) else -1.0
            n = sign * normal / np.linalg.norm(normal)
            mask &= (uv - a) @ n >= 2.0
    return mask
