"""The deployment contract: the one definition of what the controller sees and commands.

The simulator, the exported C, the Python twin and the CAN harness all import these
numbers from here, so training, evaluation and the target quantise identically.

Sensor: a planar LiDAR of ``LIDAR_RAYS`` rays, one degree apart, ray 0 along the head's
forward axis, counter-clockwise, each an unsigned 16-bit range in millimetres with
``LIDAR_NO_RETURN`` for "nothing within max range". The network sees every
``LIDAR_USED_STRIDE``-th ray.

Heading: the body's heading about the goal axis, int16 counts of ``HEADING_LSB_RAD``.

Goal vector (the ``nav`` input set, GOAL_VECTOR on the bus): the goal's bearing relative to
the body heading and the head's yaw relative to the body heading, int16 counts of
``HEADING_LSB_RAD``, anticlockwise positive; the goal's distance in uint16 millimetres,
``GOAL_BEYOND`` past the largest.

Actuators: ``NUM_JOINTS`` yaw servos, int16 counts of ``SERVO_LSB_RAD``, clipped to
``JOINT_LIMIT_RAD``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

LIDAR_RAYS = 360
LIDAR_STEP_RAD = 2.0 * math.pi / LIDAR_RAYS
LIDAR_USED_STRIDE = 3
LIDAR_USED_RAYS = LIDAR_RAYS // LIDAR_USED_STRIDE  # 120 network inputs
LIDAR_NO_RETURN = 0xFFFF
LIDAR_MAX_VALID_MM = 0xFFFE

NUM_JOINTS = 8
JOINT_LIMIT_RAD = math.radians(45.0)
SERVO_LSB_RAD = 1e-4
SERVO_LIMIT_COUNTS = int(JOINT_LIMIT_RAD / SERVO_LSB_RAD)  # 7853: floor keeps it inside the limit

HEADING_LSB_RAD = 1e-4
HEADING_LIMIT_COUNTS = 32767

MM_PER_M = 1000.0  # every range and distance on the bus is in millimetres

GOAL_BEYOND = 0xFFFF  # goal distance past 65.534 m


def ranges_to_mm(ranges_m: np.ndarray, max_range_m: float) -> np.ndarray:
    """Quantise ranges in metres to the sensor's uint16 millimetres.

    Rays with no hit (``inf``) or beyond ``max_range_m`` report ``LIDAR_NO_RETURN``.
    Rounding is to nearest, as a real scanner's firmware reports. A range that the
    simulator's range noise pushes below zero reads 0 mm, an obstacle at the sensor
    (SnakeNeat-v0 let numpy's cast wrap it to 65,529 mm, "nothing there").
    """
    r = np.asarray(ranges_m, dtype=np.float64)
    mm = np.maximum(np.rint(r * MM_PER_M), 0.0)
    out = np.full(r.shape, LIDAR_NO_RETURN, dtype=np.uint16)
    valid = np.isfinite(r) & (r <= max_range_m) & (mm <= LIDAR_MAX_VALID_MM)
    out[valid] = mm[valid].astype(np.uint16)
    return out


def used_rays(scan_mm: np.ndarray) -> np.ndarray:
    """The rays the network sees: every third of the 360, starting with ray 0."""
    return np.asarray(scan_mm)[..., ::LIDAR_USED_STRIDE]


def angle_to_counts(angle_rad: float, lsb_rad: float, limit_counts: int) -> int:
    """Round an angle to int16 counts of ``lsb_rad``, saturating at +-``limit_counts``."""
    counts = int(round(angle_rad / lsb_rad))
    return max(-limit_counts, min(limit_counts, counts))


def servo_counts(angles_rad: Iterable[float]) -> list[int]:
    """Joint targets in radians to int16 servo counts, clipped to the joint limit."""
    return [angle_to_counts(a, SERVO_LSB_RAD, SERVO_LIMIT_COUNTS) for a in angles_rad]


def heading_counts(heading_rad: float) -> int:
    """Body heading in radians to the int16 BODY_HEADING value."""
    return angle_to_counts(heading_rad, HEADING_LSB_RAD, HEADING_LIMIT_COUNTS)


def wrap_angle(a: float) -> float:
    """An angle in radians to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def goal_vector_counts(bearing_rad: float, distance_m: float, head_yaw_rad: float) -> tuple[int, int, int]:
    """GOAL_VECTOR's three values: bearing and head yaw (both relative to the body heading,
    wrapped, int16 counts) and distance (uint16 mm, rounded, ``GOAL_BEYOND`` past 65.534 m)."""
    mm = round(distance_m * MM_PER_M)
    return (heading_counts(wrap_angle(bearing_rad)), mm if mm <= LIDAR_MAX_VALID_MM else GOAL_BEYOND,
            heading_counts(wrap_angle(head_yaw_rad)))


def input_scale(max_range_mm: int) -> np.float32:
    """The float32 factor that maps millimetres to [0, 1]: the one constant the C bakes in."""
    return np.float32(1.0 / max_range_mm)


def scan_to_inputs(scan_mm: np.ndarray, max_range_mm: int) -> np.ndarray:
    """Network inputs from used rays: proximity ``1 - min(mm, max) * scale`` in float32.

    0 means nothing within range (or no return), 1 an obstacle at the sensor. Two float32
    operations per ray, in this order, in the simulator, the C and the twin alike.
    """
    clamped = np.minimum(np.asarray(scan_mm, dtype=np.uint32), max_range_mm).astype(np.float32)
    return np.float32(1.0) - clamped * input_scale(max_range_mm)
