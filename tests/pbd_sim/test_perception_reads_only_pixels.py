"""
The perception node reads only the camera: a check of its source, able to fail.

Parsed, not imported: every subscription the node makes names one of the camera's topics
(image, depth, camera_info, mount), and neither the node nor the tracker imports the
simulator (pybullet, the world, its bodies, layout, renderer or camera), the matching
task's scenes, or the scene and placement messages. The same check run on a node that
also reads ``/pbd/scene`` fails (the last test), so it is not vacuous;
tests/graph/test_camera_bag.py shows the same from the outside, with no world running.
"""
from __future__ import annotations

import ast
from pathlib import Path

SIM = Path(__file__).resolve().parents[2] / "ros2_ws" / "src" / "pbd_sim" / "pbd_sim"
NODE = SIM / "nodes" / "perception_node.py"
TRACKER = SIM / "perception" / "tracking.py"
CAMERA_TOPICS = {"CAMERA_IMAGE", "CAMERA_DEPTH", "CAMERA_INFO", "CAMERA_MOUNT"}
# What would be an oracle: the simulator's state, its truth, and the messages about it.
ORACLES = ("pybullet", "pbd_sim.world", "pbd_sim.bodies", "pbd_sim.layout", "pbd_sim.render",
           "pbd_sim.camera", "pbd_sim.matching_task", "..world", "..bodies", "..layout",
           "..render", "..camera", "..matching_task")
ORACLE_NAMES = {"Scene", "SceneObject", "Placement", "ResetScene", "PlaceBlock"}


def oracle_reads(source: str) -> list[str]:
    """Return what ``source`` (a node module) reads besides pixels and calibration."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.startswith(ORACLES)]
        elif isinstance(node, ast.ImportFrom):
            module = "." * node.level + (node.module or "")
            if module.startswith(ORACLES):
                found.append(module)
            found += [f"{module}.{a.name}" for a in node.names if a.name in ORACLE_NAMES]
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
              and node.func.attr in ("create_subscription", "create_client")):
            topic = node.args[1] if len(node.args) > 1 else None
            name = (topic.value.attr if isinstance(topic, ast.Attribute)
                    and isinstance(topic.value, ast.Attribute) else None)
            if name not in CAMERA_TOPICS or node.func.attr == "create_client":
                found.append(f"{node.func.attr} of {ast.unparse(topic) if topic else '?'}")
    return found


def test_the_perception_node_and_its_tracker_read_only_the_camera():
    assert oracle_reads(NODE.read_text()) == []
    assert oracle_reads(TRACKER.read_text()) == []
    # and it does subscribe to the four camera topics
    subscribed = {n.args[1].value.attr for n in ast.walk(ast.parse(NODE.read_text()))
                  if isinstance(n, ast.Call) and getattr(n.func, "attr", "")
                  == "create_subscription"}
    assert subscribed == CAMERA_TOPICS


def test_the_check_catches_a_node_that_reads_the_scene():
    cheat = NODE.read_text().replace(
        '        self.get_logger().info("perception ready',
        "        self.create_subscription(SceneMsg, graph.SCENE.name, print, 1)\n"
        '        self.get_logger().info("perception ready', 1)
    cheat = "from pbd_msgs.msg import Scene as SceneMsg\nfrom ..world import TabletopWorld\n" \
        + cheat
    assert oracle_reads(cheat) == ["pbd_msgs.msg.Scene", "..world",
                                   "create_subscription of graph.SCENE.name"]
