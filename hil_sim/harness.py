"""One episode in lockstep: the simulated snake and the firmware, talking only CAN.

Per control step the harness sends the scan (40 LIDAR_SEG), BODY_HEADING, GOAL_VECTOR (for
a controller of the nav input set) and SIM_TICK, then waits for SERVO_CMD_A, SERVO_CMD_B
and CTRL_STATUS of that scan. Receiving B applies the eight commands and the simulator
steps. No B before the deadline is a fault: the joints hold their last command for that
step. Faults are injected, seeded, on the simulator-to-controller direction only: LiDAR
frames dropped or corrupted, and ticks delayed.

A delayed tick (``delay_ms``, on a ``delay_rate`` fraction of scans) goes out that long
after the scan, inside the step's deadline window. A delay past the deadline is a deadline
miss here, and the tick reaches the controller late, after the next scan's segments: the
firmware counts it as a stale tick (a scan fault) and holds, and the harness discards the
answer to it. Both sides count the same late scans.
"""

from __future__ import annotations

import dataclasses
import math
import random
import time
from collections.abc import Sequence

import can
import numpy as np

from snakeneat import bus as busdef
from snakeneat import contract
from snakeneat.hil_sim.busload import frame_bits_worst_case
from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.episode import episode_metrics, run_episode


class FirmwareLost(RuntimeError):
    """The firmware process died or stopped answering."""


@dataclasses.dataclass
class Faults:
    drop_rate: float = 0.0
    corrupt_rate: float = 0.0
    delay_ms: float = 0.0
    seed: int = 0
    delay_rate: float = 1.0  # fraction of scans whose tick is delayed by delay_ms


_FRAME_BITS = [frame_bits_worst_case(n) for n in range(9)]  # by data length
ROLLING_COUNTERS = ("scan_faults", "frame_faults", "holds", "safe_stops")  # 8-bit, rolling, in CTRL_STATUS


@dataclasses.dataclass
class Counters:
    frames_out: int = 0
    bytes_out: int = 0
    frames_in: int = 0
    bytes_in: int = 0
    bits_worst_case: int = 0
    dropped: int = 0
    scans_with_drops: int = 0  # what the firmware should count as scan faults in a drop-only run
    corrupted: int = 0
    delayed_scans: int = 0
    late_ticks: int = 0  # ticks delivered after the deadline (after the next scan's segments)
    deadline_misses: int = 0
    stale_replies: int = 0  # answers to an earlier scan (a late tick's hold), discarded
    garbage_in: int = 0  # frames from the firmware with an unknown id or a wrong length
    out_of_limit_commands: int = 0


def _percentile(values: Sequence[float], q: float, scale: float = 1.0) -> float | None:
    """The q-quantile of ``values`` times ``scale``, or None for no values."""
    if not values:
        return None
    s = sorted(values)
    return scale * s[min(len(s) - 1, int(math.ceil(q * len(s))) - 1)]


class Harness:
    def __init__(self, env: SnakeEnv, can_bus: can.BusABC, proc, faults: Faults, deadline_s: float,
                 logger: can.Listener | None, progress=None, channel: str = "can0", goal_vector: bool = False,
                 cost_unit: str = "us"):
        self.channel = channel
        self.cost_unit = cost_unit  # of CTRL_STATUS compute_cost: "us" on the host, "instructions" on the target
        self.goal_vector = goal_vector  # the controller reads GOAL_VECTOR (input set nav)
        self._late_tick: tuple[int, bytes] | None = None
        self.env, self.bus, self.proc, self.faults = env, can_bus, proc, faults
        self.deadline_s = deadline_s
        self.logger = logger
        self.progress = progress
        self._seg = busdef.layout("LIDAR_SEG")
        self._seg_records = np.zeros(busdef.SEGMENTS, dtype=self._seg.dtype())
        self._seg_records["seg_idx"] = np.arange(busdef.SEGMENTS)
        self._replies = {busdef.layout(n).frame_id: busdef.layout(n) for n in ("SERVO_CMD_A", "SERVO_CMD_B", "CTRL_STATUS")}
        self._send_batch = getattr(can_bus, "send_batch", None)  # SocketPairBus: a scan in one system call
        self._out: list[tuple[int, bytes]] = []
        self.rng = random.Random(faults.seed)
        self.c = Counters()
        self.cost: list[int] = []
        self.round_trip_s: list[float] = []
        self.status: dict | None = None
        self.firmware_totals = dict.fromkeys(ROLLING_COUNTERS, 0)  # unrolled from CTRL_STATUS
        self.trace_xy: list[tuple[float, float]] = []
        self._sim_t0 = time.time()

    # -- frames ------------------------------------------------------------------------------
    # A frame is (identifier, payload). Payloads are packed with the DBC's struct layouts
    # (snakeneat.bus.layout: the bytes cantools gives, checked in tests/test_bus_contract.py,
    # at a tenth of its cost) and a scan goes out in one batch (SocketPairBus.send_batch: one
    # record, one system call) where the bus offers one. can.Message objects are made only
    # for the log.
    def _frame(self, name: str, **raw: int) -> tuple[int, bytes]:
        layout = busdef.layout(name)
        return layout.frame_id, layout.pack(**raw)

    def _log(self, frame_id: int, data: bytes, sent: bool) -> None:
        if self.logger is not None:
            self.logger(can.Message(timestamp=self._sim_t0 + self.env.world.t_s,  # the log's clock is simulation time
                                    arbitration_id=frame_id, is_extended_id=False, data=data, channel=self.channel,
                                    is_rx=not sent))

    def _inject(self, frame: tuple[int, bytes]) -> tuple[int, bytes] | None:
        """A LIDAR_SEG frame through the fault injection: dropped (None), bit-flipped or as is."""
        frame_id, data = frame
        f = self.faults
        if frame_id != busdef.LIDAR_SEG:
            return frame
        if f.drop_rate and self.rng.random() < f.drop_rate:
            self.c.dropped += 1
            return None
        if f.corrupt_rate and self.rng.random() < f.corrupt_rate:
            flipped = bytearray(data)
            flipped[self.rng.randrange(len(flipped))] ^= 1 << self.rng.randrange(8)
            self.c.corrupted += 1
            return frame_id, bytes(flipped)
        return frame

    def _queue(self, frames: list[tuple[int, bytes]]) -> bool:
        """Queue frames for the next ``_flush``, through the fault injection when it is on;
        False when it dropped one of them."""
        kept = frames
        if self.faults.drop_rate or self.faults.corrupt_rate:
            kept = [fr for fr in map(self._inject, frames) if fr is not None]
        self._out.extend(kept)
        self.c.frames_out += len(kept)
        self.c.bytes_out += sum(len(d) for _, d in kept)
        self.c.bits_worst_case += sum(_FRAME_BITS[len(d)] for _, d in kept)
        if self.logger is not None:
            for frame_id, data in kept:
                self._log(frame_id, data, sent=True)
        return len(kept) == len(frames)

    def _flush(self) -> None:
        frames, self._out = self._out, []
        try:
            if self._send_batch is not None:
                self._send_batch(frames)
            else:
                for frame_id, data in frames:
                    self.bus.send(can.Message(arbitration_id=frame_id, is_extended_id=False, data=data))
        except can.CanError as e:
            raise FirmwareLost(f"the firmware's end of the bus is gone ({e})") from None

    def _segments(self, seq: int, scan_mm) -> list[tuple[int, bytes]]:
        """The scan's LIDAR_SEG frames: one numpy array of the DBC's payload record, filled
        column by column (signal by signal)."""
        n, rec = busdef.RANGES_PER_SEGMENT, self._seg_records
        ranges = np.asarray(scan_mm, dtype=np.uint16).reshape(busdef.SEGMENTS, n)
        rec["scan_seq"] = seq
        for j in range(n):
            rec[f"range{j}"] = ranges[:, j]
        packed, size = rec.tobytes(), self._seg.length
        return [(self._seg.frame_id, packed[k * size:(k + 1) * size]) for k in range(busdef.SEGMENTS)]

    def _send_scan(self, seq: int, scan_mm, heading: int, goal, first: bool, deadline: float) -> None:
        """The scan's frames, then its tick: at once, after a delay inside the deadline window,
        or (delayed past the deadline) held back until the next scan's segments are out."""
        complete = self._queue(self._segments(seq, scan_mm))
        self.c.scans_with_drops += not complete
        if self._late_tick is not None:  # the last scan's tick, arriving late
            self._queue([self._late_tick])
            self._late_tick = None
            self.c.late_ticks += 1
        self._queue([self._frame("BODY_HEADING", heading=int(heading), scan_seq=seq)])
        if self.goal_vector:
            bearing, distance, yaw = goal
            self._queue([self._frame("GOAL_VECTOR", bearing=int(bearing), distance=int(distance), head_yaw=int(yaw), scan_seq=seq)])
        t_us = round(self.env.world.t_s * 1e6) & 0xFFFFFFFF
        tick = self._frame("SIM_TICK", sim_time_us=t_us, scan_seq=seq, flags=busdef.TICK_FLAG_EPISODE_START if first else 0)
        f = self.faults
        if f.delay_ms and self.rng.random() < f.delay_rate:
            self._flush()
            self.c.delayed_scans += 1
            wait = min(f.delay_ms / 1000, max(0.0, deadline - time.monotonic()))
            time.sleep(wait)
            if time.monotonic() + 1e-4 >= deadline:
                self._late_tick = tick
                return
        self._queue([tick])
        self._flush()

    def _await_commands(self, seq: int, end: float) -> list[int] | None:
        """Servo counts of this scan's SERVO_CMD_A and B (then its CTRL_STATUS is read too),
        or None when B has not come by the deadline ``end`` (time.monotonic)."""
        a = counts = None
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return counts
            try:
                msg = self.bus.recv(left)
            except can.CanError as e:
                raise FirmwareLost(f"the firmware closed the bus ({e})") from None
            if msg is None:
                if self.proc.poll() is not None:
                    raise FirmwareLost(f"the firmware exited with code {self.proc.returncode}")
                return counts
            self.c.frames_in += 1
            self.c.bytes_in += len(msg.data)
            self.c.bits_worst_case += _FRAME_BITS[min(len(msg.data), 8)]
            self._log(msg.arbitration_id, bytes(msg.data), sent=False)
            layout = self._replies.get(msg.arbitration_id)
            try:
                decoded = layout.unpack(bytes(msg.data)) if layout is not None and not msg.is_extended_id else None
            except ValueError:
                decoded = None
            if decoded is None:  # an unknown id or a wrong length from the firmware: counted, ignored
                self.c.garbage_in += 1
                continue
            if msg.arbitration_id == busdef.SERVO_CMD_A:
                a = [decoded[f"joint{i}"] for i in range(4)]
            elif msg.arbitration_id == busdef.SERVO_CMD_B:
                if a is not None:
                    counts = a + [decoded[f"joint{i}"] for i in range(4, 8)]
            elif msg.arbitration_id == busdef.CTRL_STATUS:
                for k in ROLLING_COUNTERS:
                    self.firmware_totals[k] += (decoded[k] - (self.status or {}).get(k, 0)) & 0xFF
                self.status = decoded
                if decoded["scan_seq"] != seq:  # the answer to an earlier scan's late tick
                    self.c.stale_replies += 1
                    a = counts = None
                elif counts is not None:
                    self.cost.append(decoded["compute_cost"])
                    return counts

    # -- the episode: the harness is the episode's controller, its commands come over the bus --
    name = "firmware"

    def reset(self) -> None:
        self._last = [0] * contract.NUM_JOINTS

    @property
    def telemetry(self) -> tuple[None, None]:
        return None, None  # omega and phi0 stay inside the firmware

    def step_counts(self, scan_mm, heading_counts: int, goal=None) -> list[int]:
        env = self.env
        seq = env.steps % 256
        self.trace_xy.append(env.state.head_xy)
        if self.progress and env.steps and env.steps % 100 == 0:
            self.progress(env.steps, env.goal_distance_m(), env.collisions.count)
        t0 = time.perf_counter()
        deadline = time.monotonic() + self.deadline_s
        self._send_scan(seq, scan_mm, heading_counts, goal, first=env.steps == 0, deadline=deadline)
        counts = self._await_commands(seq, deadline)
        if counts is None:
            self.c.deadline_misses += 1
            counts = self._last
        else:
            self.round_trip_s.append(time.perf_counter() - t0)
        if any(abs(v) > contract.SERVO_LIMIT_COUNTS for v in counts):
            self.c.out_of_limit_commands += 1
            counts = [max(-contract.SERVO_LIMIT_COUNTS, min(contract.SERVO_LIMIT_COUNTS, v)) for v in counts]
        self._last = counts
        return counts

    def run(self, start_offset: tuple[float, float, float] | None = None, seed: int | None = None) -> dict:
        """The whole episode (from the layout's start moved by ``start_offset``: dx m, dy m,
        dyaw deg; ``seed`` seeds the simulator's sensor noise); on FirmwareLost,
        ``metrics(None)`` gives what was reached."""
        m, _ = run_episode(self.env, self, seed=seed, start_offset=start_offset)
        return self.metrics(m)

    def metrics(self, episode: dict | None) -> dict:
        """The episode's metrics (partial ones when ``episode`` is None) plus the bus's."""
        env, c = self.env, self.c
        sim_s = max(env.steps, 1) * env.task.physics.control_period_s
        firmware = {**self.status, **self.firmware_totals} if self.status else {}
        return {
            **(episode or episode_metrics(env, self.name, None, 0.0)),
            "bus": {"frames_to_controller": c.frames_out, "bytes_to_controller": c.bytes_out,
                    "frames_from_controller": c.frames_in, "bytes_from_controller": c.bytes_in,
                    "load_1mbit_worst_case": c.bits_worst_case / (1e6 * sim_s)},
            f"compute_cost_{self.cost_unit}": {"p50": _percentile(self.cost, 0.5), "p99": _percentile(self.cost, 0.99),
                                               "max": max(self.cost, default=None)},
            "round_trip_ms": {"p50": _percentile(self.round_trip_s, 0.5, scale=1e3),
                              "p99": _percentile(self.round_trip_s, 0.99, scale=1e3),
                              "mean": None if not self.round_trip_s else 1e3 * sum(self.round_trip_s) / len(self.round_trip_s)},
            "faults_harness": dataclasses.asdict(c) | {"injected": dataclasses.asdict(self.faults)},
            "faults_firmware": firmware,
        }
