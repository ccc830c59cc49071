"""
Bounds: on what comes from outside, and on what a long session keeps.

How long an id or a text from outside may be, and how much of a bad one a refusal
quotes; and bounded memory for long sessions (:func:`keep_newest`).

Every node takes ids and texts from whoever publishes or calls (``ros2 topic pub``, a raw
rclpy client), so each is bounded where it comes in: an id is at most :data:`ID_CHARS`
characters, a free text (an instructor's name, an answer) at most :data:`TEXT_CHARS`
(:func:`too_long` says why one is refused). A refusal never echoes the input back whole:
:func:`quote` shows at most :data:`QUOTE_CHARS` characters of it, and :func:`cut` bounds a
whole report (``pbd_tools.health`` cuts every status text with it, so a node that quotes
carelessly still publishes no megabytes).

Plain Python with no imports of the project: the learning core and the simulation
library use it too (docs/architecture.md, "bounds").
"""
from __future__ import annotations

from typing import MutableMapping

#: The longest id taken from outside: demonstration, scene, block, place, request,
#: question, execution ids (a generated one is under 40 characters).
ID_CHARS = 128
#: The longest free text taken from outside: an instructor's name, an answer.
TEXT_CHARS = 1000
#: A refusal quotes at most this many characters of the input it refuses.
QUOTE_CHARS = 40
#: A status report (``/pbd/status``, ``/diagnostics``) is at most this many characters.
REPORT_CHARS = 2000
#: The longest side of an image a node takes in (a camera frame is 640x480); a bigger
#: one is refused before its pixels are read.
IMAGE_SIDE = 4096
#: What one ``pbd_msgs/Detections`` holds at most (the bounds in its .msg files, which
#: tests/pbd_msgs checks against these): objects in a frame, attributes of an object,
#: values of an attribute, characters of a value or an attribute's name, of a kind.
DETECTIONS_MAX = 64
ATTRIBUTES_MAX = 8
HYPOTHESES_MAX = 16
NAME_CHARS = 64
KIND_CHARS = 16


def quote(value, limit: int = QUOTE_CHARS) -> str:
    """Return ``repr(value)``, cut to ``limit`` characters and then saying how long it was."""
    text = repr(value)
    if len(text) <= limit:
        return text
    size = len(value) if isinstance(value, str) else len(text)
    return text[:limit] + f"... ({size} characters)"


def cut(text: str, limit: int = REPORT_CHARS) -> str:
    """Return ``text``, or its first ``limit`` characters and how long it was."""
    if len(text) <= limit:
        return text
    return text[:limit] + f"... (cut: {len(text)} characters)"


def too_long(what: str, value: str, limit: int = ID_CHARS) -> str:
    """Return why ``value`` (named ``what``) is refused as too long; "" when it is not."""
    if len(value) <= limit:
        return ""
    return f"{what} {quote(value)} is longer than {limit} characters"


def first_too_long(fields, limit: int = ID_CHARS) -> str:
    """Return why the first too long of ``fields`` ((name, text) pairs) is refused, or ""."""
    for what, value in fields:
        if why := too_long(what, value, limit):
            return why
    return ""


def keep_newest(mapping: MutableMapping, limit: int) -> list:
    """
    Drop the oldest keys of ``mapping`` beyond ``limit``; return the dropped keys.

    "Oldest" is insertion order (a ``dict``'s): a node that re-inserts a key it updates
    (``pop`` then set) keeps it as the newest. A node that keeps an entry per model or per
    execution calls this after each insertion, so its memory and its state file stay the
    same size however long the session runs.
    """
    dropped = []
    while len(mapping) > limit:
        key = next(iter(mapping))
        del mapping[key]
        dropped.append(key)
    return dropped
