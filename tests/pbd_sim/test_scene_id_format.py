"""Scene ids (:mod:`pbd_sim.scene_ids`): new for every reset, saying the seed."""
from __future__ import annotations

import re

from pbd_sim.scene_ids import SceneIds, stable_scene_id


def test_every_reset_gets_a_new_id_that_says_the_seed():
    ids = SceneIds()
    made = [ids.fresh(5), ids.fresh(5), ids.fresh(12)]
    assert len(set(made)) == 3
    assert all(re.fullmatch(r"scene-seed(5|12)-[0-9a-z]{6}-[1-3]", i) for i in made), made
    assert made[0].startswith("scene-seed5-") and made[2].startswith("scene-seed12-")


def test_two_worlds_do_not_share_ids():
    # one in 36**6 that two runs draw the same token: the ids of a restarted world differ
    assert SceneIds().fresh(5) != SceneIds().fresh(5)


def test_the_stable_id_drops_only_the_worlds_token():
    assert stable_scene_id(SceneIds("abc123").fresh(5)) == "scene-seed5"
    for given in ("task1-random-s1-001", "proposal-003", "scene-seed5", "scene-00000000000000ff"):
        assert stable_scene_id(given) == given
