"""
Every pbd_msgs message and service survives a trip over DDS between two processes.

The peer process (interface_peer.py) builds the same sample instances from the same
seeds (sample_messages.py: every field non-default, nested messages and sequences
included); this process receives them and compares the plain-data forms field by field.
"""
from pathlib import Path

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from pbd_tools.interfaces import get_interface_class, list_package_interfaces
from pbd_tools.message_data import message_to_ordereddict
from sample_messages import sample_message

HERE = Path(__file__).parent
PEERS = HERE.parent / "peers"
MESSAGE_TYPES = list_package_interfaces("pbd_msgs", "msg")
SERVICE_TYPES = list_package_interfaces("pbd_msgs", "srv")


def test_the_package_lists_its_interfaces():
    # The lead's interface list (CMakeLists.txt), read independently of the ament index.
    cmake = (HERE.parents[1] / "ros2_ws/src/pbd_msgs/CMakeLists.txt").read_text()
    for type_string in MESSAGE_TYPES + SERVICE_TYPES:
        _, kind, name = type_string.split("/")
        assert f'"{kind}/{name}.{kind}"' in cmake
    assert (len(MESSAGE_TYPES) == cmake.count('"msg/')
            and len(SERVICE_TYPES) == cmake.count('"srv/'))


def test_samples_set_every_field_to_a_non_default_value():
    for type_string in MESSAGE_TYPES:
        cls = get_interface_class(type_string)
        sample = message_to_ordereddict(sample_message(cls))
        default = message_to_ordereddict(cls())
        for field, value in sample.items():
            assert value != default[field], (type_string, field)


@pytest.fixture(scope="module")
def peer(module_spawn):
    child = module_spawn.python(PEERS / "interface_peer.py", "pbd_msgs")
    child.wait_for_output("ready")
    return child


@pytest.fixture(scope="module")
def received(peer, ros_node):
    """Every message the peer latched, received by this process (type -> message)."""
    import time
    got = {}
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    for type_string in MESSAGE_TYPES:
        cls = get_interface_class(type_string)
        ros_node.create_subscription(cls, f"/test_msgs/{cls.__name__}",
                                     lambda msg, t=type_string: got.setdefault(t, msg), qos)
    end = time.monotonic() + 30
    while len(got) < len(MESSAGE_TYPES) and time.monotonic() < end:
        ros_node.executor_for_tests.spin_once(timeout_sec=0.05)
    return got


@pytest.mark.parametrize("type_string", MESSAGE_TYPES)
def test_message_round_trip(type_string, received):
    assert type_string in received, f"no {type_string} arrived within 30 s"
    cls = get_interface_class(type_string)
    expected = message_to_ordereddict(sample_message(cls, seed=7))
    assert message_to_ordereddict(received[type_string]) == expected


@pytest.mark.parametrize("type_string", SERVICE_TYPES)
def test_service_round_trip(type_string, peer, ros_node):
    srv = get_interface_class(type_string)
    client = ros_node.create_client(srv, f"/test_srvs/{srv.__name__}")
    try:
        assert client.wait_for_service(timeout_sec=30), f"{type_string} service not discovered"
        future = client.call_async(sample_message(srv.Request, seed=11))
        ros_node.executor_for_tests.spin_until_future_complete(future, timeout_sec=30)
        assert future.done(), f"no response from the {type_string} service in 30 s"
        assert (message_to_ordereddict(future.result())
                == message_to_ordereddict(sample_message(srv.Response, seed=13))), peer.output()
    finally:
        ros_node.destroy_client(client)


@pytest.mark.parametrize("type_string", MESSAGE_TYPES)
def test_announced_type_hash_is_the_one_bags_record(type_string, received, ros_node):
    """
    The RIHS01 hash the publisher announces in discovery is the one pbd record writes.

    The hash announced is what rosbag2 records; pbd record reads it from rosidl's
    generated .json.
    """
    from pbd_tools.message_definition import type_description_hash
    cls = get_interface_class(type_string)
    (info,) = ros_node.get_publishers_info_by_topic(f"/test_msgs/{cls.__name__}")
    assert str(info.topic_type_hash) == type_description_hash(type_string)
