"""The CAN message set: one DBC (``snake_bus.dbc`` beside this file), read by cantools.

The Python side encodes and decodes with this database; the firmware's codec is generated
from the same file (``export/bus_codec.py``). Every number below is read from the DBC, none
is typed here: identifiers from its messages, the segment count from ``seg_idx``'s range,
the state and flag values from its VAL_ tables.
"""

from __future__ import annotations

import dataclasses
import struct
from functools import cache
from pathlib import Path
from typing import Any

import cantools
import numpy as np

DBC_PATH = Path(__file__).with_name("snake_bus.dbc")


@cache
def database() -> cantools.database.can.Database:
    db = cantools.database.load_file(str(DBC_PATH))
    assert isinstance(db, cantools.database.can.Database)  # a DBC file is a CAN database
    return db


@dataclasses.dataclass(frozen=True)
class Layout:
    """A message whose signals all fill whole little-endian bytes (8, 16 or 32 bits), packed
    and unpacked by one precompiled struct: the same bytes as cantools' codec, raw values
    (tests/test_bus_contract.py), at a tenth of its cost. ``signals``: the signal names in
    the order of their bytes, the order ``pack`` takes them."""

    name: str
    frame_id: int
    length: int
    signals: tuple[str, ...]
    struct: struct.Struct

    def pack(self, **raw: int) -> bytes:
        return self.struct.pack(*(raw[n] for n in self.signals))

    def unpack(self, data: bytes) -> dict[str, int]:
        """Raw signal values; ValueError when ``data`` is not the message's length."""
        if len(data) != self.length:
            raise ValueError(f"{self.name} has {self.length} bytes, not {len(data)}")
        return dict(zip(self.signals, self.struct.unpack(data)))

    def dtype(self) -> np.dtype:
        """The numpy record of one payload (the same bytes): a scan's 40 LIDAR_SEG payloads are
        one array of it, filled column by column."""
        codes = [c for c in self.struct.format[1:] if c != "x"]
        offsets, at = [], 0
        for c in self.struct.format[1:]:
            if c != "x":
                offsets.append(at)
            at += struct.calcsize("<" + c)
        return np.dtype({"names": list(self.signals), "formats": ["<" + c for c in codes], "offsets": offsets,
                         "itemsize": self.length})


@cache
def layout(name: str) -> Layout:
    """The struct layout of message ``name``, read from the DBC; ValueError if a signal is not
    whole little-endian bytes."""
    m = database().get_message_by_name(name)
    fmt, at, names = "<", 0, []
    for sig in sorted(m.signals, key=lambda s: s.start):
        if sig.byte_order != "little_endian" or sig.start % 8 or sig.length not in (8, 16, 32) or sig.is_float:
            raise ValueError(f"{name}.{sig.name} is not whole little-endian bytes: no struct layout")
        code = {8: "b", 16: "h", 32: "i"}[sig.length]
        fmt += "x" * (sig.start // 8 - at) + (code if sig.is_signed else code.upper())
        at = sig.start // 8 + sig.length // 8
        names.append(sig.name)
    fmt += "x" * (m.length - at)
    return Layout(name, m.frame_id, m.length, tuple(names), struct.Struct(fmt))


def _id(name: str) -> int:
    return database().get_message_by_name(name).frame_id


def _choice(message: str, signal: str, label: str) -> int:
    choices: dict[int, Any] = database().get_message_by_name(message).get_signal_by_name(signal).choices or {}
    return next(int(v) for v, name in choices.items() if str(name) == label)


ESTOP = _id("ESTOP")
SIM_TICK = _id("SIM_TICK")
BODY_HEADING = _id("BODY_HEADING")
GOAL_VECTOR = _id("GOAL_VECTOR")
SERVO_CMD_A = _id("SERVO_CMD_A")
SERVO_CMD_B = _id("SERVO_CMD_B")
CTRL_STATUS = _id("CTRL_STATUS")
LIDAR_SEG = _id("LIDAR_SEG")

_seg = database().get_message_by_name("LIDAR_SEG")
SEGMENTS = int(_seg.get_signal_by_name("seg_idx").maximum or 0) + 1  # LIDAR_SEG frames a scan
RANGES_PER_SEGMENT = sum(1 for s in _seg.signals if s.name.startswith("range"))

TICK_FLAG_EPISODE_START = _choice("SIM_TICK", "flags", "episode_start")
STATE_RUNNING = _choice("CTRL_STATUS", "state", "running")
STATE_HOLDING = _choice("CTRL_STATUS", "state", "holding")
STATE_SAFE_STOP = _choice("CTRL_STATUS", "state", "safe_stop")
STATE_ESTOP = _choice("CTRL_STATUS", "state", "estop")
