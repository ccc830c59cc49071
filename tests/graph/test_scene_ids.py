"""
Fresh scene ids: resetting the world to the same seed twice gives two scenes.

Each is demonstrated and learnt (world, observer and learner as processes, a person's
calls).

Before, both resets gave ``scene-seed5``, and the observer refused the second
demonstration as "already demonstrated".
"""
from __future__ import annotations

from conftest import node_command


def _demonstrate(graph_client, seed: int) -> tuple[str, str]:
    """Reset to ``seed``, put every block on its place, finish: (scene id, demo id)."""
    from pbd_msgs.srv import FinishDemonstration, PlaceBlock, ResetScene
    from pbd_sim.matching_task import PAPER_TASK, demonstrate
    from pbd_sim.nodes.scene_msgs import scene_from_msg

    call = graph_client.call
    reset = call(ResetScene, "/pbd/world/reset_scene", ResetScene.Request(seed=seed))
    assert reset.success, reset.message
    scene = scene_from_msg(reset.scene)
    for block_id, place_id in demonstrate(scene, PAPER_TASK).items():
        done = call(PlaceBlock, "/pbd/world/place_block",
                    PlaceBlock.Request(block_id=block_id, place_id=place_id,
                                       placed_by="instructor"))
        assert done.success, done.message
    finished = None
    for _ in range(100):   # the observer reads the scene and placements on topics, later
        finished = call(FinishDemonstration, "/pbd/observer/finish",
                        FinishDemonstration.Request(instructor="human"))
        if finished.success or "already demonstrated" in finished.message:
            break
        graph_client.spin_until(lambda: False, 0.1)
    assert finished.success, finished.message
    return scene.scene_id, finished.demonstration_id


def test_the_same_seed_twice_gives_two_scenes_both_learnt(spawn, graph_client, tmp_path):
    world = spawn(node_command("pbd_sim", "world"))
    spawn(node_command("pbd_sim", "observer"))
    learner = spawn(node_command("pbd_learner", "learner", database=tmp_path / "demos.sqlite3",
                                 fresh_start=True))
    world.wait_for_output("tabletop ready")
    learner.wait_for_output("stored demonstrations")

    first_scene, first = _demonstrate(graph_client, 5)
    graph_client.wait_model(lambda m: m.last_demonstration_id == first)
    second_scene, second = _demonstrate(graph_client, 5)
    model = graph_client.wait_model(lambda m: m.last_demonstration_id == second)

    assert first_scene != second_scene and first != second
    assert first_scene.startswith("scene-seed5-") and second_scene.startswith("scene-seed5-")
    assert (first, second) == (f"demo-{first_scene}", f"demo-{second_scene}")
    assert model.demonstrations == 2
