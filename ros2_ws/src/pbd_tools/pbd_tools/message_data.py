"""
ROS 2 messages <-> plain Python data, and the YAML that ``ros2 topic echo`` prints.

The one converter of the project: ``pbd echo`` and the command line's YAML input use it,
and so do the nodes' JSON state files (:mod:`pbd_tools.session_folders`), a scene of
which is converted after every move; so it is generic and fast.

Generic over every generated message class: a message's fields are listed by
``get_fields_and_field_types()`` (name -> IDL type text, in declaration order) and
described by ``SLOT_TYPES`` (rosidl_parser.definition types, in the same order). What
they say of a class is read once (:func:`_fields`): reading the type texts again for
every message was half the time of turning a scene into data and three quarters of
turning it back.

Plain data is built from ``dict``/``list``/``bool``/``int``/``float``/``str``/``bytes``:
a message becomes an ``OrderedDict`` of its fields, a sequence or array a ``list``
(:func:`message_to_ordereddict`). :func:`set_message_fields` is the inverse
(:func:`message_from_data` makes a new message), and checks what it is given: an
unknown field, a value of the wrong kind or out of range is a ``MessageDataError``
naming the field path, and the message is left as it was. Data a node wrote itself,
possibly with a version of the messages that had other fields (the state file of an
older session), is read with ``strict=False``: keys that name no field are passed over,
the values are checked all the same.
"""
from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Mapping
from dataclasses import dataclass
import functools
import importlib
import math
import sys
from typing import Any, NamedTuple

from rosidl_parser.definition import (
    AbstractGenericString,
    AbstractNestedType,
    AbstractWString,
    Array,
    BasicType,
    BoundedSequence,
    NamespacedType,
)
import yaml

_SHOWN = 60   # characters of a refused value that an error message quotes


class MessageDataError(ValueError):
    """Plain data that does not fit a message's fields."""


class _Misfit(Exception):
    """A value that does not fit, on its way up to the field path that names it."""

    def __init__(self, reason: str, where: str = ""):
        super().__init__(reason)
        self.reason, self.where = reason, where

    def at(self, name: str) -> "_Misfit":
        """Return the misfit one level up: inside field (or item) ``name``."""
        inner = self.where
        self.where = name + ("." + inner if inner and not inner.startswith("[") else inner)
        return self


def _shown(value: Any) -> str:
    """Return ``repr(value)``, cut to :data:`_SHOWN` characters (never a whole bad input)."""
    text = repr(value)
    return text if len(text) <= _SHOWN else text[:_SHOWN] + "..."


def is_message(value: object) -> bool:
    """Tell whether ``value`` is an instance of a generated ROS message class."""
    return hasattr(type(value), "get_fields_and_field_types") and hasattr(value, "SLOT_TYPES")


# what a field holds
_SCALAR, _SCALARS, _MESSAGE, _MESSAGES = "scalar", "scalars", "message", "messages"


class _Field(NamedTuple):
    """One field of a message class, as the converters need it."""

    name: str
    kind: str                  # _SCALAR, _SCALARS (array or sequence), _MESSAGE, _MESSAGES
    slot: Any                  # its rosidl type
    cls: type | None           # the class of its message (or of its items), else None


def _kind(slot: Any) -> str:
    """Return what a field of rosidl type ``slot`` holds (_SCALAR ... _MESSAGES)."""
    nested = isinstance(slot, AbstractNestedType)
    item = slot.value_type if nested else slot
    if isinstance(item, NamespacedType):
        return _MESSAGES if nested else _MESSAGE
    return _SCALARS if nested else _SCALAR


@functools.lru_cache(maxsize=None)
def _fields(cls: type) -> tuple[_Field, ...]:
    """Return the fields of message class ``cls``, in declaration order (made once a class)."""
    fields = []
    for name, slot in zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES):
        kind = _kind(slot)
        item = slot.value_type if isinstance(slot, AbstractNestedType) else slot
        module = (importlib.import_module(".".join(item.namespaces))
                  if kind in (_MESSAGE, _MESSAGES) else None)
        fields.append(_Field(name, kind, slot, module and getattr(module, item.name)))
    return tuple(fields)


def field_slots(msg_or_cls: Any) -> list[tuple[str, Any]]:
    """``(field name, rosidl type)`` pairs of a message or message class, in order."""
    cls = msg_or_cls if isinstance(msg_or_cls, type) else type(msg_or_cls)
    return [(f.name, f.slot) for f in _fields(cls)]


# -- message -> plain data ------------------------------------------------------------------

@dataclass(frozen=True)
class _Shortening:
    """How ``ros2 topic echo`` shortens what it prints (:func:`message_to_ordereddict`)."""

    truncate_length: int | None
    no_arr: bool
    no_str: bool

    def cut(self, items: list) -> tuple[list, bool]:
        """Return a sequence's first ``truncate_length`` items, and whether that left some."""
        if self.truncate_length is None or len(items) <= self.truncate_length:
            return items, False
        return items[:self.truncate_length], True

    def value(self, value: Any) -> Any:
        """Return a primitive value shortened (strings and bytes; others as they are)."""
        if isinstance(value, str):
            if self.no_str:
                return f"<string length: <{len(value)}>>"
            if self.truncate_length is not None and len(value) > self.truncate_length:
                return value[:self.truncate_length] + "..."
        elif isinstance(value, bytes):
            if self.truncate_length is not None and len(value) > self.truncate_length:
                return value[:self.truncate_length] + b"..."
        return value


def message_to_ordereddict(msg: Any, *, truncate_length: int | None = None,
                           no_arr: bool = False, no_str: bool = False) -> OrderedDict:
    """
    Return a message as an ``OrderedDict`` of plain data, fields in declaration order.

    The options are ``ros2 topic echo``'s (rosidl_runtime_py's): ``truncate_length`` cuts
    every sequence, array, string and bytes value longer than it to its first
    ``truncate_length`` items followed by ``'...'``; ``no_arr`` replaces every array or
    sequence field by ``<sequence type: T, length: N>`` (``<array type: T[N]>``,
    ``<sequence type: T[MAX], length: N>`` for bounded ones); ``no_str`` replaces every
    string by ``<string length: <N>>``. The defaults keep everything.
    """
    return _to_data(msg, _shortening(truncate_length, no_arr, no_str))


def _shortening(truncate_length: int | None, no_arr: bool, no_str: bool
                ) -> _Shortening | None:
    return (_Shortening(truncate_length, no_arr, no_str)
            if truncate_length is not None or no_arr or no_str else None)


def _to_data(msg: Any, shortening: _Shortening | None) -> OrderedDict:
    """Return ``msg`` as plain data, shortened as ``shortening`` says (None: not at all)."""
    return OrderedDict((name, _value_to_data(getattr(msg, name), kind, slot, shortening))
                       for name, kind, slot, _ in _fields(type(msg)))


def _value_to_data(value: Any, kind: str, slot: Any, shortening: _Shortening | None) -> Any:
    """Return one field's ``value`` (of ``kind`` and rosidl type ``slot``) as plain data."""
    if kind is _MESSAGE:
        return _to_data(value, shortening)
    if kind is _SCALAR or isinstance(value, bytes):   # (an octet sequence may be bytes)
        return value if shortening is None else shortening.value(value)
    if shortening is not None and shortening.no_arr:
        return _abbreviated(value, slot)
    # list, array.array (sequences of numbers) or a numpy array (fixed-size arrays of
    # numbers): tolist() makes Python numbers of the last two
    items = value.tolist() if hasattr(value, "tolist") else list(value)
    items, cut = (items, False) if shortening is None else shortening.cut(items)
    if kind is _MESSAGES:
        items = [_to_data(v, shortening) for v in items]
    elif shortening is not None:
        items = [shortening.value(v) for v in items]
    return items + ["..."] if cut else items


def _abbreviated(value: Any, slot: Any) -> str:
    """Describe an array or sequence field as ``--no-arr`` prints it (rosidl_runtime_py's text)."""
    item = slot.value_type
    if isinstance(item, BasicType):
        name = item.typename
    elif isinstance(item, AbstractGenericString):
        name = "wstring" if isinstance(item, AbstractWString) else "string"
    elif isinstance(item, NamespacedType):
        name = "/".join(item.namespaced_name())
    else:
        name = getattr(item, "name", "unknown")
    if isinstance(slot, Array):
        return f"<array type: {name}[{slot.size}]>"
    if isinstance(slot, BoundedSequence):
        return f"<sequence type: {name}[{slot.maximum_size}], length: {len(value)}>"
    return f"<sequence type: {name}, length: {len(value)}>"


class _EchoDumper(yaml.SafeDumper):
    """YAML dumper that writes OrderedDicts as plain mappings, keys in field order."""


_EchoDumper.add_representer(
    OrderedDict, lambda dumper, data: dumper.represent_mapping(
        "tag:yaml.org,2002:map", data.items()))
# Bytes (a ``byte`` field, a byte[] item) as rosidl_runtime_py's message_to_yaml prints
# them: each byte as the character of its code, so DiagnosticStatus.level 2 is
# ``level: "\x02"``, not PyYAML's ``!!binary`` base64.
_EchoDumper.add_representer(
    bytes, lambda dumper, data: dumper.represent_str("".join(map(chr, data))))


def message_to_yaml(msg: Any, flow_style: bool = False, *, truncate_length: int | None = None,
                    no_arr: bool = False, no_str: bool = False) -> str:
    """
    Return the message as block YAML, as ``ros2 topic echo`` prints it (without ``---``).

    ``truncate_length``, ``no_arr`` and ``no_str`` as in :func:`message_to_ordereddict`.
    """
    data = message_to_ordereddict(msg, truncate_length=truncate_length, no_arr=no_arr,
                                  no_str=no_str)
    return _dump(data, flow_style)


def field_to_yaml(value: Any, slot: Any = None, flow_style: bool = False, *,
                  truncate_length: int | None = None, no_arr: bool = False,
                  no_str: bool = False) -> str:
    """
    Return one field's value as YAML, as ``ros2 topic echo --field`` prints it.

    A message as :func:`message_to_yaml`; a plain value (``slot`` its rosidl type) as its
    YAML scalar or list, without YAML's document end marker.
    """
    shortening = _shortening(truncate_length, no_arr, no_str)
    kind = _MESSAGE if is_message(value) else _kind(slot)
    text = _dump(_value_to_data(value, kind, slot, shortening), flow_style)
    return text[:-len("...\n")] if text.endswith("\n...\n") else text


def _dump(data: Any, flow_style: bool) -> str:
    return yaml.dump(data, Dumper=_EchoDumper, allow_unicode=True, width=sys.maxsize,
                     default_flow_style=flow_style, sort_keys=False)


# -- plain data -> message ------------------------------------------------------------------

def set_message_fields(msg: Any, values: Mapping[str, Any], *, strict: bool = True) -> Any:
    """
    Set the fields of ``msg`` from plain data (a mapping, nested for nested messages).

    Top-level fields not named keep their values; a nested mapping builds a fresh nested
    message (its unnamed fields at their defaults), as rosidl_runtime_py does. All or
    nothing: the values are set on a fresh message first, so an error changes nothing.
    ``strict`` False passes over the keys that name no field (see the module). Returns
    ``msg``.

    Every value is checked here: the generated setters check nothing unless
    ``ROS_PYTHON_CHECK_FIELDS=1`` (Jazzy), and a value of the wrong kind would fail only
    when the message is published.
    """
    try:
        trial = _build(type(msg), values, strict)
    except _Misfit as err:
        raise MessageDataError(f"{err.where or 'message'}: {err.reason}") from None
    fields = _fitters(type(msg), strict)
    for name in values:  # every value already fitted once: this cannot fail
        if name in fields:
            setattr(msg, name, getattr(trial, name))
    return msg


def message_from_data(cls: type, values: Mapping[str, Any], *, strict: bool = True) -> Any:
    """
    Return a new ``cls`` message with the fields ``values`` (:func:`set_message_fields`).

    A fresh message needs no trial copy, so this is the faster form (a scene from a
    state file, on every answer of the world).
    """
    try:
        return _build(cls, values, strict)
    except _Misfit as err:
        raise MessageDataError(f"{err.where or 'message'}: {err.reason}") from None


@functools.lru_cache(maxsize=None)
def _fitters(cls: type, strict: bool) -> dict[str, tuple[type | None, Callable[[Any], Any]]]:
    """
    Return, by field name, how a value is fitted to each field of ``cls``: (exact, fit).

    ``fit(value)`` returns the value to set, checked and converted (or raises _Misfit); a
    value of type ``exact`` is set as it is (most values are: a string, a float64, a
    bool), which spares the call. Made once a class.
    """
    fitters = {}
    for name, kind, slot, nested in _fields(cls):
        if kind is _SCALAR:
            check = _scalar_check(slot)
            fitters[name] = (_UNCHECKED.get(check), check)
        elif kind is _MESSAGE:
            fitters[name] = (None, functools.partial(_message, nested, strict))
        else:
            item = (functools.partial(_message, nested, strict) if kind is _MESSAGES
                    else _scalar_check(slot.value_type))
            fitters[name] = (None, functools.partial(_items, slot, item,
                                                     _UNCHECKED.get(item)))
    return fitters


def _build(cls: type, values: Any, strict: bool) -> Any:
    """Return a new ``cls`` message with the fields ``values``, each checked (or _Misfit)."""
    if type(values) is not dict and not isinstance(values, Mapping):
        raise _Misfit(f"expected a mapping of field values for {cls.__name__}, got "
                      f"{type(values).__name__}")
    msg = cls()
    fitters = _fitters(cls, strict)
    for name, value in values.items():
        fitter = fitters.get(name)
        if fitter is None:
            if not strict:
                continue
            raise _Misfit(f"{cls.__name__} has no field {_shown(name)} "
                          f"(fields: {', '.join(fitters)})", str(name)[:_SHOWN])
        exact, fit = fitter
        if type(value) is not exact:
            try:
                value = fit(value)
            except _Misfit as err:
                raise err.at(name) from None
        setattr(msg, name, value)
    return msg


def _message(cls: type, strict: bool, value: Any) -> Any:
    """Return ``value`` as a ``cls`` message: a mapping as a new one, a message as it is."""
    if type(value) is dict or not is_message(value):
        return _build(cls, value, strict)
    if not isinstance(value, cls):
        raise _Misfit(f"expected a {cls.__name__}, got a {type(value).__name__}")
    return value


def _items(slot: Any, fit: Callable[[Any], Any], exact: type | None, value: Any) -> list:
    """Return the items of an array or sequence field (of type ``slot``), each fitted."""
    if type(value) is not list:
        # bytes is accepted for byte/uint8 arrays; other text and mappings are not lists.
        if isinstance(value, (str, Mapping)) or not hasattr(value, "__iter__"):
            raise _Misfit(f"expected a list, got {_shown(value)}")
        value = list(value)
    if isinstance(slot, Array) and len(value) != slot.size:
        raise _Misfit(f"expected {slot.size} items, got {len(value)}")
    if isinstance(slot, BoundedSequence) and len(value) > slot.maximum_size:
        raise _Misfit(f"at most {slot.maximum_size} items, got {len(value)}")
    try:
        return [item if type(item) is exact else fit(item) for item in value]
    except _Misfit:
        pass
    for k, item in enumerate(value):   # which item it was (fitting has no side effect)
        try:
            fit(item)
        except _Misfit as err:
            raise err.at(f"[{k}]") from None
    raise AssertionError("an item did not fit, then did")   # pragma: no cover


_INT_RANGES = {
    "int8": (-2**7, 2**7 - 1), "uint8": (0, 2**8 - 1),
    "int16": (-2**15, 2**15 - 1), "uint16": (0, 2**16 - 1),
    "int32": (-2**31, 2**31 - 1), "uint32": (0, 2**32 - 1),
    "int64": (-2**63, 2**63 - 1), "uint64": (0, 2**64 - 1),
    "char": (0, 2**8 - 1),
    "short": (-2**15, 2**15 - 1), "unsigned short": (0, 2**16 - 1),
    "long": (-2**31, 2**31 - 1), "unsigned long": (0, 2**32 - 1),
    "long long": (-2**63, 2**63 - 1), "unsigned long long": (0, 2**64 - 1),
}


def _scalar_check(slot: Any) -> Callable[[Any], Any]:
    """Return the check of a primitive value of type ``slot``: value -> value, or _Misfit."""
    if isinstance(slot, AbstractGenericString):
        bound = getattr(slot, "maximum_size", None)   # a bounded string's
        return _text if bound is None else functools.partial(_bounded_text, bound)
    kind = slot.typename if isinstance(slot, BasicType) else None
    if kind == "boolean":
        return _boolean
    if kind in ("byte", "octet"):
        return _byte
    if kind in _INT_RANGES:
        return functools.partial(_integer, kind, *_INT_RANGES[kind])
    if kind == "float":
        return _float32
    if kind in ("double", "long double"):
        return _number
    return functools.partial(_unsupported, kind or repr(slot))


def _text(value: Any) -> str:
    if not isinstance(value, str):
        raise _Misfit(f"expected a string, got {_shown(value)}")
    return value


def _bounded_text(bound: int, value: Any) -> str:
    if len(_text(value)) > bound:
        raise _Misfit(f"at most {bound} characters, got {len(value)}")
    return value


def _boolean(value: Any) -> bool:
    if not isinstance(value, bool):
        raise _Misfit(f"expected true or false, got {_shown(value)}")
    return value


def _byte(value: Any) -> bytes:
    if isinstance(value, int) and not isinstance(value, bool) and 0 <= value < 256:
        return bytes([value])
    if isinstance(value, bytes) and len(value) == 1:
        return value
    raise _Misfit(f"expected one byte (0..255), got {_shown(value)}")


def _integer(kind: str, lo: int, hi: int, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _Misfit(f"expected an integer, got {_shown(value)}")
    if not lo <= value <= hi:
        raise _Misfit(f"{_shown(value)} is outside {kind}'s range {lo}..{hi}")
    return value


def _number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _Misfit(f"expected a number, got {_shown(value)}")
    return float(value)


_FLOAT32_MAX = 3.4028234663852886e38


def _float32(value: Any) -> float:
    value = _number(value)
    if abs(value) > _FLOAT32_MAX and not math.isinf(value):
        raise _Misfit(f"{_shown(value)} is outside float32's range")
    return value


def _unsupported(kind: str, value: Any) -> Any:
    raise _Misfit(f"unsupported field type {kind}")


# the checks that return a value of this type as it is, and pass nothing else of it
_UNCHECKED = {_text: str, _boolean: bool, _number: float}


__all__ = [
    "MessageDataError", "is_message", "field_slots", "message_from_data",
    "message_to_ordereddict", "message_to_yaml", "field_to_yaml", "set_message_fields",
]
