"""
Malformed demonstrations and a status watcher, for test_bad_input and test_fuzz.

Each mutation turns a good demonstration (every block on one place, one positive and a
negative per other place) into one the learner must refuse, and names the words its
refusal gives. They change the message in place.
"""
from __future__ import annotations

import copy


def _positive(msg, rng):
    """Index of a random positive instance."""
    return int(rng.choice([i for i, inst in enumerate(msg.instances) if inst.label == 1]))


def _negative(msg, rng):
    return int(rng.choice([i for i, inst in enumerate(msg.instances) if inst.label == 0]))


def stray_31_columns(msg, rng):
    msg.feature_names = list(msg.feature_names) + ["object.stray"]
    for inst in msg.instances:
        inst.values = list(inst.values) + ["1"]


def empty_feature_names(msg, rng):
    msg.feature_names = []


def blank_feature_name(msg, rng):
    names = list(msg.feature_names)
    names[int(rng.integers(len(names)))] = ""
    msg.feature_names = names


def labels_all_0(msg, rng):
    for inst in msg.instances:
        inst.label = 0


def nan_value(msg, rng):
    inst = msg.instances[int(rng.integers(len(msg.instances)))]
    values = list(inst.values)
    values[int(rng.integers(len(values)))] = str(rng.choice(["nan", "NaN", "inf", "-inf"]))
    inst.values = values


def outside_domain(msg, rng):
    inst = msg.instances[int(rng.integers(len(msg.instances)))]
    values = list(inst.values)
    values[int(rng.integers(len(values)))] = str(rng.choice(["purple", "3", "", "x" * 5000]))
    inst.values = values


def short_row(msg, rng):
    inst = msg.instances[int(rng.integers(len(msg.instances)))]
    inst.values = list(inst.values)[:-int(rng.integers(1, 5))]


def bad_label(msg, rng):
    msg.instances[int(rng.integers(len(msg.instances)))].label = int(rng.integers(2, 256))


def block_without_positive(msg, rng):
    msg.instances[_positive(msg, rng)].label = 0


def two_positives(msg, rng):
    msg.instances[_negative(msg, rng)].label = 1


def duplicate_pair(msg, rng):
    i = _negative(msg, rng)
    twin = next(inst for inst in msg.instances
                if inst.block_id == msg.instances[i].block_id and inst.label == 1)
    msg.instances[i].place_id = twin.place_id


def no_block_ids(msg, rng):
    for inst in msg.instances:
        inst.block_id = ""


def no_instances(msg, rng):
    msg.instances = []


# name -> (mutation, words of the learner's refusal)
MUTATIONS = {
    "stray_31_columns": (stray_31_columns, "feature names differ from the schema"),
    "empty_feature_names": (empty_feature_names, "feature names differ from the schema"),
    "blank_feature_name": (blank_feature_name, "is empty"),
    "labels_all_0": (labels_all_0, "labels are 0: no positive instance"),
    "nan_value": (nan_value, "is not finite"),
    "outside_domain": (outside_domain, "is not one of"),
    "short_row": (short_row, "values, expected 30"),
    "bad_label": (bad_label, "labels are 0 or 1"),
    "block_without_positive": (block_without_positive, "has no positive instance"),
    "two_positives": (two_positives, "positive instances (on"),
    "duplicate_pair": (duplicate_pair, "twice (instances"),
    "no_block_ids": (no_block_ids, "names no block"),
    "no_instances": (no_instances, "at least one instance"),
}


def malformed(good, name: str, demo_id: str, rng):
    """Return a copy of ``good`` under ``demo_id``, broken by mutation ``name``; its words."""
    mutate, words = MUTATIONS[name]
    msg = copy.deepcopy(good)
    msg.demonstration_id = demo_id
    mutate(msg, rng)
    return msg, words


def under_id(msg, demo_id: str):
    """
    Copy ``msg`` under ``demo_id``.

    Given a stored id: another demonstration's content under a known id, as a stray
    publisher would send it.
    """
    msg = copy.deepcopy(msg)
    msg.demonstration_id = demo_id
    return msg


class StatusWatch:
    """Every NodeStatus of one node, in order, from a test's rclpy node."""

    def __init__(self, ros_node, node_name: str):
        from pbd_msgs.msg import NodeStatus
        from pbd_tools import graph
        from pbd_tools.qos import profile

        self.node_name, self.spin_until = node_name, ros_node.spin_until
        self.seen: list = []
        ros_node.create_subscription(
            NodeStatus, graph.STATUS.path,
            lambda s: self.seen.append(s) if s.node == node_name else None,
            profile(graph.STATUS, 1000))

    def wait(self, test, timeout: float = 60.0, after: int = 0):
        """Return the first status (from index ``after``) that passes ``test``."""
        def found():
            return next((s for s in self.seen[after:] if test(s)), None)
        assert self.spin_until(lambda: found() is not None, timeout), (
            f"no such status of {self.node_name} within {timeout} s; seen: "
            f"{[(s.level, s.subject[:40], s.message[:120]) for s in self.seen[after:]][-20:]}")
        return found()
