"""
Messages with a non-default value in every field, built generically for any type.

Test helper shared by the test process and the child processes it starts, so both
build the very same message from the same (type, seed) without exchanging it.

Every field gets a value that differs from its default and from the other fields:
numbers from a counter (large magnitudes for 64-bit integers, negative for signed
ones, a non-terminating binary fraction for float64), strings with non-ASCII text,
sequences of two elements, fixed arrays filled to their size, nested messages filled
recursively.
"""
from __future__ import annotations

import importlib

from rosidl_parser.definition import (
    AbstractGenericString, AbstractNestedType, Array, BasicType, BoundedSequence,
    BoundedString, BoundedWString, NamespacedType)

_BITS = {"int8": 8, "uint8": 8, "int16": 16, "uint16": 16, "int32": 32, "uint32": 32,
         "int64": 64, "uint64": 64, "char": 8, "byte": 8, "octet": 8}


class _Counter:
    def __init__(self, seed: int):
        self.value = seed

    def step(self) -> int:
        self.value += 1
        return self.value


def _basic(typename: str, k: int):
    if typename == "boolean":
        return True
    if typename in ("byte", "octet"):
        return bytes([k % 255 + 1])
    if typename == "char":
        return chr(ord("A") + k % 26)
    if typename == "float":
        return k + 0.25           # exact in float32
    if typename == "double":
        return k + 1.0 / 3.0      # needs every bit of a float64
    bits = _BITS[typename]
    if typename.startswith("uint"):
        return ((k * 2654435761 + 1) % (2 ** bits - 1) + 1 if bits == 64
                else k % (2 ** bits - 1) + 1)
    if bits == 64:
        return -(2 ** 40 + k)
    return -(k % (2 ** (bits - 1) - 1) + 1)


def _element(slot, counter: _Counter):
    if isinstance(slot, NamespacedType):
        module = importlib.import_module(".".join(slot.namespaces))
        return _fill(getattr(module, slot.name)(), counter)
    k = counter.step()
    if isinstance(slot, AbstractGenericString):
        text = f"s{k}-äß✓"
        if isinstance(slot, (BoundedString, BoundedWString)):
            text = text[:slot.maximum_size]
        return text
    assert isinstance(slot, BasicType), slot
    return _basic(slot.typename, k)


def _fill(msg, counter: _Counter):
    for name, slot in zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES):
        if isinstance(slot, AbstractNestedType):
            size = slot.size if isinstance(slot, Array) else 2
            if isinstance(slot, BoundedSequence):
                size = min(size, slot.maximum_size)
            value = [_element(slot.value_type, counter) for _ in range(size)]
        elif isinstance(slot, BasicType) and slot.typename == "boolean":
            counter.step()
            value = not getattr(type(msg)(), name)   # a field that defaults to true: false
        else:
            value = _element(slot, counter)
        setattr(msg, name, value)
    return msg


def sample_message(cls, seed: int = 0):
    """Make an instance of ``cls`` with every field set (see the module docstring)."""
    return _fill(cls(), _Counter(seed))
