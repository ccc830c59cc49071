"""
QoS profiles: the graph's own (from its declared intent), and one that matches any publishers.

:func:`profile` is the profile a node of the graph uses for one of its topics
(:mod:`pbd_tools.graph` states each topic's intent, latched or events, and depth).

:func:`matching_qos` is for tools that subscribe to a topic they do not own.

A subscription matches a publisher when it asks for no more than is offered: a
reliable subscription does not match a best-effort publisher, and a transient_local one
does not match a volatile publisher. So, as ``ros2 topic echo`` does, ask for reliable
only if *every* publisher is reliable, and for transient_local only if every publisher
is (which is what makes latched topics such as /pbd/model arrive at once).

The history depth of a publisher is not announced in discovery (endpoint info says
depth 0), so the depth is the caller's choice: how many latched samples a late
subscriber can receive at once.
"""
from __future__ import annotations

from collections import deque
import threading
from typing import Iterable

from .graph import LATCHED, SENSOR, Topic

DURABILITY_CHOICES = ("auto", "volatile", "transient_local")


def profile(topic: Topic, depth: int | None = None):
    """
    Return the ``QoSProfile`` of a graph topic.

    Keep last ``depth`` (default the topic's); reliable; transient_local when the topic
    is latched or the camera's sensor stream (a reader that connects late gets the
    newest frames from the writer's history: see :mod:`pbd_tools.graph`), volatile for
    events.

    A reader that must see every sample of a latched history (a test, a recorder) may
    ask for a deeper ``depth`` than the publisher keeps.
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST,
                      depth=topic.depth if depth is None else depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=(DurabilityPolicy.TRANSIENT_LOCAL
                                  if topic.qos in (LATCHED, SENSOR)
                                  else DurabilityPolicy.VOLATILE))


RELIABILITY_CHOICES = ("auto", "reliable", "best_effort")


def action_feedback_profile():
    """
    Return the QoS of an action's feedback topic (rclpy's ActionServer default).

    Reliable, volatile, keep last 10: for a reader of ``graph.Action.feedback_topic``
    that is not the goal's client (the console showing every execution's progress).
    """
    from rclpy.qos import QoSProfile

    return QoSProfile(depth=10)


def action_status_profile():
    """Return the QoS of an action's status topic (``graph.Action.status_topic``), latched."""
    from rclpy.qos import qos_profile_action_status_default

    return qos_profile_action_status_default


def matching_qos(publisher_profiles: Iterable, depth: int = 10,
                 durability: str = "auto", reliability: str = "auto"):
    """
    Return a keep-last ``QoSProfile`` of ``depth`` compatible with all ``publisher_profiles``.

    ``durability``/``reliability`` other than "auto" override the choice.
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    profiles = list(publisher_profiles)
    if durability not in DURABILITY_CHOICES:
        raise ValueError(f"durability must be one of {DURABILITY_CHOICES}, not {durability!r}")
    if reliability not in RELIABILITY_CHOICES:
        raise ValueError(f"reliability must be one of {RELIABILITY_CHOICES}, not {reliability!r}")
    if durability == "auto":
        latched = bool(profiles) and all(
            p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
        durability = "transient_local" if latched else "volatile"
    if reliability == "auto":
        # With no publisher known yet, reliable is the ROS default and matches most.
        reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
        reliability = "reliable" if reliable else "best_effort"
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if durability == "transient_local"
                    else DurabilityPolicy.VOLATILE),
        reliability=(ReliabilityPolicy.RELIABLE if reliability == "reliable"
                     else ReliabilityPolicy.BEST_EFFORT))


def describe_qos(profile) -> str:
    """``reliable, transient_local, depth 1``-style summary of a profile."""
    return (f"{profile.reliability.name.lower()}, {profile.durability.name.lower()}, "
            f"depth {profile.depth}")


def subscribe_latched(node, msg_type, topic: Topic, callback, **kwargs) -> list:
    """
    Subscribe ``topic`` (a latched one) so that a publisher of any durability is heard.

    Two subscriptions with the same callback: the topic's own (transient_local: the
    history a late joiner needs) and a volatile one, which is all a default-QoS publisher
    (``ros2 topic pub``, a plain rclpy publisher) matches; a transient_local subscription
    refuses such a publisher for incompatible durability. A latched publisher matches
    both, so ``callback`` gets each of its messages twice and must ignore repeats (the
    learner, the proposer and the executor de-duplicate by id); a message equal to one
    of the last ``topic.depth`` delivered is dropped here already, so the second copy of
    a refused message is not refused (and reported) twice. ``kwargs`` go to
    ``create_subscription`` (a callback group). Returns both subscriptions.
    """
    from rclpy.event_handler import SubscriptionEventCallbacks

    once = _Once(callback, topic.depth)
    # The latched one does not warn of a volatile publisher ("incompatible durability"):
    # the volatile one hears it (and still warns of a real mismatch, best effort).
    quiet = SubscriptionEventCallbacks(incompatible_qos=lambda _event: None)
    return [node.create_subscription(msg_type, topic.name, once, profile(topic),
                                     event_callbacks=quiet, **kwargs),
            node.create_subscription(msg_type, topic.name, once, _volatile(topic), **kwargs)]


def subscribe_stream(node, msg_type, topic: Topic, callback, **kwargs) -> list:
    """
    Subscribe ``topic`` (the camera's stream) transient_local, and volatile once needed.

    The world's stream is transient_local, so a reader that connects late gets the
    writer's newest frames from DDS itself. A transient_local subscription refuses a
    volatile publisher ("incompatible durability": a bag recorded before the stream was
    transient_local, a plain rclpy publisher, ``ros2 topic pub``). When one is
    discovered, a volatile subscription with the same ``callback`` is added, once, with
    an INFO; from then on a transient_local publisher's frames come twice, and
    ``callback`` must pass over a repeat (the perception node and the console do, by
    stamp). Not two subscriptions from the start, as :func:`subscribe_latched` makes: a
    frame is a megabyte. ``kwargs`` go to ``create_subscription``. Returns the
    subscriptions (the list grows by the volatile one when it is made).
    """
    from rclpy.event_handler import SubscriptionEventCallbacks
    from rclpy.qos import QoSPolicyKind

    subscriptions: list = []

    def on_incompatible(event) -> None:
        if event.last_policy_kind != QoSPolicyKind.DURABILITY or len(subscriptions) > 1:
            return
        subscriptions.append(node.create_subscription(msg_type, topic.name, callback,
                                                      _volatile(topic), **kwargs))
        node.get_logger().info(f"{topic.name}: a volatile publisher; reading it too")

    events = SubscriptionEventCallbacks(incompatible_qos=on_incompatible)
    subscriptions.append(node.create_subscription(msg_type, topic.name, callback,
                                                  profile(topic), event_callbacks=events,
                                                  **kwargs))
    return subscriptions


def _volatile(topic: Topic):
    """Return :func:`profile` of ``topic``, volatile: what any publisher of it matches."""
    from rclpy.qos import DurabilityPolicy

    volatile = profile(topic)
    volatile.durability = DurabilityPolicy.VOLATILE
    return volatile


class _Once:
    """``callback``, but not again for a message equal to one of the last ``depth``."""

    def __init__(self, callback, depth: int):
        self.callback = callback
        self.recent: deque = deque(maxlen=depth)
        self.lock = threading.Lock()

    def __call__(self, msg) -> None:
        with self.lock:
            if any(msg == seen for seen in self.recent):
                return
            self.recent.append(msg)
        self.callback(msg)
