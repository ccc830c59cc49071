"""Hand-written references shared by the sim tests (independent of pbd_sim's own tables)."""

# (object value, place value) pairs that correspond: equal colors, sizes and binary
# features; cube-rectangle and cylinder-ellipse for shapes.
REF_MATCH = {
    ("red", "red"), ("green", "green"), ("cube", "rectangle"), ("cylinder", "ellipse"),
    ("1", "1"), ("2", "2"), ("0", "0"),
}


def ref_matches(rule, block, place):
    return all((block.attributes[a], place.attributes[b]) in REF_MATCH for a, b in rule.pairs)


def ref_type(values):
    """Rule-visible type from raw values, by a table independent of the module's value order."""
    code = {"red": 0, "green": 1, "cube": 0, "cylinder": 1, "rectangle": 0, "ellipse": 1,
            "1": 0, "2": 1, "0": 0}
    return tuple(code[v] for v in values)


def ref_assignment(scene, rule):
    """Map block id -> its single matching place id (asserts there is exactly one)."""
    out = {}
    for b in scene.blocks:
        hits = [q.id for q in scene.places if ref_matches(rule, b, q)]
        assert len(hits) == 1, (scene.scene_id, b.id, hits)
        out[b.id] = hits[0]
    return out
