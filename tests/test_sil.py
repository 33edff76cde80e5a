"""snake-sil: the compiled firmware over the bus drives the snake exactly as the twin does."""

import json
import signal
import subprocess
import sys
import time

import can
import pytest

from conftest import ROOT, builds_in_firmware_tree, run_cli
from firmware_harness import build
from snakeneat import SHIPPED_MODEL

pytestmark = [pytest.mark.slow, builds_in_firmware_tree]  # over a few seconds: not in the fast tier (-m 'not slow')

TWIN = ROOT / "firmware" / "generated" / "controller_twin.py"
GOAL_FRAMES = int("#define SNAKE_NEEDS_GOAL 1" in (ROOT / "firmware" / "generated" / "controller.h").read_text())


@pytest.fixture(scope="module")
def firmware():
    return build("host")


@pytest.mark.parametrize("arena", ["paper", "random:3"])
def test_sil_equals_twin_in_the_simulator(tmp_path, firmware, arena):
    sil = run_cli("snake-sil", "--can", "socketpair", "--firmware", firmware, "--arena", arena,
                  "--json", "--log", str(tmp_path / "bus.log"), "--plot", str(tmp_path / "sil.png"))
    assert sil.returncode == 0, sil.stderr
    twin = run_cli("snake-eval", "--controller", f"twin:{TWIN}", "--arena", arena, "--json",
                   "--plot", str(tmp_path / "twin.png"))
    assert twin.returncode == 0, twin.stderr
    a, b = json.loads(sil.stdout), json.loads(twin.stdout)
    for key in ("steps", "collisions", "reached_goal", "final_head_pose", "fitness", "path_length_m"):
        assert a[key] == b[key], key  # equal to the bit
    assert a["firmware_exit_code"] == 0
    assert a["faults_harness"]["deadline_misses"] == 0 and a["faults_firmware"]["scan_faults"] == 0
    assert 0.05 < a["bus"]["load_1mbit_worst_case"] < 0.10  # about 7-8% at 12 Hz
    assert a["bus"]["frames_to_controller"] == a["steps"] * (42 + GOAL_FRAMES)  # 40 LIDAR_SEG, heading, (goal), tick
    assert a["bus"]["frames_from_controller"] == 3 * a["steps"]
    assert a["compute_cost_us"]["p50"] is not None
    frames = list(can.LogReader(str(tmp_path / "bus.log")))
    assert len(frames) == a["bus"]["frames_to_controller"] + a["bus"]["frames_from_controller"]
    if arena == "paper":  # the shipped controller, as trained (firmware/generated is it, in its firmware form)
        trained = run_cli("snake-eval", str(ROOT / SHIPPED_MODEL), "--arena", arena, "--json",
                          "--plot", str(tmp_path / "neat.png"))
        assert trained.returncode == 0, trained.stderr
        c = json.loads(trained.stdout)
        assert (c["steps"], c["collisions"], c["final_head_pose"]) == (a["steps"], a["collisions"], a["final_head_pose"])


def test_lidar_loss_counted_alike_on_both_sides(tmp_path, firmware):
    r = run_cli("snake-sil", "--can", "socketpair", "--firmware", firmware, "--drop-rate", "0.05",
                "--seed", "5", "--json", "--log", str(tmp_path / "d.log"), "--plot", str(tmp_path / "d.png"))
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout)
    h, fw = m["faults_harness"], m["faults_firmware"]
    assert h["dropped"] > 0 and h["scans_with_drops"] > 0
    # every scan that lost a frame is a scan fault of the firmware; at 5% most are filled, not held
    assert fw["scan_faults"] == h["scans_with_drops"] > 255  # the rolling 8-bit counter, summed up
    assert fw["holds"] < h["scans_with_drops"] / 4 and fw["frame_faults"] == 0


def test_lidar_loss_is_survived_and_counted(tmp_path, firmware):
    r = run_cli("snake-sil", "--can", "socketpair", "--firmware", firmware, "--drop-rate", "0.05",
                "--corrupt-rate", "0.02", "--seed", "3", "--json", "--log", str(tmp_path / "b.log"), "--plot", str(tmp_path / "p.png"))
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout)
    h, fw = m["faults_harness"], m["faults_firmware"]
    assert h["dropped"] > 0 and h["corrupted"] > 0 and h["out_of_limit_commands"] == 0
    # a scan that lost a segment cannot be computed: the firmware counts one scan fault per such tick
    assert fw["scan_faults"] > 0 and fw["holds"] > 0
    assert h["deadline_misses"] == 0


def test_firmware_killed_mid_run(tmp_path, firmware):
    cmd = [str(ROOT / ".venv" / "bin" / "snake-sil") if (ROOT / ".venv").exists() else "snake-sil",
           "--can", "socketpair", "--firmware", firmware, "--json", "--deadline-ms", "300",
           "--log", str(tmp_path / "k.log"), "--plot", str(tmp_path / "k.png")]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen = []
    deadline = time.monotonic() + 120
    while not any("step 100:" in line for line in seen) and time.monotonic() < deadline:  # mid-run, however loaded
        seen.append(proc.stderr.readline())
    fw = subprocess.run(["pgrep", "-f", f"{firmware} --can fd:"], capture_output=True, text=True).stdout.split()
    assert fw, "the firmware process was not found"
    for pid in fw:
        subprocess.run(["kill", "-9", pid])
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 1
    last = ("".join(seen) + err).strip().splitlines()[-1]
    assert last.startswith("snake-sil: error:") and "firmware" in last
    m = json.loads(out)
    assert m["steps"] > 0 and "error" in m
    assert (tmp_path / "k.log").stat().st_size > 0
    assert not subprocess.run(["pgrep", "-f", f"{firmware} --can fd:"], capture_output=True).stdout


def test_missing_firmware_and_vcan_errors(tmp_path):
    r = run_cli("snake-sil", "--firmware", str(tmp_path / "none"))
    assert r.returncode == 2 and "make -C firmware" in r.stderr
    r = run_cli("snake-sil", "--can", "vcan9", "--firmware", build("host"))
    assert r.returncode == 2 and "ip link add dev vcan9 type vcan" in r.stderr


def test_python_can_tools_use_the_socketpair_interface(firmware):
    """The interface is registered: python-can's own Bus() and logger open it by name."""
    import socket
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    bus = can.Bus(interface="socketpair", channel=f"fd:{b.detach()}")  # the bus owns the fd now
    a.send(bytes.fromhex("00020000" "08000000" "0102030405060708"))
    msg = bus.recv(1.0)
    assert msg.arbitration_id == 0x200 and msg.data == bytes(range(1, 9))
    bus.shutdown()
    bus.shutdown()  # safe twice
    a.close()
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    logger = subprocess.Popen([sys.executable, "-m", "can.logger", "-i", "socketpair", "-c", f"fd:{b.fileno()}"],
                              pass_fds=[b.fileno()], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True,
                              preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # as test_pil: nohup
    b.close()
    time.sleep(2.0)
    a.send(bytes.fromhex("00020000" "08000000" "0102030405060708"))
    time.sleep(1.0)
    logger.send_signal(signal.SIGINT)
    try:
        out, err = logger.communicate(timeout=30)
    except subprocess.TimeoutExpired:  # a loaded machine: what it logged is the point, not how it stops
        logger.kill()
        out, err = logger.communicate()
    a.close()
    assert "200" in out and "01 02 03 04 05 06 07 08" in out, out + err


def test_task_comes_from_the_exported_controller(tmp_path, firmware):
    """Plain snake-sil runs the task the firmware was exported for; a different one given by
    hand is refused on one line, naming what differs."""
    r = run_cli("snake-sil", "--can", "socketpair", "--firmware", firmware, "--task", "paper", "--json",
                "--log", str(tmp_path / "t.log"), "--plot", str(tmp_path / "t.png"))
    assert r.returncode == 2
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("snake-sil: error: --task paper is not the task") and "[gait]" in last


def test_late_ticks_are_deadline_misses_here_and_stale_ticks_there(tmp_path, firmware):
    """--delay-ms past --deadline-ms: the tick reaches the firmware after the next scan's
    segments, both sides count the same late scans, and the answers to them are discarded."""
    r = run_cli("snake-sil", "--can", "socketpair", "--firmware", firmware, "--delay-ms", "60", "--deadline-ms", "40",
                "--delay-rate", "0.05", "--seed", "2", "--json", "--log", str(tmp_path / "d.log"), "--plot", str(tmp_path / "d.png"))
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout)
    h, fw = m["faults_harness"], m["faults_firmware"]
    assert h["delayed_scans"] > 5
    late = h["late_ticks"]
    assert h["deadline_misses"] in (late, late + 1)  # the episode's last late tick may never go out
    assert late > 5 and fw["scan_faults"] == late and fw["holds"] + fw["safe_stops"] >= late // 2
    assert h["stale_replies"] == late
    ok = run_cli("snake-sil", "--can", "socketpair", "--firmware", firmware, "--delay-ms", "5", "--deadline-ms", "400",
                 "--delay-rate", "0.05", "--json", "--log", str(tmp_path / "e.log"), "--plot", str(tmp_path / "e.png"))
    m = json.loads(ok.stdout)
    assert m["faults_harness"]["delayed_scans"] > 5 and m["faults_harness"]["deadline_misses"] == 0
    assert m["faults_firmware"]["scan_faults"] == 0


def test_socketpair_bus_refuses_what_it_cannot_carry():
    import socket
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    bus = can.Bus(interface="socketpair", channel=f"fd:{b.detach()}")
    with pytest.raises(can.CanError, match="0-8 bytes"):
        bus.send(can.Message(arbitration_id=0x123, is_extended_id=False, data=bytes(12), is_fd=True))
    with pytest.raises(can.CanError, match="0-8 bytes"):
        bus.send(can.Message(arbitration_id=0x123, is_extended_id=False, data=bytes(8), dlc=12, check=False))
    bus.shutdown()
    a.close()
    s1, s2 = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
    with pytest.raises(can.CanInitializationError, match="SOCK_SEQPACKET"):
        can.Bus(interface="socketpair", channel=s2)
    s1.close()
    s2.close()


def test_main_job_builds_and_runs_the_model_it_is_given(tmp_path):
    """The main job's export and build use the one --model (they once exported the Makefile's
    default and measured the model given), in its own folder, leaving firmware/generated alone."""
    from snakeneat.hil_sim.chain import export_and_build
    other = ROOT / "models" / "paper" / "best.pkl"
    before = {p.name: p.read_bytes() for p in (ROOT / "firmware" / "generated").iterdir()}
    ctrl, binary = export_and_build(other, tmp_path, log=lambda s: None)
    assert binary.is_file()
    header = (ctrl / "controller.c").read_text()
    import hashlib
    import json as json_mod

    from snakeneat import genome_io
    genome = genome_io.load_controller(other)[0]
    sha = hashlib.sha256(json_mod.dumps(genome_io.genome_to_dict(genome), sort_keys=True).encode()).hexdigest()
    assert f"genome sha256 {sha}" in header  # the model given, not the shipped one
    assert str(other) in header  # the command line in the provenance names the model given
    assert {p.name: p.read_bytes() for p in (ROOT / "firmware" / "generated").iterdir()} == before


def test_a_negative_start_is_taken_as_written(tmp_path, firmware):
    """--start -0.05,0.02,-3 (argparse alone reads the value as an option) is the episode of
    --start=-0.05,0.02,-3, and not the nominal one."""
    runs = [run_cli("snake-sil", "--can", "socketpair", "--firmware", firmware, "--max-steps", "40", "--json",
                    "--log", str(tmp_path / f"{k}.log"), "--plot", str(tmp_path / f"{k}.png"), *start)
            for k, start in (("spaced", ["--start", "-0.05,0.02,-3"]), ("joined", ["--start=-0.05,0.02,-3"]), ("nominal", []))]
    assert all(r.returncode == 0 for r in runs), [r.stderr for r in runs]
    spaced, joined, nominal = (json.loads(r.stdout)["final_head_pose"] for r in runs)
    assert spaced == joined != nominal


def test_pin_cpu_runs_the_same_episode_and_refuses_a_cpu_it_cannot_use(tmp_path, firmware):
    import os
    cpu = max(os.sched_getaffinity(0))
    runs = [run_cli("snake-sil", "--can", "socketpair", "--firmware", firmware, "--max-steps", "120", "--json",
                    "--log", str(tmp_path / f"{k}.log"), "--plot", str(tmp_path / f"{k}.png"), *extra)
            for k, extra in (("free", []), ("pinned", ["--pin-cpu", str(cpu)]))]
    assert all(r.returncode == 0 for r in runs), runs[1].stderr
    free, pinned = (json.loads(r.stdout) for r in runs)
    assert (free["steps"], free["final_head_pose"]) == (pinned["steps"], pinned["final_head_pose"]) and free["steps"] == 120
    bad = run_cli("snake-sil", "--can", "socketpair", "--firmware", firmware, "--pin-cpu", "4095", "--json")
    assert bad.returncode == 2 and "--pin-cpu 4095: this process may run on CPUs" in bad.stderr.strip().splitlines()[-1]
