"""
The world's picture of an execution's end shows the table, not the arm over it.

A real world node publishes its top-view picture after every placement. The test plays
the executor: one ``place_blocks`` goal with the arm, and the same moves by hand in the
same scene (reset from the same seed). The picture stamped like the last placement (the
console's "after" picture) must show what the moves by hand show: blocks in the same
slots, and nothing else. Before, the arm stood 15 cm above the last place in it
(tests/pbd_sim/test_arm_parking.py checks the geometry on the library).
"""
from __future__ import annotations

import numpy as np
import pytest

from conftest import node_command

SEED = 11
MOVES = {"b0": "p0", "b1": "p1", "b2": "p2", "b3": "p3", "b4": "p0"}


@pytest.fixture(scope="module")
def world(module_spawn):
    child = module_spawn(node_command("pbd_sim", "world"))
    child.wait_for_output("tabletop ready")
    return child


def stamp(header) -> int:
    return header.stamp.sec * 10 ** 9 + header.stamp.nanosec


def last_picture(graph_client, world, use_arm: bool, run: str) -> np.ndarray:
    """Reset from SEED, make MOVES in one goal; the picture of the last placement."""
    from pbd_msgs.action import PlaceBlocks
    from pbd_msgs.msg import Placement
    from pbd_msgs.srv import ResetScene
    from sensor_msgs.msg import Image

    from pbd_tools import graph
    from pbd_tools.action_client import ActionClient
    from pbd_tools.qos import profile

    node = graph_client.node
    images, placements = {}, []
    subs = [node.create_subscription(Image, graph.SCENE_IMAGE.path,
                                     lambda m: images.__setitem__(stamp(m.header), m),
                                     profile(graph.SCENE_IMAGE, 50)),
            node.create_subscription(Placement, graph.PLACEMENTS.path, placements.append,
                                     profile(graph.PLACEMENTS))]
    client = ActionClient(node, PlaceBlocks, graph.PLACE_BLOCKS.path)
    try:
        assert graph_client.spin_until(
            lambda: all(sub.get_publisher_count() == 1 for sub in subs), 60)
        reset = graph_client.call(ResetScene, graph.WORLD_RESET.path,
                                  ResetScene.Request(seed=SEED, request_id=f"{run}-reset"))
        assert reset.success, reset.message
        assert graph_client.spin_until(client.server_is_ready, 60), world.output()
        sent = client.send_goal_async(PlaceBlocks.Goal(
            block_ids=list(MOVES), place_ids=list(MOVES.values()), placed_by="robot",
            use_arm=use_arm, request_id=run, scene_id=reset.scene.scene_id))
        assert graph_client.spin_until(sent.done, 60) and sent.result().accepted
        result = sent.result().get_result_async()
        assert graph_client.spin_until(result.done, 300), world.output()
        assert result.result().result.success, result.result().result.message
        mine = lambda: [p for p in placements if p.scene_id == reset.scene.scene_id]  # noqa: E731
        assert graph_client.spin_until(lambda: len(mine()) == len(MOVES), 60), placements
        key = stamp(mine()[-1].header)
        assert graph_client.spin_until(lambda: key in images, 60), sorted(images)
        msg = images[key]
        return np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.width, 3)
    finally:
        client.destroy()
        for sub in subs:
            node.destroy_subscription(sub)


def test_the_picture_after_an_execution_with_the_arm_shows_the_whole_table(graph_client,
                                                                           world):
    by_hand = last_picture(graph_client, world, False, "by-hand")
    with_arm = last_picture(graph_client, world, True, "with-arm")
    differ = np.abs(by_hand.astype(int) - with_arm).max(axis=2) > 40
    # Blocks dropped by the arm rest within a millimetre or two of where a drop by hand
    # leaves them: a few edge pixels differ. The arm over a place covers thousands.
    assert differ.mean() < 0.005, f"{differ.mean():.2%} of the pixels differ"
