"""
The declared schema of a teaching session's demonstrations, and every check against it.

The observer declares (``pbd_msgs/FeatureSchema``, latched) the feature names, the values
each feature may take and the structure of its demonstrations (one positive instance per
block). The learner and the proposer check every demonstration against that declaration,
never against the first demonstration they happen to see, so one stray message cannot fix
the schema for everything after it.

:class:`Intake` is their front door: it holds demonstrations (each within the bounds
already) until a schema is declared, then lets through only the ones that follow it.
Everything here is plain Python (no rclpy), so it is tested directly. The checks, in the
order they run (the cheap ones first, so a huge message is refused before anything is
built from it):

1. size: at most ``max_instances`` instances (counted before the message is converted);
   the demonstration, scene, block and place ids and the instructor's name at most
   :data:`pbd_tools.bounded.ID_CHARS` characters (a stored text is sent again in every
   ``history`` message), and so every value of a feature with no listed domain;
2. an id; at least one instance; feature names non-empty, unique and those of the schema;
3. every row has one value per feature, each in its feature's domain (an empty domain
   allows any finite number; "nan" and "inf" are never allowed);
4. labels 0 or 1, and not all 0;
5. with ``one_positive_per_block``: every instance names its block and place, no
   (block, place) pair twice, and every block exactly one positive instance. A
   correction from the executor (the block's right place positive, the robot's place
   negative, nothing else) has that structure too.

A demonstration id that is already stored is checked by :func:`content_difference`: the
same content is a harmless re-delivery, different content is refused.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import hashlib
import json
import math
from typing import Sequence

from pbd_tools.bounded import first_too_long, ID_CHARS, quote as _show, too_long

from .dataset import DatasetError


class SchemaError(DatasetError):
    """A demonstration (or a schema) that breaks the declared schema; nothing is changed."""


def _finite_text(value: str) -> bool:
    """Whether ``value`` reads as a finite number."""
    try:
        return math.isfinite(float(value))
    except ValueError:
        return False


def _not_finite(value: str) -> bool:
    """Whether ``value`` reads as a number that is not finite ("nan", "-inf", ...)."""
    try:
        return not math.isfinite(float(value))
    except ValueError:
        return False


@dataclass(frozen=True)
class FeatureSchema:
    """
    Feature names, the allowed values of each, and the structure of a demonstration.

    ``domains[j]`` lists the values feature ``j`` may take (empty: any finite number).
    ``perceived`` names the features read from a camera (the others come from other
    sensors; empty: not said). :meth:`make` checks a schema's own consistency;
    ``schema_id`` is a hash of the content.
    """

    feature_names: tuple[str, ...]
    domains: tuple[tuple[str, ...], ...]
    one_positive_per_block: bool = True
    _allowed: tuple[frozenset, ...] = field(default=(), repr=False, compare=False)
    perceived: tuple[str, ...] = ()

    @classmethod
    def make(cls, feature_names: Sequence[str], domains: Sequence[Sequence[str]],
             one_positive_per_block: bool = True,
             perceived: Sequence[str] = ()) -> "FeatureSchema":
        """Return the schema, or raise SchemaError for one that contradicts itself."""
        names = tuple(str(n) for n in feature_names)
        if not names:
            raise SchemaError("a schema needs at least one feature")
        _check_names(names, "schema")
        if len(domains) != len(names):
            raise SchemaError(f"schema has {len(names)} feature names but {len(domains)} "
                              "domains (one per feature)")
        values = tuple(tuple(str(v) for v in d) for d in domains)
        for name, domain in zip(names, values):
            if len(set(domain)) != len(domain):
                raise SchemaError(f"schema: the domain of {name} lists a value twice")
            bad = [v for v in domain if v == "" or _not_finite(v)]
            if bad:
                raise SchemaError(f"schema: the domain of {name} allows {_show(bad[0])}")
        seen = tuple(str(n) for n in perceived)
        unknown = [n for n in seen if n not in names]
        if unknown or len(set(seen)) != len(seen):
            raise SchemaError("schema: the perceived features must be feature names, each "
                              f"once ({_show(unknown[0]) if unknown else 'one is twice'})")
        return cls(names, values, bool(one_positive_per_block),
                   tuple(frozenset(d) for d in values), seen)

    @property
    def schema_id(self) -> str:
        """Return a hash of the content: equal schemas have equal ids, others differ."""
        content = [self.feature_names, self.domains, self.one_positive_per_block]
        # a schema that names no perceived feature keeps the id it had before they existed
        text = json.dumps(content + ([self.perceived] if self.perceived else []))
        return "schema-" + hashlib.sha256(text.encode()).hexdigest()[:16]

    def allowed(self, j: int) -> frozenset:
        """Return the set of values feature ``j`` may take (empty: any finite number)."""
        return self._allowed[j] if self._allowed else frozenset(self.domains[j])


def _check_names(names: Sequence[str], what: str) -> None:
    empty = [j for j, n in enumerate(names) if not n]
    if empty:
        raise SchemaError(f"{what}: feature name {empty[0]} is empty")
    seen: dict[str, int] = {}
    for j, name in enumerate(names):
        if name in seen:
            raise SchemaError(f"{what}: feature name {_show(name)} is given twice "
                              f"(columns {seen[name]} and {j})")
        seen[name] = j


@dataclass(frozen=True)
class DemonstrationInput:
    """A demonstration as received, before any check (all of a Demonstration message)."""

    demonstration_id: str
    feature_names: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    labels: tuple[int, ...]
    blocks: tuple[str, ...] | None = None    # None: the message names no block
    places: tuple[str, ...] | None = None
    instructor: str = ""
    scene_id: str = ""
    session_id: str = ""    # the teaching session it names ("": none); not its content

    @property
    def name(self) -> str:
        """Return how refusals name it."""
        return "demonstration " + (_show(self.demonstration_id) if self.demonstration_id
                                   else "(no id)")


# The default of the nodes' max_instances (learner, proposer) and the world's bound: a
# demonstration of more instances is refused everywhere alike.
MAX_INSTANCES = 2000


def check_size(instances: int, max_instances: int) -> None:
    """Refuse a demonstration of more than ``max_instances`` instances (cheap: a count)."""
    if instances > max_instances:
        raise SchemaError(f"{instances} instances, more than max_instances ({max_instances})")


def check_lengths(demo: DemonstrationInput) -> None:
    """Refuse an id or name longer than ``ID_CHARS`` (each is stored and sent again)."""
    why = first_too_long([("demonstration id", demo.demonstration_id),
                          ("scene id", demo.scene_id), ("instructor", demo.instructor)]
                         + [(f"instance {i}: {what}", value)
                            for what, ids in (("block id", demo.blocks),
                                              ("place id", demo.places))
                            for i, value in enumerate(ids or ())])
    if why:
        raise SchemaError(why)


def check_demonstration(schema: FeatureSchema, demo: DemonstrationInput,
                        max_instances: int) -> None:
    """Raise SchemaError with the first reason ``demo`` breaks ``schema``; else return."""
    n = len(demo.rows)
    check_size(n, max_instances)
    check_lengths(demo)
    if not demo.demonstration_id:
        raise SchemaError("a demonstration needs an id")
    if n == 0:
        raise SchemaError("a demonstration needs at least one instance")
    if len(demo.labels) != n:
        raise SchemaError(f"{n} rows but {len(demo.labels)} labels")
    names = tuple(demo.feature_names)
    _check_names(names, "demonstration")
    if names != schema.feature_names:
        raise SchemaError(_names_differ(names, schema))
    d = len(names)
    for i, row in enumerate(demo.rows):
        if len(row) != d:
            raise SchemaError(f"instance {i} has {len(row)} values, expected {d}")
        for j, value in enumerate(row):
            allowed = schema.allowed(j)
            if value in allowed:
                continue     # the common case; a domain never holds "nan" (make checks)
            if _not_finite(value):
                raise SchemaError(f"instance {i}: {names[j]}={_show(value)} is not finite")
            if allowed:
                raise SchemaError(f"instance {i}: {names[j]}={_show(value)} is not one of "
                                  f"{sorted(allowed)}")
            if len(value) > ID_CHARS:    # a free number: it is stored as it came
                raise SchemaError(too_long(f"instance {i}: {names[j]} value", value, ID_CHARS))
            if not _finite_text(value):
                raise SchemaError(f"instance {i}: {names[j]}={_show(value)} is not a number")
    for i, label in enumerate(demo.labels):
        if label not in (0, 1):
            raise SchemaError(f"instance {i} has label {label}; labels are 0 or 1")
    if not any(demo.labels):
        raise SchemaError(f"all {n} labels are 0: no positive instance")
    if schema.one_positive_per_block:
        _check_blocks(demo)


def _names_differ(names: tuple[str, ...], schema: FeatureSchema) -> str:
    declared = schema.feature_names
    first = next((j for j, (a, b) in enumerate(zip(names, declared)) if a != b),
                 min(len(names), len(declared)))
    given = _show(names[first]) if first < len(names) else "(none)"
    wanted = _show(declared[first]) if first < len(declared) else "(none)"
    return (f"feature names differ from the schema {schema.schema_id}: {len(names)} given, "
            f"{len(declared)} declared; column {first} is {given}, declared {wanted}")


def _check_blocks(demo: DemonstrationInput) -> None:
    """One positive per block, each (block, place) once, every instance naming both."""
    n = len(demo.rows)
    blocks = demo.blocks or ("",) * n
    places = demo.places or ("",) * n
    if len(blocks) != n or len(places) != n:
        raise SchemaError("every instance needs its block and place")
    seen: dict[tuple[str, str], int] = {}
    positives: dict[str, list[str]] = {}
    for i, (block, place, label) in enumerate(zip(blocks, places, demo.labels)):
        if not block or not place:
            raise SchemaError(f"instance {i} names no {'block' if not block else 'place'} "
                              "(the schema wants one positive per block)")
        if (block, place) in seen:
            raise SchemaError(f"block {_show(block)} is paired with place {_show(place)} "
                              f"twice (instances {seen[block, place]} and {i})")
        seen[block, place] = i
        positives.setdefault(block, [])
        if label:
            positives[block].append(place)
    for block, on in positives.items():
        if not on:
            raise SchemaError(f"block {_show(block)} has no positive instance (one per "
                              "block)")
        if len(on) > 1:
            raise SchemaError(f"block {_show(block)} has {len(on)} positive instances (on "
                              f"{', '.join(map(_show, on))}); one per block")


_CONTENT = ("feature_names", "rows", "labels", "blocks", "places", "scene_id")


def content_key(demo) -> tuple:
    """
    Return the content of a demonstration (stored or received) as one comparable tuple.

    Content is what is learnt (names, rows, labels, blocks, places) and the scene; who
    sent it and when are not. Equal keys: the same demonstration delivered again.
    """
    def plain(value):
        if value is None or isinstance(value, str):
            return value
        return tuple(plain(v) if isinstance(v, (list, tuple)) else v for v in value)
    return tuple(plain(getattr(demo, what)) for what in _CONTENT)


def content_difference(stored, demo: DemonstrationInput) -> str:
    """
    Return how ``demo`` differs from the stored demonstration of its id ("" for none).

    ``stored`` has the fields of :class:`DemonstrationInput` (a
    :class:`pbd_learner.demonstration_store.StoredDemonstration`); see :func:`content_key`.
    """
    for what, old, new in zip(_CONTENT, content_key(stored), content_key(demo)):
        if old == new:
            continue
        if what == "rows" and len(old) == len(new):
            i = next(i for i, (a, b) in enumerate(zip(old, new)) if a != b)
            return f"instance {i} has other values"
        if isinstance(old, tuple) and isinstance(new, tuple) and len(old) != len(new):
            return f"{what}: {len(old)} stored, {len(new)} now"
        return f"{what}: {_show(str(old))} stored, {_show(str(new))} now"
    return ""


@dataclass
class Intake:
    """
    The front door for demonstrations: held until a schema is declared, then checked.

    ``offer`` a received demonstration and get back the ones due now, each with the
    reason it is refused ("" when it follows the schema). Until the first schema arrives
    demonstrations wait here (at most ``hold_limit`` of them, each already within
    ``max_instances``): a learner started before the observer loses nothing. A new
    schema is taken only when the demonstrations already accepted (``accepted_names``,
    their feature names) follow it; otherwise it is refused.
    """

    max_instances: int
    hold_limit: int = 200
    schema: FeatureSchema | None = None
    held: list[DemonstrationInput] = field(default_factory=list)

    def set_schema(self, schema: FeatureSchema, accepted_names: tuple[str, ...] | None = None
                   ) -> list[tuple[DemonstrationInput, str]]:
        """
        Take ``schema`` (SchemaError when the accepted demonstrations contradict it).

        Returns the held demonstrations, now checked, in the order they came.
        """
        if accepted_names is not None and tuple(accepted_names) != schema.feature_names:
            raise SchemaError(f"schema {schema.schema_id} refused: the stored "
                              f"demonstrations have other feature names ("
                              f"{_names_differ(tuple(accepted_names), schema)}); a new schema "
                              "needs a fresh start")
        self.schema = schema
        held, self.held = self.held, []
        return [(demo, self.refusal(demo)) for demo in held]

    def offer(self, demo: DemonstrationInput) -> list[tuple[DemonstrationInput, str]]:
        """Return ``demo`` with its refusal ("" for none), or [] while it is held."""
        if self.schema is not None:
            return [(demo, self.refusal(demo))]
        try:
            check_size(len(demo.rows), self.max_instances)
            check_lengths(demo)
        except SchemaError as err:
            return [(demo, str(err))]
        if len(self.held) >= self.hold_limit:
            return [(demo, f"no schema declared yet, and {self.hold_limit} demonstrations "
                           "wait for one already")]
        self.held.append(demo)
        return []

    def refusal(self, demo: DemonstrationInput) -> str:
        """Return why ``demo`` breaks the schema ("" when it follows it)."""
        try:
            check_demonstration(self.schema, demo, self.max_instances)
        except SchemaError as err:
            return str(err)
        return ""
