"""
ROS 2 messages <-> plain Python data, and the YAML that ``ros2 topic echo`` prints.

Generic over every generated message class: a message's fields are listed by
``get_fields_and_field_types()`` (name -> IDL type text, in declaration order) and
described by ``SLOT_TYPES`` (rosidl_parser.definition types, in the same order).

Plain data is built from ``dict``/``list``/``bool``/``int``/``float``/``str``/``bytes``:
a message becomes an ``OrderedDict`` of its fields, a sequence or array a ``list``.
``set_message_fields`` is the inverse, and checks what it is given: an unknown field, a
value of the wrong kind or out of range is a ``MessageDataError`` naming the field path,
and the message is left as it was.
"""
from __future__ import annotations

from collections import OrderedDict
import copy
import importlib
import sys
from typing import Any, Mapping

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


class MessageDataError(ValueError):
    """Plain data that does not fit a message's fields."""


def is_message(value: object) -> bool:
    """Tell whether ``value`` is an instance of a generated ROS message class."""
    return hasattr(type(value), "get_fields_and_field_types") and hasattr(value, "SLOT_TYPES")


def field_slots(msg_or_cls: Any) -> list[tuple[str, Any]]:
    """``(field name, rosidl type)`` pairs of a message, in declaration order."""
    names = list(msg_or_cls.get_fields_and_field_types())
    return list(zip(names, msg_or_cls.SLOT_TYPES))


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
    options = {"truncate_length": truncate_length, "no_arr": no_arr, "no_str": no_str}
    return OrderedDict((name, _to_plain(getattr(msg, name), slot, **options))
                       for name, slot in field_slots(msg))


def _to_plain(value: Any, slot: Any = None, *, truncate_length: int | None = None,
              no_arr: bool = False, no_str: bool = False) -> Any:
    """
    ``value`` as plain data, shortened as :func:`message_to_ordereddict` says.

    ``slot`` is its field's rosidl type (None for an item of a sequence, which
    ``no_arr`` leaves alone, as rosidl_runtime_py does).
    """
    options = {"truncate_length": truncate_length, "no_arr": no_arr, "no_str": no_str}
    if is_message(value):
        return message_to_ordereddict(value, **options)
    if isinstance(value, str):
        if no_str:
            return f"<string length: <{len(value)}>>"
        if truncate_length is not None and len(value) > truncate_length:
            return value[:truncate_length] + "..."
        return value
    if isinstance(value, bytes):
        if truncate_length is not None and len(value) > truncate_length:
            return value[:truncate_length] + b"..."
        return value
    if isinstance(value, (bool, int, float)):
        return value
    # Sequences and arrays: list, array.array (sequences of numbers), numpy arrays
    # (fixed-size arrays of numbers); numpy scalars become Python numbers via tolist().
    if hasattr(value, "tolist") and not hasattr(value, "__len__"):
        return value.tolist()   # a numpy scalar
    if hasattr(value, "__len__"):
        if no_arr and isinstance(slot, AbstractNestedType):
            return _abbreviated(value, slot)
        items = value.tolist() if hasattr(value, "tolist") else list(value)
        cut = truncate_length is not None and len(items) > truncate_length
        if cut:
            items = items[:truncate_length]
        items = [_to_plain(v, **options) for v in items]
        return items + ["..."] if cut else items
    return value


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
    data = _to_plain(value, slot, truncate_length=truncate_length, no_arr=no_arr,
                     no_str=no_str)
    text = _dump(data, flow_style)
    return text[:-len("...\n")] if text.endswith("\n...\n") else text


def _dump(data: Any, flow_style: bool) -> str:
    return yaml.dump(data, Dumper=_EchoDumper, allow_unicode=True, width=sys.maxsize,
                     default_flow_style=flow_style, sort_keys=False)


def set_message_fields(msg: Any, values: Mapping[str, Any]) -> Any:
    """
    Set the fields of ``msg`` from plain data (a mapping, nested for nested messages).

    Top-level fields not named keep their values; a nested mapping builds a fresh nested
    message (its unnamed fields at their defaults), as rosidl_runtime_py does. All or
    nothing: the values are applied to a copy first, so an error changes nothing.
    Returns ``msg``.
    """
    trial = copy.deepcopy(msg)
    _set_fields(trial, values, path="")
    for name in values:  # every value already fitted once: this cannot fail
        setattr(msg, name, getattr(trial, name))
    return msg


def _set_fields(msg: Any, values: Mapping[str, Any], path: str) -> None:
    if not isinstance(values, Mapping):
        raise MessageDataError(
            f"{path or 'message'}: expected a mapping of field values for "
            f"{type(msg).__name__}, got {type(values).__name__}")
    slots = dict(field_slots(msg))
    for name, value in values.items():
        where = f"{path}.{name}" if path else str(name)
        if name not in slots:
            raise MessageDataError(
                f"{where}: {type(msg).__name__} has no field {name!r} "
                f"(fields: {', '.join(slots)})")
        converted = _from_plain(slots[name], value, getattr(msg, name), where)
        try:
            setattr(msg, name, converted)
        except (AssertionError, TypeError, ValueError) as err:
            raise MessageDataError(f"{where}: {value!r} does not fit: {err}") from None


def _from_plain(slot: Any, value: Any, current: Any, where: str) -> Any:
    if isinstance(slot, NamespacedType):
        if is_message(value):
            return value
        nested = type(current)()
        _set_fields(nested, value, where)
        return nested
    if isinstance(slot, AbstractNestedType):
        # bytes is accepted for byte/uint8 arrays; other text and mappings are not lists.
        if isinstance(value, (str, Mapping)) or not hasattr(value, "__iter__"):
            raise MessageDataError(f"{where}: expected a list, got {value!r}")
        items = list(value)
        if isinstance(slot, Array) and len(items) != slot.size:
            raise MessageDataError(f"{where}: expected {slot.size} items, got {len(items)}")
        if isinstance(slot, BoundedSequence) and len(items) > slot.maximum_size:
            raise MessageDataError(
                f"{where}: at most {slot.maximum_size} items, got {len(items)}")
        element_cls = _element_class(slot)
        out = []
        for k, item in enumerate(items):
            item_where = f"{where}[{k}]"
            if isinstance(slot.value_type, NamespacedType):
                if is_message(item):
                    out.append(item)
                else:
                    element = element_cls()
                    _set_fields(element, item, item_where)
                    out.append(element)
            else:
                out.append(_scalar(slot.value_type, item, item_where))
        return out
    return _scalar(slot, value, where)


def _element_class(slot: Any) -> type | None:
    """Return the message class of a sequence's elements, imported from its namespaced name."""
    if not isinstance(slot.value_type, NamespacedType):
        return None
    module = importlib.import_module(".".join(slot.value_type.namespaces))
    return getattr(module, slot.value_type.name)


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


def _scalar(slot: Any, value: Any, where: str) -> Any:
    if isinstance(slot, AbstractGenericString):
        if not isinstance(value, str):
            raise MessageDataError(f"{where}: expected a string, got {value!r}")
        return value
    if not isinstance(slot, BasicType):
        raise MessageDataError(f"{where}: unsupported field type {slot!r}")
    kind = slot.typename
    if kind == "boolean":
        if not isinstance(value, bool):
            raise MessageDataError(f"{where}: expected true or false, got {value!r}")
        return value
    if kind in ("byte", "octet"):
        if isinstance(value, int) and not isinstance(value, bool) and 0 <= value < 256:
            return bytes([value])
        if isinstance(value, bytes) and len(value) == 1:
            return value
        raise MessageDataError(f"{where}: expected one byte (0..255), got {value!r}")
    if kind in _INT_RANGES:
        if isinstance(value, bool) or not isinstance(value, int):
            raise MessageDataError(f"{where}: expected an integer, got {value!r}")
        lo, hi = _INT_RANGES[kind]
        if not lo <= value <= hi:
            raise MessageDataError(f"{where}: {value} is outside {kind}'s range {lo}..{hi}")
        return value
    if kind in ("float", "double", "long double"):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise MessageDataError(f"{where}: expected a number, got {value!r}")
        return float(value)
    raise MessageDataError(f"{where}: unsupported basic type {kind!r}")


__all__ = [
    "MessageDataError", "is_message", "field_slots", "message_to_ordereddict",
    "message_to_yaml", "field_to_yaml", "set_message_fields",
]
