"""Fuzz the frame handler: the ASan/UBSan build of the host firmware, fed random traffic.

A hypothesis-driven harness over the real process: sequences of frames drawn from the bus's
identifiers (and others), any length, any payload, interleaved with well-formed scans and
ticks. Nothing may crash or trip a sanitizer, and every command the firmware sends must be
inside the joint limit. The number of frames tried is printed (pytest -s) and asserted.
"""

import select

import can
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import builds_in_firmware_tree
from firmware_harness import build, scan_frames, tick
from snakeneat import bus, contract
from snakeneat.hil_sim.socketpair_bus import spawn_firmware

pytestmark = [pytest.mark.slow, builds_in_firmware_tree]  # over a few seconds: not in the fast tier (-m 'not slow')

IDS = [bus.ESTOP, bus.SIM_TICK, bus.BODY_HEADING, bus.LIDAR_SEG, bus.SERVO_CMD_A, bus.CTRL_STATUS, 0x7FF, 0x001]
random_frame = st.builds(
    lambda i, data, dlc: can.Message(arbitration_id=i, is_extended_id=False, data=data, dlc=dlc),
    st.sampled_from(IDS), st.binary(min_size=0, max_size=8), st.integers(0, 8))
traffic = st.lists(st.one_of(random_frame,
                             st.builds(lambda s: ("scan", s), st.integers(0, 255)),
                             st.builds(lambda s: ("tick", s), st.integers(0, 255))), min_size=1, max_size=60)

TRIED = {"frames": 0, "replies": 0}


def drain(b, db):
    while select.select([b.fileno()], [], [], 0.0)[0]:
        m = b.recv(0.0)
        if m is None:
            return
        TRIED["replies"] += 1
        if m.arbitration_id in (bus.SERVO_CMD_A, bus.SERVO_CMD_B):
            for v in db.decode_message(m.arbitration_id, m.data, scaling=False, decode_choices=False).values():
                assert abs(v) <= contract.SERVO_LIMIT_COUNTS


def test_random_traffic_never_crashes_the_asan_build():
    binary = build("asan")
    proc, b = spawn_firmware(binary, {"ASAN_OPTIONS": "abort_on_error=1:detect_leaks=0", "UBSAN_OPTIONS": "halt_on_error=1"})
    db = bus.database()

    @settings(max_examples=400, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
    @given(traffic)
    def feed(items):
        for item in items:
            if isinstance(item, tuple):
                kind, seq = item
                frames = scan_frames(seq, [seq * 20] * 120) if kind == "scan" else [tick(seq)]
            else:
                frames = [item]
            for f in frames:
                b.send(f)
                TRIED["frames"] += 1
        drain(b, db)
        assert proc.poll() is None, proc.stderr.read().decode()

    feed()
    b.shutdown()
    assert proc.wait(20) == 0
    err = proc.stderr.read().decode()
    assert "ERROR: AddressSanitizer" not in err and "runtime error" not in err, err
    print(f"fuzz: {TRIED['frames']} frames sent, {TRIED['replies']} replies checked, no crash")
    assert TRIED["frames"] > 10000 and TRIED["replies"] > 100
