"""message_to_ordereddict / message_to_yaml / set_message_fields and type strings."""
from collections import OrderedDict
import math

from geometry_msgs.msg import Pose
import pytest
import yaml

from pbd_msgs.msg import DecisionNode, Instance, SceneObject, TaskModel
from pbd_msgs.srv import Judge
from pbd_tools.interfaces import (
    get_interface_class, InterfaceError, split_type_string, type_string_of)
from pbd_tools.message_data import (
    message_from_data, message_to_ordereddict, message_to_yaml, MessageDataError,
    set_message_fields)


def _decision_node():
    node = DecisionNode()
    node.feature = "object.color"
    node.branch_values = ["red", "green"]
    node.children = [1, 2]
    node.label = 1
    node.positive_fraction = 0.25
    node.samples = 8
    return node


def test_yaml_matches_ros2_topic_echo_layout():
    # Written by hand in the layout ``ros2 topic echo`` prints (block style, fields in
    # declaration order, sequences as "- item" lines, empty strings as '').
    expected = (
        "feature: object.color\n"
        "branch_values:\n"
        "- red\n"
        "- green\n"
        "children:\n"
        "- 1\n"
        "- 2\n"
        "label: 1\n"
        "positive_fraction: 0.25\n"
        "samples: 8\n")
    assert message_to_yaml(_decision_node()) == expected


def test_yaml_of_nested_messages_and_empty_fields():
    obj = SceneObject(id="block_0", kind=SceneObject.KIND_BLOCK)
    obj.pose.position.x = 1.5
    text = message_to_yaml(obj)
    assert text.startswith("id: block_0\nkind: 0\npose:\n  position:\n    x: 1.5\n    y: 0.0\n")
    assert text.endswith("attributes: []\n")
    assert "  orientation:\n    x: 0.0\n    y: 0.0\n    z: 0.0\n    w: 1.0\n" in text


def test_ordereddict_holds_plain_python_values():
    data = message_to_ordereddict(_decision_node())
    assert list(data) == list(DecisionNode.get_fields_and_field_types())
    assert data["children"] == [1, 2] and type(data["children"]) is list
    assert all(type(v) is int for v in data["children"])  # not array.array / numpy
    model = TaskModel(tree=[_decision_node()])
    plain = message_to_ordereddict(model)
    assert isinstance(plain["tree"][0], OrderedDict)
    assert plain["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}


def test_unicode_text_is_kept_in_yaml():
    text = message_to_yaml(Instance(block_id="blöck ✓"))
    assert yaml.safe_load(text)["block_id"] == "blöck ✓"


def test_set_message_fields_from_plain_data():
    values = {
        "revision": 3, "strategy": "paper", "subset": ["a", "b"], "scores": [1, 0.5],
        "header": {"stamp": {"sec": 12}, "frame_id": "world"},
        "tree": [{"feature": "x", "children": [4], "branch_values": ["v"]}],
        "alternatives": [{"features": ["c"]}],
    }
    model = set_message_fields(TaskModel(), values)
    assert model.revision == 3 and model.strategy == "paper"
    assert list(model.subset) == ["a", "b"] and list(model.scores) == [1.0, 0.5]
    assert model.header.stamp.sec == 12 and model.header.stamp.nanosec == 0
    assert model.header.frame_id == "world"
    assert model.tree[0].feature == "x" and list(model.tree[0].children) == [4]
    assert model.alternatives[0].features == ["c"]
    assert model.train_accuracy == 0.0  # fields not named keep their value


def test_round_trip_through_yaml():
    model = TaskModel(revision=9, subset=["p"], scores=[math.pi], tree=[_decision_node()])
    back = set_message_fields(TaskModel(), yaml.safe_load(message_to_yaml(model)))
    assert back == model


def test_set_message_fields_on_a_service_request():
    request = set_message_fields(Judge.Request(), {"execution_id": "e1", "correct": True})
    assert request.execution_id == "e1" and request.correct is True


@pytest.mark.parametrize("values, where", [
    ({"revison": 1}, "revison"),                           # unknown field
    ({"revision": -1}, "revision"),                        # out of uint32 range
    ({"revision": 2 ** 32}, "revision"),
    ({"revision": "3"}, "revision"),                       # text for a number
    ({"revision": 1.5}, "revision"),
    ({"converged": 1}, "converged"),                       # number for a bool
    ({"strategy": 5}, "strategy"),
    ({"subset": "ab"}, "subset"),                          # text for a list
    ({"header": 5}, "header"),                             # scalar for a message
    ({"tree": [{"label": 300}]}, "tree[0].label"),         # uint8 range, nested
    ({"tree": [{"nope": 1}]}, "tree[0].nope"),
    ({"header": {"stamp": {"sec": 2 ** 31}}}, "header.stamp.sec"),
])
def test_bad_values_are_refused_with_the_field_path(values, where):
    model = TaskModel(revision=7)
    with pytest.raises(MessageDataError) as err:
        set_message_fields(model, values)
    assert str(err.value).startswith(where + ":")
    assert model.revision == 7


def test_an_error_in_a_later_field_changes_nothing():
    model = TaskModel(revision=7, strategy="paper", subset=["a"])
    with pytest.raises(MessageDataError):
        set_message_fields(model, {"strategy": "exact", "subset": ["b"], "revision": -3})
    assert (model.revision, model.strategy, list(model.subset)) == (7, "paper", ["a"])


def test_a_nested_mapping_builds_a_fresh_nested_message():
    model = TaskModel()
    model.header.stamp.sec = 5
    set_message_fields(model, {"header": {"frame_id": "map"}})
    assert model.header.frame_id == "map" and model.header.stamp.sec == 0


def test_message_from_data_builds_a_new_message_with_the_same_checks():
    model = message_from_data(TaskModel, {"revision": 4, "tree": [{"feature": "x"}]})
    assert model.revision == 4 and model.tree[0].feature == "x" and model.strategy == ""
    with pytest.raises(MessageDataError, match=r"^tree\[0\]\.label: 300 is outside uint8"):
        message_from_data(TaskModel, {"tree": [{"label": 300}]})
    with pytest.raises(MessageDataError, match=r"^message: expected a mapping"):
        message_from_data(TaskModel, ["revision", 4])


def test_strict_false_passes_over_unknown_fields_and_checks_the_rest():
    values = {"revision": 2, "gone": 1, "tree": [{"feature": "x", "gone_too": []}]}
    with pytest.raises(MessageDataError, match="^gone: TaskModel has no field 'gone'"):
        message_from_data(TaskModel, values)
    model = message_from_data(TaskModel, values, strict=False)
    assert model.revision == 2 and model.tree[0].feature == "x"
    with pytest.raises(MessageDataError, match=r"^scores\[1\]: expected a number"):
        set_message_fields(TaskModel(), {"scores": [0.5, "high"], "gone": 1}, strict=False)


def test_a_refused_value_is_quoted_short():
    huge = "x" * 100_000
    with pytest.raises(MessageDataError) as err:
        set_message_fields(TaskModel(), {"revision": huge})
    assert str(err.value).startswith("revision: expected an integer") and len(str(err.value)) < 200
    with pytest.raises(MessageDataError) as err:
        set_message_fields(TaskModel(), {huge: 1})
    assert len(str(err.value)) < 1000


def test_a_message_value_must_be_of_its_fields_type():
    model = set_message_fields(TaskModel(), {"tree": [_decision_node()]})
    assert model.tree[0] == _decision_node()
    with pytest.raises(MessageDataError, match=r"^tree\[0\]: expected a DecisionNode"):
        set_message_fields(TaskModel(), {"tree": [Instance()]})


def test_float32_fields_are_kept_in_range():
    from geometry_msgs.msg import Vector3Stamped   # float64: no bound but the double's
    from std_msgs.msg import ColorRGBA              # float32
    assert message_from_data(ColorRGBA, {"r": 0.5, "a": 1}).a == 1.0
    with pytest.raises(MessageDataError, match=r"^g: 1e\+39 is outside float32's range"):
        message_from_data(ColorRGBA, {"g": 1e39})
    assert message_from_data(Vector3Stamped, {"vector": {"x": 1e39}}).vector.x == 1e39


def test_type_strings_resolve_to_classes():
    assert get_interface_class("pbd_msgs/msg/TaskModel") is TaskModel
    assert get_interface_class("geometry_msgs/Pose") is Pose  # short form means msg
    assert get_interface_class("pbd_msgs/srv/Judge") is Judge
    assert type_string_of(TaskModel()) == "pbd_msgs/msg/TaskModel"
    assert type_string_of(Judge) == "pbd_msgs/srv/Judge"
    assert split_type_string("a/srv/B") == ("a", "srv", "B")


@pytest.mark.parametrize("bad", ["TaskModel", "pbd_msgs/TaskModel/x", "pbd_msgs/foo/TaskModel",
                                 "pbd_msgs/msg/NoSuchType", "no_such_pkg/msg/X", "/msg/X"])
def test_bad_type_strings_are_refused(bad):
    with pytest.raises(InterfaceError):
        get_interface_class(bad)


def test_bytes_are_yaml_as_rosidl_runtime_py_prints_them():
    # ros2 topic echo prints a byte as the character of its code, not !!binary base64.
    from diagnostic_msgs.msg import DiagnosticStatus

    from pbd_tools.message_data import field_to_yaml

    text = message_to_yaml(DiagnosticStatus(level=DiagnosticStatus.ERROR, name="n"))
    assert text.startswith('level: "\\x02"\nname: n\n'), text
    assert yaml.safe_load(text)["level"] == "\x02"
    assert field_to_yaml(b"\x00") == '"\\0"\n' and field_to_yaml(7) == "7\n"
    assert message_to_yaml(DiagnosticStatus(level=DiagnosticStatus.OK)).startswith('level: "\\0"')
