"""Drive the firmware process over the socketpair bus, frame by frame, with the project's DBC."""

import subprocess
from functools import cache

import can

from conftest import ROOT
from snakeneat import bus

FIRMWARE = ROOT / "firmware"


@cache
def build(target: str = "host") -> str:
    """make -C firmware TARGET; the path of the binary it builds."""
    r = subprocess.run(["make", "-C", str(FIRMWARE), target], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    return str(FIRMWARE / "build" / target / "snake_ctrl")


def frame(name: str, strict: bool = True, **signals) -> can.Message:
    m = bus.database().get_message_by_name(name)
    return can.Message(arbitration_id=m.frame_id, is_extended_id=False, data=m.encode(signals, scaling=False, strict=strict))


GOAL = (1500, 4000, -800)  # a GOAL_VECTOR (bearing, distance mm, head yaw): read by nav controllers, ignored by paper ones


def scan_frames(seq: int, ranges, heading: int = 0, skip=(), duplicate=(), goal=GOAL):
    frames = []
    for k in range(bus.SEGMENTS):
        if k in skip:
            continue
        f = frame("LIDAR_SEG", seg_idx=k, range0=ranges[3 * k], range1=ranges[3 * k + 1], range2=ranges[3 * k + 2], scan_seq=seq)
        frames.append(f)
        if k in duplicate:
            frames.append(f)
    frames.append(frame("BODY_HEADING", heading=heading, scan_seq=seq))
    frames.append(frame("GOAL_VECTOR", bearing=goal[0], distance=goal[1], head_yaw=goal[2], scan_seq=seq))
    return frames


def tick(seq: int, first: bool = False, t_us: int = 0) -> can.Message:
    return frame("SIM_TICK", sim_time_us=t_us, scan_seq=seq, flags=bus.TICK_FLAG_EPISODE_START if first else 0)


def replies(b, count: int = 3, timeout: float = 5.0):
    """The controller's answer to a tick: servo counts of A and B, and the decoded status."""
    db = bus.database()
    got = [b.recv(timeout) for _ in range(count)]
    assert all(m is not None for m in got), "the firmware did not answer"
    ids = [m.arbitration_id for m in got]
    assert ids == [bus.SERVO_CMD_A, bus.SERVO_CMD_B, bus.CTRL_STATUS], [hex(i) for i in ids]
    a = db.decode_message(bus.SERVO_CMD_A, got[0].data, scaling=False, decode_choices=False)
    bb = db.decode_message(bus.SERVO_CMD_B, got[1].data, scaling=False, decode_choices=False)
    status = db.decode_message(bus.CTRL_STATUS, got[2].data, scaling=False, decode_choices=False)
    return [a[f"joint{i}"] for i in range(4)] + [bb[f"joint{i}"] for i in range(4, 8)], status
