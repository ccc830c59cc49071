"""
Bounded waits for DDS discovery, and listings of the ROS 2 graph.

A new participant learns of the others from their discovery announcements. Measured
here (Fast DDS 2.14, the Jazzy default RMW, LOCALHOST range) a new participant often
sees the existing ones only at their next periodic announcement, which Fast DDS sends
every 3 s by default: discovery took 0.05-2.5 s. No answer is ever final, so every
wait here is bounded and documented instead:

- :func:`settled_graph` listens for at least ``spin_time`` seconds (default 3.5 s: one
  announcement period and a margin; ros2cli avoids the wait with its daemon) and then
  as long as the graph keeps changing, until it has been unchanged for ``quiet``
  seconds or ``max_time`` has passed.
- :func:`wait_until` spins until a condition on the graph holds or a timeout passes;
  commands that wait for something specific (a topic's publisher, a service) use it
  and return as soon as it is there.
"""
from __future__ import annotations

import time
from typing import Callable, NamedTuple

DEFAULT_SPIN_TIME = 3.5
DEFAULT_QUIET = 0.5


class GraphSnapshot(NamedTuple):
    """What one participant has discovered: nodes, and topics with their types."""

    nodes: tuple[str, ...]                      # fully qualified names, sorted
    topics: tuple[tuple[str, tuple[str, ...]], ...]  # (name, types), sorted by name


def join_name(namespace: str, name: str) -> str:
    """Return the fully qualified node name ``/ns/name`` (``/name`` in the root namespace)."""
    return namespace.rstrip("/") + "/" + name


def snapshot(node) -> GraphSnapshot:
    """Return the graph as ``node`` sees it now, its own hidden node left out."""
    own = join_name(node.get_namespace(), node.get_name())
    nodes = sorted(join_name(ns, n) for n, ns in node.get_node_names_and_namespaces())
    topics = sorted((t, tuple(types)) for t, types in node.get_topic_names_and_types())
    return GraphSnapshot(tuple(n for n in nodes if n != own), tuple(topics))


def _spin_for(node, seconds: float) -> None:
    import rclpy
    end = time.monotonic() + seconds
    while True:
        left = end - time.monotonic()
        if left <= 0:
            return
        rclpy.spin_once(node, timeout_sec=min(left, 0.05))


def settled_graph(node, spin_time: float = DEFAULT_SPIN_TIME, quiet: float = DEFAULT_QUIET,
                  max_time: float | None = None) -> GraphSnapshot:
    """
    Return the graph once discovery has settled (see the module docstring for the bound).

    ``max_time`` defaults to ``spin_time + 4 * quiet``.
    """
    if max_time is None:
        max_time = spin_time + 4 * quiet
    start = time.monotonic()
    _spin_for(node, spin_time)
    current = snapshot(node)
    stable_since = time.monotonic()
    while time.monotonic() - start < max_time and time.monotonic() - stable_since < quiet:
        _spin_for(node, 0.05)
        latest = snapshot(node)
        if latest != current:
            current, stable_since = latest, time.monotonic()
    return current


def wait_until(node, condition: Callable[[], object], timeout: float,
               stop: Callable[[], bool] | None = None) -> object:
    """
    Spin ``node`` until ``condition()`` is truthy (returned) or ``timeout`` s pass (None).

    ``stop`` (e.g. a StopSignal's is_set) ends the wait early, also returning None.
    """
    end = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() >= end or (stop is not None and stop()):
            return None
        _spin_for(node, min(0.05, max(0.0, end - time.monotonic())))


def topic_types(node, topic: str) -> list[str]:
    """Return the types published or subscribed on ``topic`` as known now (empty if unknown)."""
    for name, types in node.get_topic_names_and_types():
        if name == topic:
            return list(types)
    return []


def wait_for_topic_type(node, topic: str, timeout: float, stop=None) -> str | None:
    """
    Return the single type of ``topic`` once some publisher of it is discovered.

    Raises ValueError when the graph shows more than one type for the topic.
    """
    def known():
        if not node.get_publishers_info_by_topic(topic):
            return None
        return topic_types(node, topic) or None

    types = wait_until(node, known, timeout, stop)
    if types is None:
        return None
    if len(types) > 1:
        raise ValueError(f"topic {topic} has more than one type: {', '.join(types)}")
    return types[0]
