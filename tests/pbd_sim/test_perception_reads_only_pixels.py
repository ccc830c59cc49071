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


# Calls that subscribe (or call a service): rclpy's, with the topic's name second
# (``graph.CAMERA_MOUNT.name``), and pbd_tools.qos's, with the node first and the
# graph's Topic third (``graph.CAMERA_IMAGE``).
RCLPY_CALLS = ("create_subscription", "create_client")
QOS_CALLS = ("subscribe_stream", "subscribe_latched")


def topic_reads(tree) -> list[tuple[str, str | None, str]]:
    """Return (call, graph constant or None, source of the topic argument) of every read."""
    reads = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        call = (node.func.attr if isinstance(node.func, ast.Attribute) else
                node.func.id if isinstance(node.func, ast.Name) else "")
        if call not in RCLPY_CALLS + QOS_CALLS:
            continue
        index = 1 if call in RCLPY_CALLS else 2
        topic = node.args[index] if len(node.args) > index else None
        if call in RCLPY_CALLS:    # graph.X.name
            name = (topic.value.attr if isinstance(topic, ast.Attribute)
                    and isinstance(topic.value, ast.Attribute) else None)
        else:                      # graph.X
            name = topic.attr if isinstance(topic, ast.Attribute) else None
        reads.append((call, name, ast.unparse(topic) if topic else "?"))
    return reads


def oracle_reads(source: str) -> list[str]:
    """Return what ``source`` (a node module) reads besides pixels and calibration."""
    found = []
    tree = ast.parse(source)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.startswith(ORACLES)]
        elif isinstance(node, ast.ImportFrom):
            module = "." * node.level + (node.module or "")
            if module.startswith(ORACLES):
                found.append(module)
            found += [f"{module}.{a.name}" for a in node.names if a.name in ORACLE_NAMES]
    found += [f"{call} of {shown}" for call, name, shown in topic_reads(tree)
              if name not in CAMERA_TOPICS or call == "create_client"]
    return found


def test_the_perception_node_and_its_tracker_read_only_the_camera():
    assert oracle_reads(NODE.read_text()) == []
    assert oracle_reads(TRACKER.read_text()) == []
    # and it does subscribe to the four camera topics
    subscribed = {name for call, name, _ in topic_reads(ast.parse(NODE.read_text()))}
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


def test_the_check_catches_a_scene_read_through_the_qos_helpers():
    for helper in QOS_CALLS:
        cheat = NODE.read_text().replace(
            '        self.get_logger().info("perception ready',
            f"        {helper}(self, SceneMsg, graph.SCENE, print)\n"
            '        self.get_logger().info("perception ready', 1)
        assert oracle_reads(cheat) == [f"{helper} of graph.SCENE"], helper
