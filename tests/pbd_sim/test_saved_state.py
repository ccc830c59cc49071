"""Messages kept in a session's state file come back equal; the session parameter's check."""
import json

import pytest


def round_trip(msg):
    from pbd_sim.nodes.saved_state import msg_from_data, msg_to_data
    return msg_from_data(type(msg), json.loads(json.dumps(msg_to_data(msg))))


def test_messages_with_nested_messages_arrays_and_stamps_come_back_equal():
    from pbd_msgs.msg import Demonstration, Instance
    from pbd_msgs.srv import ResetScene
    from pbd_sim.matching_task import scene_from_seed, TASKS
    from pbd_sim.nodes.scene_msgs import scene_to_msg

    scene = scene_to_msg(scene_from_seed(TASKS["task1"], 3), {"b0": ((0.1, 0.2, 0.3),)})
    scene.header.stamp.sec, scene.header.stamp.nanosec = 17, 123
    answer = ResetScene.Response(success=True, message="scene loaded", scene=scene)
    demo = Demonstration(demonstration_id="demo-x", feature_names=["a", "b"],
                         instances=[Instance(block_id="b0", place_id="p1", values=["1", "x"],
                                             label=1)])
    for msg in (scene, answer, demo):
        assert round_trip(msg) == msg
    assert round_trip(scene) != scene_to_msg(scene_from_seed(TASKS["task1"], 4))


@pytest.mark.parametrize("value, refused", [("", False), ("teach-1", False),
                                            ("../etc", True), (".hidden", True)])
def test_the_session_parameter_refuses_what_is_no_folder_name(value, refused):
    from pbd_sim.nodes.saved_state import session_refusal
    assert (session_refusal(value) is not None) == refused


def test_the_world_keeps_the_last_answers_per_kind_and_fewer_resets():
    # A reset's answer holds its scene: few of them are kept, so the state file stays
    # small (it is written on every placement); retries come a few requests later.
    from pbd_sim.nodes.world_node import Answers, ANSWERS_KEPT, RESET_ANSWERS_KEPT

    answers = Answers()
    for k in range(RESET_ANSWERS_KEPT + 5):
        answers.put("reset", f"r{k}", {"success": True, "k": k})
    for k in range(ANSWERS_KEPT + 5):
        answers.put("place", f"p{k}", {"success": True, "k": k})
    answers.put("place", "busy", {"success": False, "busy": True})   # only for now: not kept
    assert answers.get("reset", "r4") is None and answers.get("reset", "r5")["k"] == 5
    assert answers.get("place", "p4") is None and answers.get("place", "p5")["k"] == 5
    assert answers.get("place", "busy") is None
    # Saved from the JSON made as each answer came, which says what data() says.
    assert json.loads(answers.json()) == json.loads(json.dumps(answers.data()))
    assert list(json.loads(answers.json())) == ["place", "reset"]
    again = Answers(json.loads(answers.json()))                 # as saved and restored
    assert again.json() == answers.json()
    assert again.get("reset", f"r{RESET_ANSWERS_KEPT + 4}") == {
        "success": True, "k": RESET_ANSWERS_KEPT + 4}
    assert len(again.data()["reset"]) == RESET_ANSWERS_KEPT
