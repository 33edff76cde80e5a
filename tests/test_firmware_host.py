"""The host firmware as a process on the socketpair bus: parity with the twin and every fault."""

import random

import can
import pytest

from conftest import builds_in_firmware_tree
from exporting import load_twin
from firmware_harness import FIRMWARE, GOAL, build, frame, replies, scan_frames, tick
from snakeneat import bus, contract
from snakeneat.hil_sim.socketpair_bus import spawn_firmware

pytestmark = builds_in_firmware_tree


@pytest.fixture()
def firmware():
    proc, b = spawn_firmware(build("host"))
    yield proc, b
    b.shutdown()
    assert proc.wait(10) == 0  # closing the bus ends the firmware cleanly


def send_all(b, frames):
    for f in frames:
        b.send(f)


def random_scan(rng):
    return [rng.choice([rng.randrange(0, 6000), contract.LIDAR_NO_RETURN]) for _ in range(120)]


def test_commands_equal_the_twin_over_an_episode(firmware):
    _proc, b = firmware
    twin = load_twin(FIRMWARE / "generated" / "controller_twin.py").Controller()
    rng = random.Random(1)
    for seq in range(300):
        ranges, heading = random_scan(rng), rng.randrange(-12000, 12000)
        send_all(b, scan_frames(seq % 256, ranges, heading))
        b.send(tick(seq % 256, first=seq == 0))
        counts, status = replies(b)
        assert counts == twin.step(ranges, heading, GOAL), seq
        assert status["scan_seq"] == seq % 256 and status["state"] == bus.STATE_RUNNING
    assert status["scan_faults"] == 0 and status["frame_faults"] == 0


def run_good(b, seq, ranges, first=False):
    send_all(b, scan_frames(seq, ranges))
    b.send(tick(seq, first=first))
    return replies(b)


def test_missing_segment_is_filled_from_the_last_scans(firmware):
    _p, b = firmware
    twin = load_twin(FIRMWARE / "generated" / "controller_twin.py").Controller()
    rng = random.Random(4)
    first = random_scan(rng)
    assert run_good(b, 0, first, first=True)[0] == twin.step(first, 0, GOAL)
    for seq in (1, 2):  # segment 7 lost twice in a row: its ranges of scan 0 are at most 2 scans old
        ranges = random_scan(rng)
        send_all(b, scan_frames(seq, ranges, skip={7}))
        b.send(tick(seq))
        counts, status = replies(b)
        seen = ranges[:21] + first[21:24] + ranges[24:]
        assert counts == twin.step(seen, 0, GOAL), seq
        assert status["state"] == bus.STATE_RUNNING and status["scan_faults"] == seq and status["holds"] == 0


def test_missing_segment_too_old_holds_then_stops_straight(firmware):
    _p, b = firmware
    ranges = [1500] * 120
    good, _ = run_good(b, 0, ranges, first=True)
    for seq in (1, 2):
        send_all(b, scan_frames(seq, ranges, skip={7}))
        b.send(tick(seq))
        last, status = replies(b)
    send_all(b, scan_frames(3, ranges, skip={7}))  # now 3 scans old
    b.send(tick(3))
    held, status = replies(b)
    assert held == last and status["state"] == bus.STATE_HOLDING and status["holds"] == 1
    send_all(b, scan_frames(4, ranges, skip={7, 39}))
    b.send(tick(4))
    stopped, status = replies(b)
    assert stopped == [0] * 8 and status["state"] == bus.STATE_SAFE_STOP and status["safe_stops"] == 1
    assert status["scan_faults"] == 4
    resumed, status = run_good(b, 5, ranges)
    assert status["state"] == bus.STATE_RUNNING and any(resumed)


def test_first_scan_of_an_episode_is_never_filled(firmware):
    _p, b = firmware
    ranges = [1500] * 120
    run_good(b, 0, ranges, first=True)
    send_all(b, scan_frames(1, ranges, skip={3}))  # a new episode: scan 0's ranges belong to the last one
    b.send(tick(1, first=True))
    held, status = replies(b)
    assert held == [0] * 8 and status["state"] == bus.STATE_HOLDING and status["holds"] == 1


def test_tick_for_a_stale_scan_and_a_skipped_seq(firmware):
    _p, b = firmware
    ranges = [2500] * 120
    first, _ = run_good(b, 10, ranges, first=True)
    b.send(tick(10))  # the same scan again: already computed
    held, status = replies(b)
    assert held == first and status["state"] == bus.STATE_HOLDING and status["scan_faults"] == 1
    _, status = run_good(b, 13, ranges)  # 11 and 12 never came
    assert status["state"] == bus.STATE_RUNNING and status["scan_faults"] == 2


def test_duplicates_unknown_ids_bad_lengths_and_indices_are_counted(firmware):
    _p, b = firmware
    ranges = [3000] * 120
    send_all(b, scan_frames(5, ranges, duplicate={3, 4}))
    b.send(can.Message(arbitration_id=0x333, is_extended_id=False, data=b"\x01\x02"))
    b.send(can.Message(arbitration_id=bus.LIDAR_SEG, is_extended_id=False, data=b"\x01\x02\x03"))
    b.send(frame("LIDAR_SEG", strict=False, seg_idx=45, range0=0, range1=0, range2=0, scan_seq=5))
    b.send(can.Message(arbitration_id=bus.GOAL_VECTOR, is_extended_id=False, data=b"\x01\x02\x03"))
    b.send(tick(5, first=True))
    counts, status = replies(b)
    assert status["state"] == bus.STATE_RUNNING  # the scan itself was complete
    assert status["frame_faults"] == 6
    assert all(abs(c) <= contract.SERVO_LIMIT_COUNTS for c in counts)


def test_a_scan_in_one_record_and_records_that_are_not_whole_frames(firmware):
    """send_batch: a scan's frames as one record, the replies as one record back (split by the
    bus into frames); a record that is not whole struct can_frame is dropped and counted."""
    import socket

    proc, b = firmware
    ranges = [2500] * 120
    b.send_batch([(f.arbitration_id, bytes(f.data)) for f in scan_frames(1, ranges) + [tick(1, first=True)]])
    counts, status = replies(b)
    assert status["state"] == bus.STATE_RUNNING and status["frame_faults"] == 0
    raw = socket.socket(fileno=b.fileno())  # the bus's own socket: a record of 20 bytes
    raw.send(bytes(20))
    raw.detach()
    b.send_batch([(f.arbitration_id, bytes(f.data)) for f in scan_frames(2, ranges) + [tick(2)]])
    counts2, status2 = replies(b)
    assert status2["frame_faults"] == 1 and status2["scan_seq"] == 2
    with pytest.raises(can.CanOperationError):
        b.send_batch([(0x123, bytes(9))])


def test_estop_latches_a_straight_body(firmware):
    _p, b = firmware
    ranges = [800] * 120
    run_good(b, 0, ranges, first=True)
    b.send(frame("ESTOP", reason=1))
    stopped, status = replies(b)
    assert stopped == [0] * 8 and status["state"] == bus.STATE_ESTOP
    again, status = run_good(b, 1, ranges)
    assert again == [0] * 8 and status["state"] == bus.STATE_ESTOP


def test_help_and_bad_arguments():
    import subprocess
    binary = build("host")
    r = subprocess.run([binary], capture_output=True, text=True)
    assert r.returncode == 2 and "usage" in r.stderr
    r = subprocess.run([binary, "--can", "nosuchcan0"], capture_output=True, text=True)
    assert r.returncode == 1 and ("no kernel CAN" in r.stderr or "ip link add" in r.stderr)


@pytest.mark.parametrize("flags, says", [
    ("-std=gnu99 -O2", "lack -ffp-contract=off"),
    ("-std=c99 -ffp-contract=off -ffp-contract=fast", "turn float contraction on (-ffp-contract=fast)"),
])
def test_the_build_refuses_float_contraction(tmp_path, flags, says):
    """a*b+c fused into one rounding would not be the twin's arithmetic: make refuses in one line."""
    import subprocess
    r = subprocess.run(["make", "-s", "-C", str(FIRMWARE), f"WARN={flags}", f"BUILD={tmp_path}", "host"],
                       capture_output=True, text=True, timeout=60)
    errors = [line for line in r.stderr.splitlines() if "***" in line]
    assert r.returncode != 0 and len(errors) == 1 and says in errors[0], r.stderr
    assert not (tmp_path / "host").exists()
