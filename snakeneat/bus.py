"""The CAN message set: one DBC (``snake_bus.dbc`` beside this file), read by cantools.

The Python side encodes and decodes with this database; the firmware's codec is generated
from the same file (``export/bus_codec.py``). Every number below is read from the DBC, none
is typed here: identifiers from its messages, the segment count from ``seg_idx``'s range,
the state and flag values from its VAL_ tables.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import cantools

DBC_PATH = Path(__file__).with_name("snake_bus.dbc")


@cache
def database() -> cantools.database.can.Database:
    return cantools.database.load_file(str(DBC_PATH))


def _id(name: str) -> int:
    return database().get_message_by_name(name).frame_id


def _choice(message: str, signal: str, label: str) -> int:
    choices = database().get_message_by_name(message).get_signal_by_name(signal).choices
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
SEGMENTS = int(_seg.get_signal_by_name("seg_idx").maximum) + 1  # LIDAR_SEG frames a scan
RANGES_PER_SEGMENT = sum(1 for s in _seg.signals if s.name.startswith("range"))

TICK_FLAG_EPISODE_START = _choice("SIM_TICK", "flags", "episode_start")
STATE_RUNNING = _choice("CTRL_STATUS", "state", "running")
STATE_HOLDING = _choice("CTRL_STATUS", "state", "holding")
STATE_SAFE_STOP = _choice("CTRL_STATUS", "state", "safe_stop")
STATE_ESTOP = _choice("CTRL_STATUS", "state", "estop")
