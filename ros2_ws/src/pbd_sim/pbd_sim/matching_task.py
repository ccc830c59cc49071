"""
The matching task of the seed paper: blocks, places, rules, sampling and judging.

Every object (block or place) carries the 15 attributes of Table I; an instance of the
learning problem is one (block, place) pair described by 30 features, the block's
attributes under ``object.`` and the place's under ``place.``, labelled 1 when the
instructor put the block on that place and 0 otherwise.

Correspondence of values
------------------------
Every attribute has exactly two values, listed in ``BLOCK_VALUES`` and ``PLACE_VALUES`` in
an order chosen so that *the i-th block value corresponds to the i-th place value*:
colors are equal (red-red, green-green), shapes follow ``SHAPE_MATCH`` (cube-rectangle,
cylinder-ellipse), sizes are equal and the redundant features f1..f10 are equal. A rule
pair ``(a, b)`` therefore holds for a block ``o`` and a place ``q`` iff

    index(BLOCK_VALUES[a], o[a]) == index(PLACE_VALUES[b], q[b]).

A :class:`MatchingRule` is a conjunction of such pairs. Pairs may cross attributes of the
same kind (a block's rim color against a place's body color) but never kinds (a color
against a shape), where "corresponds" would mean nothing.

Types and why the places cover every combination
------------------------------------------------
With ``k`` rule pairs, the rule only sees a block through its *type*
``t(o) = (index of o[a_1], ..., index of o[a_k])`` in ``{0,1}^k`` and a place through its
type ``t(q)`` built from the place attributes ``b_1..b_k``; the block matches the place iff
``t(o) == t(q)``. So a block has exactly one matching place iff its type occurs exactly
once among the places. For the paper's domain (``k = 2``, 4 places) the 4 places must have
4 distinct types, i.e. cover the 4 combinations once each (in random order); then *any*
block, whatever its attributes, has exactly one matching place. In general
:func:`sample_scene` gives the places distinct types and draws each block's type from the
types present, which needs ``n_places <= 2**k``.

Goal-state instances
--------------------
An instance seen through the rule is a (block type, place type) pair: ``2**k * 2**k`` of
them, 16 for two pairs (4 positive, 12 negative). A demonstration covers the 4 pairs of
every block type it contains, so one scene whose 5 blocks include all 4 types covers all 16.

Determinism: every random choice comes from the ``numpy.random.Generator`` passed in.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import itertools
from typing import Mapping, Sequence

import numpy as np

ATTRIBUTES: tuple[str, ...] = (
    "background_color", "bounding_color", "outside_shape", "inside_shape", "size",
) + tuple(f"f{i}" for i in range(1, 11))

FEATURE_NAMES: tuple[str, ...] = (tuple(f"object.{a}" for a in ATTRIBUTES)
                                  + tuple(f"place.{a}" for a in ATTRIBUTES))

_COLORS = ("red", "green")
_BINARY = ("0", "1")

# Value order matters: index i of a block attribute corresponds to index i of a place attribute.
BLOCK_VALUES: dict[str, tuple[str, str]] = {
    "background_color": _COLORS, "bounding_color": _COLORS,
    "outside_shape": ("cube", "cylinder"), "inside_shape": ("cube", "cylinder"),
    "size": ("1", "2"), **{f"f{i}": _BINARY for i in range(1, 11)},
}
PLACE_VALUES: dict[str, tuple[str, str]] = {
    "background_color": _COLORS, "bounding_color": _COLORS,
    "outside_shape": ("rectangle", "ellipse"), "inside_shape": ("rectangle", "ellipse"),
    "size": ("1", "2"), **{f"f{i}": _BINARY for i in range(1, 11)},
}
SHAPE_MATCH: dict[str, str] = {"cube": "rectangle", "cylinder": "ellipse"}

# Kind of each attribute; a rule pair must join two attributes of the same kind.
_KIND = {"background_color": "color", "bounding_color": "color",
         "outside_shape": "shape", "inside_shape": "shape", "size": "size",
         **{f"f{i}": "binary" for i in range(1, 11)}}

_VALUES = {"block": BLOCK_VALUES, "place": PLACE_VALUES}


def corresponds(object_attribute: str, object_value: str,
                place_attribute: str, place_value: str) -> bool:
    """Whether a block value and a place value correspond (same index in their value lists)."""
    return (BLOCK_VALUES[object_attribute].index(object_value)
            == PLACE_VALUES[place_attribute].index(place_value))


# --------------------------------------------------------------------------- scene data

@dataclass(frozen=True)
class SceneObject:
    """A block or a place with its 15 attribute values (validated, copied on creation)."""

    id: str  # noqa: A003 (the id field of pbd_msgs/msg/SceneObject)
    kind: str
    attributes: dict[str, str] = field(hash=False)

    def __post_init__(self):
        if self.kind not in _VALUES:
            raise ValueError(f"object {self.id!r}: kind must be 'block' or 'place', "
                             f"not {self.kind!r}")
        attrs = dict(self.attributes)
        missing = [a for a in ATTRIBUTES if a not in attrs]
        extra = [a for a in attrs if a not in ATTRIBUTES]
        if missing or extra:
            raise ValueError(f"object {self.id!r}: missing attributes {missing}, "
                             f"unknown attributes {extra}")
        allowed = _VALUES[self.kind]
        for a in ATTRIBUTES:
            if attrs[a] not in allowed[a]:
                raise ValueError(f"{self.kind} {self.id!r}: {a}={attrs[a]!r} is not one of "
                                 f"{allowed[a]}")
        # Keep attributes in the canonical order; a private copy so callers cannot mutate it.
        object.__setattr__(self, "attributes", {a: attrs[a] for a in ATTRIBUTES})

    def to_dict(self) -> dict:
        return {"id": self.id, "kind": self.kind, "attributes": dict(self.attributes)}

    @classmethod
    def from_dict(cls, d: Mapping) -> "SceneObject":
        return cls(str(d["id"]), str(d["kind"]), dict(d["attributes"]))


@dataclass(frozen=True)
class Scene:
    """
    One demonstration's (or execution's) world: blocks on the left, places on the right.

    ``seed`` is the integer that seeded this scene's private generator (drawn from the
    caller's generator), kept for provenance: ``scene_from_seed(rule, scene.seed)``
    reproduces a scene of :func:`sample_scene`.
    """

    scene_id: str
    seed: int
    blocks: tuple[SceneObject, ...]
    places: tuple[SceneObject, ...]

    def __post_init__(self):
        object.__setattr__(self, "blocks", tuple(self.blocks))
        object.__setattr__(self, "places", tuple(self.places))
        ids = [o.id for o in self.blocks + self.places]
        if len(set(ids)) != len(ids):
            raise ValueError(f"scene {self.scene_id!r}: object ids are not unique: {ids}")
        for o in self.blocks:
            if o.kind != "block":
                raise ValueError(f"scene {self.scene_id!r}: {o.id!r} is listed as a block "
                                 f"but has kind {o.kind!r}")
        for o in self.places:
            if o.kind != "place":
                raise ValueError(f"scene {self.scene_id!r}: {o.id!r} is listed as a place "
                                 f"but has kind {o.kind!r}")

    def block(self, block_id: str) -> SceneObject:
        for b in self.blocks:
            if b.id == block_id:
                return b
        raise KeyError(f"scene {self.scene_id!r} has no block {block_id!r}")

    def place(self, place_id: str) -> SceneObject:
        for q in self.places:
            if q.id == place_id:
                return q
        raise KeyError(f"scene {self.scene_id!r} has no place {place_id!r}")

    def to_dict(self) -> dict:
        return {"scene_id": self.scene_id, "seed": int(self.seed),
                "blocks": [b.to_dict() for b in self.blocks],
                "places": [q.to_dict() for q in self.places]}

    @classmethod
    def from_dict(cls, d: Mapping) -> "Scene":
        try:
            return cls(str(d["scene_id"]), int(d["seed"]),
                       tuple(SceneObject.from_dict(b) for b in d["blocks"]),
                       tuple(SceneObject.from_dict(q) for q in d["places"]))
        except KeyError as err:
            raise ValueError(f"scene dictionary lacks the key {err.args[0]!r}") from None


# --------------------------------------------------------------------------- rules

@dataclass(frozen=True)
class MatchingRule:
    """The instructor's hidden rule: every (object attribute, place attribute) pair corresponds."""

    name: str
    pairs: tuple[tuple[str, str], ...]

    def __post_init__(self):
        pairs = tuple((str(a), str(b)) for a, b in self.pairs)
        if not pairs:
            raise ValueError(f"rule {self.name!r} needs at least one attribute pair")
        for a, b in pairs:
            for attr in (a, b):
                if attr not in _KIND:
                    raise ValueError(f"rule {self.name!r}: unknown attribute {attr!r}; "
                                     f"expected one of {ATTRIBUTES}")
            if _KIND[a] != _KIND[b]:
                raise ValueError(f"rule {self.name!r}: cannot pair {a!r} ({_KIND[a]}) "
                                 f"with {b!r} ({_KIND[b]})")
        for side in (0, 1):
            used = [p[side] for p in pairs]
            if len(set(used)) != len(used):
                raise ValueError(f"rule {self.name!r}: attribute used twice on the "
                                 f"{'object' if side == 0 else 'place'} side: {used}")
        object.__setattr__(self, "pairs", pairs)

    @property
    def object_attributes(self) -> tuple[str, ...]:
        return tuple(a for a, _ in self.pairs)

    @property
    def place_attributes(self) -> tuple[str, ...]:
        return tuple(b for _, b in self.pairs)

    @property
    def relevant_features(self) -> tuple[str, ...]:
        """Return the rule's true features, in FEATURE_NAMES order."""
        wanted = ({f"object.{a}" for a in self.object_attributes}
                  | {f"place.{b}" for b in self.place_attributes})
        return tuple(f for f in FEATURE_NAMES if f in wanted)

    @property
    def n_types(self) -> int:
        """Count the block (or place) types the rule distinguishes, ``2**len(pairs)``."""
        return 2 ** len(self.pairs)

    def block_type(self, block: SceneObject) -> tuple[int, ...]:
        _expect(block, "block")
        return tuple(BLOCK_VALUES[a].index(block.attributes[a]) for a in self.object_attributes)

    def place_type(self, place: SceneObject) -> tuple[int, ...]:
        _expect(place, "place")
        return tuple(PLACE_VALUES[b].index(place.attributes[b]) for b in self.place_attributes)

    def violations(self, block: SceneObject, place: SceneObject) -> list[str]:
        """Human-readable list of the pairs that do not correspond (empty = match)."""
        _expect(block, "block")
        _expect(place, "place")
        out = []
        for a, b in self.pairs:
            ov, pv = block.attributes[a], place.attributes[b]
            if not corresponds(a, ov, b, pv):
                out.append(f"object.{a}={ov} does not match place.{b}={pv}")
        return out

    def matches(self, block: SceneObject, place: SceneObject) -> bool:
        return not self.violations(block, place)

    def to_dict(self) -> dict:
        return {"name": self.name, "pairs": [list(p) for p in self.pairs]}

    @classmethod
    def from_dict(cls, d: Mapping) -> "MatchingRule":
        return cls(str(d["name"]), tuple(tuple(p) for p in d["pairs"]))


def _expect(obj: SceneObject, kind: str) -> None:
    if obj.kind != kind:
        raise ValueError(f"expected a {kind}, got {obj.kind} {obj.id!r}")


# The paper's five tasks have four true features each (two pairs); only task1 is named in the
# paper (Table II). The others cover the remaining visible attributes, and task5 crosses
# attributes of the same kind (rim color against body color, decal against outline).
TASKS: dict[str, MatchingRule] = {
    "task1": MatchingRule("task1", (("background_color", "background_color"),
                                    ("outside_shape", "outside_shape"))),
    "task2": MatchingRule("task2", (("bounding_color", "bounding_color"),
                                    ("inside_shape", "inside_shape"))),
    "task3": MatchingRule("task3", (("background_color", "background_color"),
                                    ("size", "size"))),
    "task4": MatchingRule("task4", (("outside_shape", "outside_shape"),
                                    ("bounding_color", "bounding_color"))),
    "task5": MatchingRule("task5", (("bounding_color", "background_color"),
                                    ("inside_shape", "outside_shape"))),
}
PAPER_TASK = TASKS["task1"]


# --------------------------------------------------------------------------- sampling

def rule_types(rule: MatchingRule) -> list[tuple[int, ...]]:
    """Every type a block or place can have under ``rule``: ``{0,1}^k`` in order."""
    return list(itertools.product((0, 1), repeat=len(rule.pairs)))


def check_sizes(rule: MatchingRule, n_blocks: int, n_places: int) -> None:
    """Raise ValueError unless every block can have exactly one matching place (see above)."""
    if n_blocks < 1:
        raise ValueError(f"n_blocks must be at least 1, got {n_blocks}")
    if not 1 <= n_places <= rule.n_types:
        raise ValueError(f"rule {rule.name!r} tells {rule.n_types} place types apart; every "
                         f"block can have exactly one matching place only if places have "
                         f"distinct types, so n_places must be in 1..{rule.n_types}, "
                         f"got {n_places}")


def _make_object(kind: str, oid: str, relevant: Sequence[str], typ: Sequence[int],
                 noise: Mapping[str, int]) -> SceneObject:
    """Object whose relevant attributes take the value indices ``typ`` and others ``noise``."""
    values = _VALUES[kind]
    idx = dict(noise)
    idx.update(zip(relevant, typ))
    return SceneObject(oid, kind, {a: values[a][idx[a]] for a in ATTRIBUTES})


def build_scene(rule, scene_id, seed, block_types, place_types, block_noise, place_noise):
    """
    Return a scene of the given block and place types.

    Its i-th block has type ``block_types[i]`` on the rule's attributes and ``block_noise[i]``
    (value indices) elsewhere; the same for places.
    """
    blocks = tuple(_make_object("block", f"b{i}", rule.object_attributes, t, block_noise[i])
                   for i, t in enumerate(block_types))
    places = tuple(_make_object("place", f"p{j}", rule.place_attributes, t, place_noise[j])
                   for j, t in enumerate(place_types))
    return Scene(scene_id, int(seed), blocks, places)


def draw_seed(rng: np.random.Generator) -> int:
    """Return a scene seed drawn from ``rng``."""
    return int(rng.integers(0, 2 ** 63 - 1))


def scene_from_seed(rule: MatchingRule, seed: int, *, n_blocks: int = 5, n_places: int = 4,
                    scene_id: str | None = None) -> Scene:
    """
    Return the random instructor's scene generated from ``default_rng(seed)``.

    The generator is private to this scene.

    Sampling: the places get ``n_places`` distinct types drawn without replacement from
    ``{0,1}^k`` (for the paper's domain: a random permutation of all 4), each block's type is
    drawn uniformly from the types present among the places, and every attribute outside the
    rule is uniform and independent. When ``n_places == 2**k`` this is the same as drawing
    every block attribute uniformly.
    """
    check_sizes(rule, n_blocks, n_places)
    g = np.random.default_rng(seed)
    types = rule_types(rule)
    place_types = [types[i] for i in g.permutation(len(types))[:n_places]]
    block_types = [place_types[i] for i in g.integers(0, n_places, size=n_blocks)]
    block_noise = [dict(zip(ATTRIBUTES, g.integers(0, 2, size=len(ATTRIBUTES)).tolist()))
                   for _ in range(n_blocks)]
    place_noise = [dict(zip(ATTRIBUTES, g.integers(0, 2, size=len(ATTRIBUTES)).tolist()))
                   for _ in range(n_places)]
    return build_scene(rule, scene_id or f"scene-{seed:016x}", seed, block_types,
                       place_types, block_noise, place_noise)


def sample_scene(rule: MatchingRule, rng: np.random.Generator, *, n_blocks: int = 5,
                 n_places: int = 4, scene_id: str | None = None) -> Scene:
    """
    Return a random instructor's scene: every block has exactly one matching place.

    Draws one integer seed from ``rng`` and builds the scene with :func:`scene_from_seed`,
    so the same generator state always gives the same scene.
    """
    check_sizes(rule, n_blocks, n_places)  # fail before consuming the generator
    return scene_from_seed(rule, draw_seed(rng), n_blocks=n_blocks, n_places=n_places,
                           scene_id=scene_id)


# --------------------------------------------------------------------------- demonstration

def demonstrate(scene: Scene, rule: MatchingRule) -> dict[str, str]:
    """
    Return the instructor's move for every block: its one matching place under ``rule``.

    Raises ValueError if a block has no or several matching places (a scene not made for
    this rule).
    """
    out = {}
    for b in scene.blocks:
        hits = [q.id for q in scene.places if rule.matches(b, q)]
        if len(hits) != 1:
            raise ValueError(f"scene {scene.scene_id!r}: block {b.id!r} has {len(hits)} "
                             f"matching places under rule {rule.name!r} ({hits}); "
                             f"expected exactly one")
        out[b.id] = hits[0]
    return out


def _check_block_ids(scene: Scene, block_ids) -> None:
    """Raise ValueError naming the ids that are not blocks of ``scene``."""
    known = {b.id for b in scene.blocks}
    unknown = [k for k in block_ids if k not in known]
    if unknown:
        raise ValueError(f"scene {scene.scene_id!r} has no blocks {unknown}")


def instances(scene: Scene, assignment: Mapping[str, str]
              ) -> list[tuple[str, str, list[str], int]]:
    """
    One instance per (block, place) pair, blocks then places in scene order.

    ``values`` follow FEATURE_NAMES (block attributes, then place attributes); ``label`` is 1
    for the place the block was put on, so each block yields 1 positive and
    ``n_places - 1`` negatives. Every block must be assigned to a place of the scene.
    """
    place_ids = {q.id for q in scene.places}
    _check_block_ids(scene, assignment)
    out = []
    for b in scene.blocks:
        target = assignment.get(b.id)
        if target not in place_ids:
            raise ValueError(f"scene {scene.scene_id!r}: block {b.id!r} is assigned to "
                             f"{target!r}, which is not one of its places {sorted(place_ids)}")
        bvals = [b.attributes[a] for a in ATTRIBUTES]
        for q in scene.places:
            out.append((b.id, q.id, bvals + [q.attributes[a] for a in ATTRIBUTES],
                        int(q.id == target)))
    return out


def coded_instances(scene: Scene, assignment: Mapping[str, str]):
    """Instances as 0/1 value indices (n, 30) and labels (n,), for the instructor's scoring."""
    rows = instances(scene, assignment)
    tables = [BLOCK_VALUES[a] for a in ATTRIBUTES] + [PLACE_VALUES[a] for a in ATTRIBUTES]
    X = np.array([[t.index(v) for t, v in zip(tables, r[2])] for r in rows], dtype=np.int64)
    y = np.array([r[3] for r in rows], dtype=np.int64)
    return X, y


def demonstration_record(scene: Scene, rule: MatchingRule,
                         assignment: Mapping[str, str] | None = None) -> dict:
    """
    Return the instructor's demonstration of ``scene`` as one JSONL line of ``./pbd learn``.

    ``{"features": FEATURE_NAMES, "instances": [[30 values], ...], "labels": [0/1, ...],
    "blocks": [...], "places": [...]}`` (each instance's block and place) plus
    ``"demonstration_id"`` and ``"scene_id"``. ``assignment`` (block id -> place id)
    defaults to the rule's (:func:`demonstrate`); pass another for a demonstration with
    mistakes.
    """
    rows = instances(scene, assignment if assignment is not None else demonstrate(scene, rule))
    return {"demonstration_id": f"demo-{scene.scene_id}", "scene_id": scene.scene_id,
            "features": list(FEATURE_NAMES),
            "instances": [r[2] for r in rows], "labels": [r[3] for r in rows],
            "blocks": [r[0] for r in rows], "places": [r[1] for r in rows]}


def correction_id(execution_id: str) -> str:
    """Return the demonstration id of the corrections given with the verdict on an execution."""
    return f"correction-{execution_id}"


def correction_record(scene: Scene, corrections: Mapping[str, tuple[str, str | None]],
                      demonstration_id: str) -> dict:
    """
    Return a correction of the robot's execution as a partial demonstration record.

    ``corrections`` maps a block id to (the place it belongs on, the place the robot put
    it on or None): the right place is a positive instance, the robot's a negative (the
    block's other places say nothing: the instructor did not judge them). ValueError
    names an unknown block or place, or a "correction" to where the robot put it.
    """
    _check_block_ids(scene, corrections)
    place_ids = {q.id for q in scene.places}
    rows, labels, blocks, places = [], [], [], []
    for block_id, (right, robot) in corrections.items():
        for pid in (right, robot):
            if pid is not None and pid not in place_ids:
                raise ValueError(f"scene {scene.scene_id!r} has no place {pid!r}")
        if right == robot:
            raise ValueError(f"{block_id} is on {right} already: that corrects nothing")
        block = scene.block(block_id)
        for pid, label in ((right, 1), (robot, 0)):
            if pid is None:
                continue
            place = scene.place(pid)
            rows.append([block.attributes[a] for a in ATTRIBUTES]
                        + [place.attributes[a] for a in ATTRIBUTES])
            labels.append(label)
            blocks.append(block_id)
            places.append(pid)
    return {"demonstration_id": demonstration_id, "scene_id": scene.scene_id,
            "features": list(FEATURE_NAMES), "instances": rows, "labels": labels,
            "blocks": blocks, "places": places}


def judge(scene: Scene, rule: MatchingRule, final_places: Mapping[str, str | None]
          ) -> list[tuple[str, bool, str]]:
    """
    Return the instructor's judgment, block by block, in scene order.

    A block is correct iff it ended on a place that matches it under ``rule``. A block
    missing from ``final_places`` or mapped to None counts as not placed (incorrect).
    Unknown block or place ids are an error (the execution belongs to another scene).
    """
    _check_block_ids(scene, final_places)
    out = []
    for b in scene.blocks:
        pid = final_places.get(b.id)
        if pid is None:
            out.append((b.id, False, f"{b.id} was not placed on any place"))
            continue
        try:
            q = scene.place(pid)
        except KeyError:
            raise ValueError(f"scene {scene.scene_id!r}: block {b.id!r} reported on "
                             f"unknown place {pid!r}") from None
        bad = rule.violations(b, q)
        if bad:
            out.append((b.id, False, f"{b.id} on {pid}: " + "; ".join(bad)))
        else:
            out.append((b.id, True, f"{b.id} on {pid}: matches under {rule.name}"))
    return out
