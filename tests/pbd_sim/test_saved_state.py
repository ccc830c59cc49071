"""Messages kept in a session's state file come back equal; the session parameter's check."""
import json

import pytest

# A Placement as world.json and observer.json hold it, written by the converter the nodes
# had before pbd_tools.message_data was theirs (pbd_sim.nodes.saved_state.msg_to_data):
# a session saved then resumes.
SAVED_PLACEMENT = (
    '{"block_id":"block_2","final_pose":{"orientation":{"w":1.0,"x":0.0,"y":0.0,"z":0.0},'
    '"position":{"x":0.5,"y":-0.25,"z":0.02}},"header":{"frame_id":"world","stamp":'
    '{"nanosec":5,"sec":17}},"message":"placed","place_id":"place_1","placed_by":"instructor",'
    '"scene_id":"task1-random-s1-k3x9f2-001","success":true}')


def round_trip(msg):
    from pbd_tools.message_data import message_from_data, message_to_ordereddict
    return message_from_data(type(msg), json.loads(json.dumps(message_to_ordereddict(msg))),
                             strict=False)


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


def test_a_state_file_saved_before_reads_back_and_is_written_the_same():
    from pbd_msgs.msg import Placement
    from pbd_tools.message_data import message_from_data, message_to_ordereddict
    from pbd_tools.session_folders import json_line

    placement = message_from_data(Placement, json.loads(SAVED_PLACEMENT), strict=False)
    assert (placement.block_id, placement.header.stamp.sec) == ("block_2", 17)
    assert placement.final_pose.position.y == -0.25 and placement.success is True
    # written the same, with the one field added since: the session (issue 27), "" here
    assert placement.session_id == ""
    assert json_line(message_to_ordereddict(placement)) == SAVED_PLACEMENT.replace(
        '"success":true}', '"session_id":"","success":true}')


def test_saved_data_of_other_fields_is_passed_over_and_a_bad_value_refused():
    # strict=False: a field the messages no longer have (an older session) is passed
    # over; a value of the wrong kind (a file edited by hand) is refused by its path, which
    # the nodes report as a state they cannot restore.
    from pbd_msgs.msg import Placement
    from pbd_tools.message_data import message_from_data, MessageDataError

    data = dict(json.loads(SAVED_PLACEMENT), gone_field=3)
    assert message_from_data(Placement, data, strict=False).block_id == "block_2"
    data["final_pose"]["position"]["x"] = "half a metre"
    with pytest.raises(MessageDataError, match=r"^final_pose\.position\.x: expected a number"):
        message_from_data(Placement, data, strict=False)


@pytest.mark.parametrize("node", ["world", "observer", "instructor"])
@pytest.mark.parametrize("value, refused", [("", False), ("teach-1", False),
                                            ("../etc", True), (".hidden", True)])
def test_the_session_parameter_refuses_what_is_no_folder_name(node, value, refused):
    import importlib

    module = importlib.import_module(f"pbd_sim.nodes.{node}_node")
    session = next(p for p in module.PARAMETERS if p.name == "session")
    refusal = session.refusal(value)
    assert (refusal is not None) == refused
    if refused:
        assert refusal.startswith(f"bad session id {value!r}")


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
