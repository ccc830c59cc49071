"""
Scene ids: a new one for every seeded reset of the world, saying the seed.

The world names the scene it samples from seed 5 ``scene-seed5-k3x9f2-1``: the seed, a
token of this world process (six random base-36 characters, drawn once when it starts)
and the number of the reset in that process. So resetting to the same seed twice gives
two scenes, each demonstrated once (the observer refuses a second demonstration of one
scene id, and the learner counts a demonstration id once), and a restarted world does
not reuse the ids of the one before (issue 14 needs ids unique across restarts): within
a process by construction, across processes with odds of one in 36**6 per pair of runs.

A scene given to the world (``use_given_scene``) keeps the id its caller chose (the
scripted instructor's name the demonstration; the console reloads the scene being
demonstrated under the same id).

:func:`stable_scene_id` drops the token, for what must not change from run to run (the
observer seeds its misreadings with it, so a seeded run reads the same scenes the same way).
"""
from __future__ import annotations

import re
import secrets
import string

_ALPHABET = string.digits + string.ascii_lowercase
_TOKEN = re.compile(r"^(scene-seed\d+)-[0-9a-z]{6}-\d+$")


def run_token() -> str:
    """Six random base-36 characters, this world process's part of its scene ids."""
    return "".join(secrets.choice(_ALPHABET) for _ in range(6))


class SceneIds:
    """The ids of the scenes one world samples from seeds, each new."""

    def __init__(self, token: str | None = None):
        """``token`` defaults to a fresh :func:`run_token`."""
        self.token = token or run_token()
        self.resets = 0

    def fresh(self, seed: int) -> str:
        """Return the id of the next scene sampled from ``seed``."""
        self.resets += 1
        return f"scene-seed{int(seed)}-{self.token}-{self.resets}"


def stable_scene_id(scene_id: str) -> str:
    """``scene_id`` without the world's run token and reset number (``scene-seed5``)."""
    match = _TOKEN.match(scene_id)
    return match.group(1) if match else scene_id
