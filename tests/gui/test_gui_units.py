"""The GUI's Python parts without a browser: message validation, access policy, URDF forward
kinematics (against pybullet), OBJ reading and the meshcat command encoding."""

from __future__ import annotations

import json
import math

import numpy as np
import pybullet
import pytest
import umsgpack

from sati.gui import scene_commands as sc
from sati.gui.messages import MAX_MESSAGE_BYTES, MessageError, parse
from sati.gui.obj_mesh import load_obj
from sati.gui.security import AccessPolicy, is_loopback
from sati.gui.urdf_model import UrdfModel
from sati.sim.robot import DUAL_PANDA_URDF, RobotModel

# ----------------------------------------------------------------------------- messages


def test_valid_messages_parse() -> None:
    dut = parse('{"type": "action", "action": "place", "args": {"x": 0.5, "y": -0.1, "yaw": 1}, "request_id": 4}')
    assert dut.type == "action" and dut.get("args") == {"x": 0.5, "y": -0.1, "yaw": 1}
    assert parse('{"type": "take_control"}').fields == {}
    assert parse('{"type": "action", "action": "stack", "args": {"on_id": "obj-2", "orientation": 1}}')


@pytest.mark.parametrize(("raw", "reason"), [
    ("nope", "not JSON"),
    ("[1]", "expected a JSON object"),
    ('{"type": "fly"}', "unknown message type 'fly'"),
    ('{"type": "menu"}', "missing field 'object_id'"),
    ('{"type": "menu", "object_id": "a", "x": 1}', "unknown field 'x'"),
    ('{"type": "action", "action": "pick", "args": {"id": 3}}', "field 'id' must be a non-empty short string"),
    ('{"type": "action", "action": "place", "args": {"x": NaN, "y": 0, "yaw": 0}}', "not JSON"),
    ('{"type": "action", "action": "place", "args": {"x": 1e999, "y": 0, "yaw": 0}}', "must be a finite number"),
    ('{"type": "action", "action": "place", "args": {"x": false, "y": 0, "yaw": 0}}', "must be a finite number"),
    ('{"type": "action", "action": "stack", "args": {"on_id": "o", "orientation": true}}', "must be 0 or 1"),
    ('{"type": "action", "action": "jump", "args": {}}', "must be one of pick, push"),
    ('{"type": "hello", "protocol": 1.5}', "must be an integer"),
    ("[" * 10000, "not JSON"),
])
def test_bad_messages_are_refused_with_a_reason(raw: str, reason: str) -> None:
    with pytest.raises(MessageError, match="^.*" + reason.replace("(", r"\(").replace(")", r"\)")):
        parse(raw)


def test_oversized_and_binary_messages_are_refused() -> None:
    with pytest.raises(MessageError, match="exceeds"):
        parse(json.dumps({"type": "menu", "object_id": "x" * MAX_MESSAGE_BYTES}))
    with pytest.raises(MessageError, match="binary"):
        parse(b'{"type": "take_control"}')


# ----------------------------------------------------------------------------- access policy


def test_loopback_needs_no_token_but_a_matching_origin() -> None:
    dut = AccessPolicy.for_bind("127.0.0.1", 7000)
    assert dut.token is None and dut.url() == "http://127.0.0.1:7000/"
    assert dut.check("/ws", "http://127.0.0.1:7000", "127.0.0.1:7000") is None
    assert dut.check("/ws", "http://localhost:7000", "localhost:7000") is None
    assert "does not match" in dut.check("/ws", "http://evil.example", "127.0.0.1:7000")
    assert "missing Origin" in dut.check("/ws", None, "127.0.0.1:7000")
    assert "not this loopback server" in dut.check("/ws", "http://evil.example:7000", "evil.example:7000")


def test_other_addresses_get_a_token_printed_in_the_url() -> None:
    dut = AccessPolicy.for_bind("0.0.0.0", 7000)
    assert dut.token and len(dut.token) >= 32
    assert dut.url() == f"http://127.0.0.1:7000/?token={dut.token}"
    assert dut.check(f"/ws?token={dut.token}", "http://robot-pc:7000", "robot-pc:7000") is None
    assert "token" in dut.check("/ws", "http://robot-pc:7000", "robot-pc:7000")
    assert "token" in dut.check("/ws?token=guess", "http://robot-pc:7000", "robot-pc:7000")
    assert "does not match" in dut.check(f"/ws?token={dut.token}", "http://evil.example", "robot-pc:7000")
    assert AccessPolicy.for_bind("0.0.0.0", 7000).token != dut.token


def test_is_loopback() -> None:
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.5") and not is_loopback("example.org")


# ----------------------------------------------------------------------------- robot drawing


def test_forward_kinematics_matches_pybullet() -> None:
    """Every link frame within 1e-6 m / 1e-6 rad of pybullet's for random joint positions."""
    dut = UrdfModel.load(DUAL_PANDA_URDF)
    client = pybullet.connect(pybullet.DIRECT)
    try:
        robot = RobotModel(client, DUAL_PANDA_URDF)
        rng = np.random.default_rng(1)
        joints = [f"{s}_panda_joint{i}" for s in ("left", "right") for i in range(1, 8)]
        for _ in range(5):
            q = {j: float(rng.uniform(robot.limits(j).lower, robot.limits(j).upper)) for j in joints}
            q.update({f"{s}_panda_finger_joint{k}": 0.03 for s in ("left", "right") for k in (1, 2)})
            robot.reset_positions(q)
            poses = dut.forward_kinematics(q)
            for link in ("left_panda_link7", "right_panda_hand", "left_panda_leftfinger", "right_hand", "head_camera"):
                pos, quat = robot.link_pose(link)
                m = sc.pose_matrix(pos, quat)
                np.testing.assert_allclose(poses[link][:3, 3], m[:3, 3], atol=1e-6, err_msg=link)
                np.testing.assert_allclose(poses[link][:3, :3], m[:3, :3], atol=1e-6, err_msg=link)
    finally:
        pybullet.disconnect(client)


def test_obj_reader_drops_lines_and_splits_materials() -> None:
    parts = load_obj(DUAL_PANDA_URDF.parent / "meshes/franka_panda/collision/link6.obj")
    assert parts and all(p.faces.shape[1] == 3 and p.faces.max() < len(p.vertices) for p in parts)
    visual = load_obj(DUAL_PANDA_URDF.parent / "meshes/franka_panda/visual/link6.obj")
    assert len({p.rgb for p in visual}) > 1  # the dark and the white parts


def test_robot_commands_are_meshcat_set_object_and_encode() -> None:
    cmds = sc.robot_objects(UrdfModel.load(DUAL_PANDA_URDF))
    kinds = {c["type"] for c in cmds}
    assert kinds == {"set_object", "set_transform"}
    assert all(c["path"].startswith(sc.ROBOT + "/") for c in cmds)
    decoded = umsgpack.unpackb(sc.encode(cmds[0]))
    assert decoded["type"] == "set_object" and decoded["object"]["geometries"]


def test_cloud_is_decimated_and_cleaned() -> None:
    rng = np.random.default_rng(0)
    xyz = rng.uniform(0, 1, size=(100_000, 3)).astype(np.float32)
    xyz[:10] = np.nan
    rgb = rng.integers(0, 255, size=(100_000, 3), dtype=np.uint8)
    style = sc.SceneStyle(cloud_max_points=5000)
    cmd = sc.cloud_object(xyz, rgb, style, table_z=0.5)
    pos = cmd["object"]["geometries"][0]["data"]["attributes"]["position"]
    n = len(pos["array"].data) // 12
    assert n == 5000
    pts = np.frombuffer(pos["array"].data, np.float32).reshape(-1, 3)  # interleaved x, y, z
    assert np.all(np.isfinite(pts)) and pts[:, 2].min() >= 0.5 - style.cloud_below_table


def test_object_updates_delete_what_vanished() -> None:
    class Obj:
        def __init__(self, oid: str) -> None:
            self.id, self.position, self.orientation = oid, (0.5, 0, 0.8), (0, 0, math.sin(0.2), math.cos(0.2))
            self.size, self.color = (0.05, 0.05, 0.05), (1, 0, 0)

    cmds = sc.object_updates({"obj-1", "obj-9"}, [Obj("obj-1")])
    assert {"type": "delete", "path": f"{sc.OBJECTS}/obj-9"} in cmds
    assert [c["type"] for c in cmds if c["path"] == f"{sc.OBJECTS}/obj-1"] == ["set_object", "set_transform"]


# ----------------------------------------------------------------------------- colliding parts
def test_colliding_parts_are_read_from_the_reply() -> None:
    """Structured pairs first, else the engine's "would hit: a / b" wording; only drawable names."""
    from sati.gui.collision_parts import collision_parts

    links = UrdfModel.load(DUAL_PANDA_URDF).links
    assert "right_panda_hand" in links
    ids = ["obj-1", "obj-6"]
    message = ("the right hand cannot move in a straight line to the target: only 81% of the path is free "
               "(at the end it would hit: right_panda_hand / object 'obj-6', right_panda_link7 / table)")
    dut = collision_parts(None, message, links, ids)
    assert dut.robot_links == ("right_panda_hand", "right_panda_link7")
    assert dut.obstacles == ("obj-6", "table")
    structured = {"code": "blocked", "collisions": [{"a": "left_panda_hand", "b": "obj-1"}]}
    assert collision_parts(structured, message, links, ids).as_dict() == {
        "robot_links": ["left_panda_hand"], "obstacles": ["obj-1"]}
    assert collision_parts(None, "red cube is out of reach of both arms", links, ids).as_dict() == {
        "robot_links": [], "obstacles": []}
    assert collision_parts(None, "would hit: evil / <script>", links, ids).robot_links == ()


def test_ping_timestamps_of_a_long_open_page_are_accepted() -> None:
    for t in (0, 999_999.0, 1_000_001.5, 3.6e9):
        assert parse(json.dumps({"type": "ping", "t": t})).get("t") == t
    for bad in (-1, 1e13, "5"):
        with pytest.raises(MessageError, match="time in ms"):
            parse(json.dumps({"type": "ping", "t": bad}))
