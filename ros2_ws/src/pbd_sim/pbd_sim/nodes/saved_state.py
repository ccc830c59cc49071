"""
The ``session`` parameter of the sim nodes.

A node with ``session`` set keeps its durable state in ``state_file(session, "<node>.json")``
(:mod:`pbd_tools.session_folders`); the messages in it are stored as plain JSON data
(:func:`pbd_tools.message_data.message_to_ordereddict`) and read back as messages
(:func:`pbd_tools.message_data.set_message_fields`, ``strict=False``).

A node that keeps no state (the proposer, the console) still takes ``session``
(:func:`own_session_param`): it refuses the messages of another one. Two graphs in one
namespace hear each other; :func:`pbd_tools.health.refused_foreign` reports (WARN, which
clears) a message that names another session.
"""
from __future__ import annotations

from pbd_tools.parameters import Param
from pbd_tools.session_folders import session_id_refusal


def session_param(node: str) -> Param:
    """Return the read-only ``session`` parameter of ``node`` (module docstring)."""
    return Param("session", "", f"keep the {node}'s state in this session's {node}.json "
                 "('': in memory only)", read_only=True, check=session_id_refusal)


def own_session_param(node: str) -> Param:
    """Return the read-only ``session`` parameter of a node that keeps no state."""
    return Param("session", "", f"the teaching session of the {node}: messages naming "
                 "another one are refused ('': none refused)", read_only=True,
                 check=session_id_refusal)
