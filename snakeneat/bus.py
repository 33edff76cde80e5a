"""The CAN message set: one DBC (``snake_bus.dbc`` beside this file), read by cantools.

The Python side encodes and decodes with this database; the firmware's codec is generated
from the same file (``export/bus_codec.py``).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import cantools

DBC_PATH = Path(__file__).with_name("snake_bus.dbc")

ESTOP = 0x010
SIM_TICK = 0x080
BODY_HEADING = 0x090
SERVO_CMD_A = 0x100
SERVO_CMD_B = 0x101
CTRL_STATUS = 0x180
LIDAR_SEG = 0x200

SEGMENTS = 40  # LIDAR_SEG frames a scan, three used rays each
TICK_FLAG_EPISODE_START = 0x01

STATE_RUNNING, STATE_HOLDING, STATE_SAFE_STOP, STATE_ESTOP = 0, 1, 2, 3


@cache
def database() -> cantools.database.can.Database:
    return cantools.database.load_file(str(DBC_PATH))
