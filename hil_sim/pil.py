"""Processor-in-the-loop: a target's image (make -C firmware mcu-pil TARGET=BOARD; the
Cortex-M4F ``m4f``, or without an FPU the Cortex-M3 ``m3``, the Cortex-M0 ``m0`` or the
RV32IMAC ``rv32``) under QEMU, its
UART0 on a local TCP socket speaking SLCAN, and python-can's own ``slcan`` interface on
the other end (pyserial's ``socket://`` URL handler). QEMU runs with ``-icount``, so the
instructions the image counts per control step are the same on every run.

QEMU is started so that it cannot outlive this process (it gets SIGTERM when its parent
dies, PR_SET_PDEATHSIG) and is stopped by ``Link.close`` on every other exit path.
"""

from __future__ import annotations

import ctypes
import shutil
import signal
import socket
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import can

from snakeneat.bench import mcu as bench_mcu
from snakeneat.hil_sim.transport import Link, TransportError, firmware_value, make_firmware

BOARDS = ("m4f", "m3", "m0", "rv32", "rv32f")  # firmware/Makefile's PIL_TARGETS: the targets with a UART and a clock the image drives
SLCAN_VERSION = (10, 13)  # what the image answers to V (slcan.c)


def default_image(board: str = "m4f") -> Path:
    """Where make -C firmware mcu-pil TARGET=BOARD puts the image, from the project root (as
    snake-sil's host default)."""
    return Path("firmware/build") / board / "snake_pil.elf"


def qemu_pil_command(board: str = "m4f") -> list[str]:
    """How the PIL image of ``board`` runs: the emulator and the firmware Makefile's QEMU_PIL."""
    return firmware_value("qemu-pil-args", board).split()


def icount_shift(board: str = "m4f") -> int:
    args = qemu_pil_command(board)
    return int(args[args.index("-icount") + 1].split("=")[1])


def require_qemu(board: str = "m4f") -> None:
    """TransportError naming what to install unless ``board``'s QEMU is here (to run an image)."""
    qemu = qemu_pil_command(board)[0]
    if shutil.which(qemu) is None:
        raise TransportError(f"{qemu} not found: apt-get install {bench_mcu.packages(board)}")


def require_tools(board: str = "m4f") -> None:
    """TransportError naming what to install unless ``board``'s compiler and QEMU are here (to build one)."""
    try:
        bench_mcu.require_tools(board)
    except bench_mcu.ToolMissing as e:
        raise TransportError(str(e)) from None


def build_image(ctrl_dir: Path | None = None, build_dir: Path | None = None, board: str = "m4f") -> Path:
    """make -C firmware mcu-pil TARGET=BOARD (for another exported controller with ``ctrl_dir``); the ELF."""
    require_tools(board)
    return make_firmware("mcu-pil", ctrl_dir, build_dir, board) / board / "snake_pil.elf"


def image_size(elf: Path) -> dict:
    """Flash (code, constants, initialised data) and static RAM (data, bss; the stack is not
    counted) of an image, from arm-none-eabi-size -A."""
    out = subprocess.run(["arm-none-eabi-size", "-A", str(elf)], capture_output=True, text=True, check=True).stdout
    sec = {p[0]: int(p[1]) for p in (line.split() for line in out.splitlines()) if len(p) == 3 and p[0].startswith(".")}
    return {"flash_bytes": sec.get(".text", 0) + sec.get(".data", 0), "ram_bytes": sec.get(".data", 0) + sec.get(".bss", 0)}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _die_with_parent() -> None:
    ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


class CountingPort:
    """The serial port under python-can's slcan bus, counting the bytes each way."""

    def __init__(self, port):
        object.__setattr__(self, "_port", port)
        object.__setattr__(self, "bytes_written", 0)
        object.__setattr__(self, "bytes_read", 0)

    def write(self, data):
        object.__setattr__(self, "bytes_written", self.bytes_written + len(data))
        return self._port.write(data)

    def read(self, size=1):
        data = self._port.read(size)
        object.__setattr__(self, "bytes_read", self.bytes_read + len(data))
        return data

    def __getattr__(self, name):
        return getattr(self._port, name)

    def __setattr__(self, name, value):
        setattr(self._port, name, value)


class PilTarget:
    """One QEMU run of the PIL image; ``open`` gives the Link, ``profile`` what the image logged."""

    def __init__(self, image: Path | None = None, board: str = "m4f"):
        self.board = board
        self.image = Path(image) if image is not None else default_image(board)
        self._dir = tempfile.TemporaryDirectory(prefix="snake-pil-")
        self.profile_path = Path(self._dir.name) / "profile.txt"
        self.stderr_path = Path(self._dir.name) / "qemu.stderr"
        self.port: CountingPort | None = None

    def open(self, timeout_s: float = 20.0) -> Link:
        require_qemu(self.board)
        if not self.image.is_file():
            raise TransportError(f"PIL image {self.image} is not built: run make -C firmware mcu-pil TARGET={self.board}")
        port = _free_port()
        with open(self.stderr_path, "wb") as err:
            proc = subprocess.Popen([*qemu_pil_command(self.board), "-chardev", f"file,id=sh0,path={self.profile_path}",
                                     "-serial", f"tcp:127.0.0.1:{port},server=on,wait=off", "-kernel", str(self.image)],
                                    stdin=subprocess.DEVNULL, stdout=err, stderr=err, preexec_fn=_die_with_parent)
        try:
            bus = self._connect(proc, port, time.monotonic() + timeout_s)
        except BaseException:
            _stop_qemu(proc)
            raise
        machine = qemu_pil_command(self.board)[2]  # qemu-system-arm -M MACHINE ...
        return Link(proc, bus, f"slcan socket://127.0.0.1:{port} (QEMU {machine}, {self.board})", stop=_stop_qemu)

    def _wait_ready(self, proc: subprocess.Popen, end: float) -> None:
        """Until the image has set up its UART (it logs "pil ready" after): a byte that comes
        before is lost. A 16550 clears its FIFOs when they are turned on, so on the RV32IMAFC
        the "O" python-can sends on connecting was dropped whenever QEMU took it first, and the
        image refused every frame of a channel never opened. A board booting before its host
        opens the port is what a bench does too."""
        while not self.profile_path.exists() or "pil ready" not in self.profile_path.read_text(errors="replace"):
            if proc.poll() is not None:
                raise TransportError(f"QEMU exited with code {proc.returncode}: {self.qemu_stderr()}")
            if time.monotonic() > end:
                raise TransportError(f"{self.image} did not start (no \"pil ready\" on its semihosting chardev)")
            time.sleep(0.01)

    def _connect(self, proc: subprocess.Popen, port: int, end: float) -> can.BusABC:
        self._wait_ready(proc, end)
        while True:
            if proc.poll() is not None:
                raise TransportError(f"QEMU exited with code {proc.returncode}: {self.qemu_stderr()}")
            try:
                bus = can.Bus(interface="slcan", channel=f"socket://127.0.0.1:{port}", sleep_after_open=0)
                break
            except can.CanError:
                if time.monotonic() > end:
                    raise TransportError(f"QEMU did not open its serial socket on port {port}") from None
                time.sleep(0.02)
        self.port = CountingPort(bus.serialPortOrig)  # type: ignore[attr-defined]  # python-can's slcan bus
        bus.serialPortOrig = self.port  # type: ignore[attr-defined]
        version = bus.get_version(max(0.5, end - time.monotonic()))  # type: ignore[attr-defined]
        if version != SLCAN_VERSION:
            bus.shutdown()
            raise TransportError(f"{self.image} does not answer on SLCAN (V gave {version}): is it the mcu-pil image?")
        return bus

    def qemu_stderr(self) -> str:
        text = self.stderr_path.read_text(errors="replace").strip() if self.stderr_path.exists() else ""
        return text.splitlines()[-1] if text else "no message"

    def profile(self) -> tuple[int | None, list[tuple[int, ...]]]:
        """(the image's self-check: what 1,000 nops measure, [(scan_seq, assembly, step, inputs,
        network) per computed scan])."""
        calib: int | None = None
        rows: list[tuple[int, ...]] = []
        if not self.profile_path.exists():
            return calib, rows
        for line in self.profile_path.read_text().splitlines():
            parts = line.split()
            if line.startswith("pil ready:"):
                calib = int(parts[-1])
            elif parts[:1] == ["pil"] and len(parts) == 6:
                rows.append(tuple(int(v) for v in parts[1:]))
        return calib, rows

    def figures(self, steps: int) -> dict:
        """What the image counted during the run, and the SLCAN bytes on its UART per step."""
        assert self.port is not None, "figures() of a PIL target that never opened its serial port"
        calibration, rows = self.profile()
        _, assembly, step, inputs, network = (list(col) for col in zip(*rows)) if rows else ([],) * 5
        spread = lambda v: {"min": min(v), "median": statistics.median(v), "max": max(v)} if v else None  # noqa: E731
        return {"board": self.board, "icount_shift": icount_shift(self.board), "self_check_1000_nops": calibration,
                "instructions_step": spread(step), "instructions_scan_assembly": spread(assembly),
                "instructions_total": spread([a + b for a, b in zip(assembly, step)]),
                # the step's parts, measured apart on the same scans (the gait is the rest of the step)
                "instructions_step_inputs": spread(inputs), "instructions_step_network": spread(network),
                "instructions_step_gait": spread([s - i - n for s, i, n in zip(step, inputs, network)]),
                "slcan_bytes_per_step": {"to_target": self.port.bytes_written / max(steps, 1),
                                         "from_target": self.port.bytes_read / max(steps, 1)}}

    def cleanup(self) -> None:
        self._dir.cleanup()


def _stop_qemu(proc: subprocess.Popen) -> int:
    """QEMU never ends by itself: SIGTERM, then SIGKILL."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
    return proc.wait(5)
