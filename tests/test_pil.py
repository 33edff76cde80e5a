"""Processor-in-the-loop: a target's image itself (the Cortex-M4F, and in soft float the
Cortex-M3, the RV32IMAC and the Cortex-M0), under QEMU, steers the simulated snake over SLCAN on its UART exactly as the host
build and the twin do; its instruction counts, SLCAN bytes and fault counters are what they
must be; QEMU never outlives snake-sil."""

import json
import os
import shutil
import signal
import subprocess
import time

import pytest

from conftest import BIN, ROOT, builds_in_firmware_tree, needs_arm, run_cli, targets
from firmware_harness import build
from snakeneat import task as task_mod
from snakeneat.export.twin_loader import TwinController, load_twin_module, twin_task
from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.episode import run_episode

pytestmark = [pytest.mark.slow, builds_in_firmware_tree]  # over a few seconds: not in the fast tier (-m 'not slow')

STEPS = 150  # a short episode: PIL runs at about 15 control steps a second here
STARTS = ["0.05,-0.03,4", "-0.08,0.06,-7", "0.03,0.08,9", "0.06,0.02,-3", "-0.04,-0.07,-5"]  # jittered starts (m, m, deg)
TWIN = ROOT / "firmware" / "generated" / "controller_twin.py"
FIRMWARE = ROOT / "firmware"


BOARDS = ["m4f", "m3", "rv32", "m0", "rv32f"]
# the image's own count of one control step, by board (deterministic under -icount): the M3,
# the RV32IMAC and the M0 compute the same float32 bits in libgcc's soft float, about eight,
# fifteen and seventeen times the M4F's instructions; the RV32IMAFC in its FPU, about 1.3 times
STEP_INSTRUCTIONS = {"m4f": (1000, 20000), "m3": (8000, 80000), "rv32": (15000, 150000), "m0": (15000, 150000),
                     "rv32f": (1000, 20000)}
# what 1,000 nops measure, with their call and return and the clock's reads (pil_clock.h):
# the unit is exact; the nRF51's TIMER is read by a capture task and its register
SELF_CHECK = {"m4f": 1003, "m3": 1003, "rv32": 1003, "m0": 1006, "rv32f": 1003}


def pil_image(board: str) -> str:
    r = subprocess.run(["make", "-C", str(FIRMWARE), "mcu-pil", f"TARGET={board}"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    return str(FIRMWARE / "build" / board / "snake_pil.elf")


@pytest.fixture(scope="module")
def image():
    return pil_image("m4f")


# a parity run must not depend on the machine's load: past snake-sil's default deadline
# (500 ms) the joints hold their last command, which on a loaded CI runner once changed an
# M3 episode. Timing is snake-bench's to measure; here a step only has to come at all.
PARITY_DEADLINE_MS = "10000"


def sil(tmp_path, name: str, *args: str) -> dict:
    r = run_cli("snake-sil", "--max-steps", str(STEPS), "--json", "--deadline-ms", PARITY_DEADLINE_MS,
                "--log", str(tmp_path / f"{name}.log"), "--plot", str(tmp_path / f"{name}.png"), *args)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def twin_episode(start: str) -> dict:
    task = task_mod.from_dict(twin_task(load_twin_module(TWIN)), str(TWIN))
    env = SnakeEnv("paper", task.replace(episode={"max_steps": STEPS}), goal_radius="eval")
    try:
        m, _ = run_episode(env, TwinController(TWIN), start_offset=tuple(float(v) for v in start.split(",")))
    finally:
        env.close()
    return m


@pytest.mark.parametrize("board,start", [pytest.param(b.values[0], s, marks=b.marks, id=b.id)
                                         for b, s in zip(targets(*BOARDS), STARTS)])  # each board from its own start
def test_pil_steers_exactly_as_the_host_build_and_the_twin(tmp_path, board, start):
    mcu = sil(tmp_path, "mcu", "--target", "mcu", "--board", board, "--image", pil_image(board), f"--start={start}")
    host = sil(tmp_path, "host", "--can", "socketpair", "--firmware", build("host"), f"--start={start}")
    twin = twin_episode(start)
    for run in (mcu, host):  # a held command would change the episode: say so first
        assert run["faults_harness"]["deadline_misses"] == 0, run["faults_harness"]
    for key in ("steps", "collisions", "reached_goal", "final_head_pose", "path_length_m"):
        assert mcu[key] == host[key] == twin[key], key  # to the bit
    assert mcu["steps"] == STEPS
    p = mcu["pil"]
    assert p["self_check_1000_nops"] == SELF_CHECK[board]
    # the instructions CTRL_STATUS carries are the image's own count of each step
    assert mcu["compute_cost_instructions"]["max"] == p["instructions_step"]["max"]
    lo, hi = STEP_INSTRUCTIONS[board]
    assert p["board"] == board and lo < p["instructions_step"]["min"] <= p["instructions_step"]["max"] < hi
    assert p["instructions_scan_assembly"]["min"] > 0
    split = [p[f"instructions_step_{part}"]["median"] for part in ("inputs", "network", "gait")]
    assert all(v > 0 for v in split)
    if board == "m4f":
        assert 150 < split[1] < 300  # snake-bench mcu: 244 for the shipped network (table form)
    budget = json.loads((FIRMWARE / "budgets.json").read_text())["pil" if board == "m4f" else f"pil_{board}"]
    # deterministic under -icount: hard bounds
    assert p["instructions_step"]["max"] <= budget["instructions_step"]
    assert p["instructions_total"]["max"] <= budget["instructions_scan"]
    # every SLCAN byte accounted for (counted from the version query on): "V\r", then a line
    # of 6 + 2 x DLC bytes a frame; back: "\r" (to python-can's "O"), "V1013\r", "z\r" for
    # each frame received but the last tick's (the image sends it after its answer, unread
    # when the episode ends), the image's own frame lines
    bus = mcu["bus"]
    assert p["slcan_bytes_per_step"]["to_target"] * STEPS == pytest.approx(2 + 6 * bus["frames_to_controller"]
                                                                         + 2 * bus["bytes_to_controller"])
    assert p["slcan_bytes_per_step"]["from_target"] * STEPS == pytest.approx(
        7 + 2 * (bus["frames_to_controller"] - 1) + 6 * bus["frames_from_controller"] + 2 * bus["bytes_from_controller"])


@needs_arm
def test_the_int8_ppo_policy_steers_the_cortex_m3_as_the_host_build(tmp_path):
    """make demo MODEL=models/ppo-robust-contact/best.json QUANTIZE=int8 BOARD=m3: the PPO
    policy in int8, the form docs/porting.md ships on a part without an FPU, in the loop on
    the Cortex-M3 image under QEMU, the same to the bit as its host build; the episode starts
    from the int8 protocol's median run."""
    from snakeneat.hil_sim.chain import export_and_build, representative_start, run_pil
    model = ROOT / "models" / "ppo-robust-contact" / "best.json"
    ctrl, binary = export_and_build(model, tmp_path / "fw", log=lambda s: None, quantize=True)
    assert "int8" in (ctrl / "controller.c").read_text().split("*/")[0]  # the provenance says the form
    got = run_pil(ctrl, binary.parents[1], tmp_path, log=lambda s: None, board="m3")
    assert got["same_as_host"] and got["board"] == "m3"
    # snake-bench mcu: 51,285 instructions a step for this form on the M3 (708,296 in soft float)
    assert 40_000 < got["instructions_step"]["min"] <= got["instructions_step"]["max"] < 90_000
    seed, _ = representative_start(model, model.parent / "int8")
    assert seed != representative_start(model)[0]  # int8 form's own protocol, not the float one's


@pytest.mark.parametrize("board", targets(*BOARDS))
def test_pil_image_within_budget(board):
    from snakeneat.hil_sim.pil import image_size
    budget = json.loads((FIRMWARE / "budgets.json").read_text())["pil" if board == "m4f" else f"pil_{board}"]
    size = image_size(pil_image(board))
    assert 4000 < size["flash_bytes"] <= budget["flash_bytes"] and 0 < size["ram_bytes"] <= budget["ram_bytes"], size


@pytest.mark.parametrize("board", targets("m4f", "rv32f"))
def test_snake_bench_pil_measures_the_board_it_is_given(board):
    """snake-bench pil --board B: the same episode on B's image and the host build, B's own
    image and clock in the report."""
    from snakeneat.bench.mcu import TARGET_CLOCKS_MHZ
    from snakeneat.hil_sim.pil import image_size
    r = run_cli("snake-bench", "pil", "--board", board, "--steps", "20", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["board"] == board and out["steps"] == 20 and out["same_episode"] is True
    assert out["self_check_1000_nops"] == SELF_CHECK[board]
    assert out["image"] == image_size(pil_image(board))
    lo, hi = STEP_INSTRUCTIONS[board]
    assert lo < out["instructions_step"]["median"] < hi
    assert out["worst_scan_at_clock"]["clock_mhz"] == TARGET_CLOCKS_MHZ[board][0]


@needs_arm
def test_faults_are_counted_alike_on_the_target(tmp_path, image):
    faults = ("--drop-rate", "0.05", "--corrupt-rate", "0.02", "--seed", "3")
    mcu = sil(tmp_path, "mcu", "--target", "mcu", "--image", image, *faults)
    host = sil(tmp_path, "host", "--can", "socketpair", "--firmware", build("host"), *faults)
    assert mcu["faults_harness"]["dropped"] > 0 and mcu["faults_harness"]["corrupted"] > 0
    assert mcu["faults_harness"] == host["faults_harness"]
    fw_mcu, fw_host = (dict(m["faults_firmware"], compute_cost=None) for m in (mcu, host))
    assert fw_mcu == fw_host and fw_mcu["scan_faults"] > 0
    assert (mcu["steps"], mcu["final_head_pose"]) == (host["steps"], host["final_head_pose"])


def _children(pid: int) -> list[int]:
    return [int(c) for c in (open(f"/proc/{pid}/task/{pid}/children").read().split())]


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def _start_mid_run(tmp_path, image, board="m4f") -> tuple[subprocess.Popen, int]:
    """snake-sil --target mcu, once its episode is under way; it and QEMU's pid.

    SIGINT is reset to its default in the child: a test run started in the background of a
    non-interactive shell (nohup make test &) inherits SIGINT ignored, and Python then never
    raises KeyboardInterrupt, which is the shell's rule for background jobs, not snake-sil's."""
    proc = subprocess.Popen([str(BIN / "snake-sil"), "--target", "mcu", "--board", board, "--image", image, "--json",
                             "--deadline-ms", "2000",
                             "--log", str(tmp_path / "k.log"), "--plot", str(tmp_path / "k.png")],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    seen = []
    deadline = time.monotonic() + 120
    while not any("step 100:" in line for line in seen) and time.monotonic() < deadline:
        seen.append(proc.stderr.readline())
    qemu = [c for c in _children(proc.pid) if "qemu-system-arm" in open(f"/proc/{c}/cmdline").read()]
    assert len(qemu) == 1, seen
    return proc, qemu[0]


@needs_arm
@pytest.mark.parametrize("board,sig", [("m4f", signal.SIGTERM), ("m4f", signal.SIGINT), ("m3", signal.SIGTERM)])
def test_qemu_never_outlives_snake_sil(tmp_path, board, sig):
    proc, qemu = _start_mid_run(tmp_path, pil_image(board), board)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err.strip().splitlines()[-1] == "snake-sil: interrupted"
    assert not _alive(qemu)


@needs_arm
def test_qemu_killed_mid_run_is_a_clear_error(tmp_path, image):
    proc, qemu = _start_mid_run(tmp_path, image)
    os.kill(qemu, signal.SIGKILL)
    out, err = proc.communicate(timeout=60)  # no hang
    assert proc.returncode == 1
    last = err.strip().splitlines()[-1]
    assert last.startswith("snake-sil: error:") and "firmware" in last
    m = json.loads(out)
    assert m["steps"] >= 100 and "error" in m


@pytest.mark.parametrize("board, qemu, packages", [
    ("m4f", "qemu-system-arm", "gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm"),
    ("rv32", "qemu-system-riscv32", "gcc-riscv64-unknown-elf picolibc-riscv64-unknown-elf qemu-system-misc")])
def test_missing_qemu_names_the_packages(tmp_path, board, qemu, packages):
    """Every tool but the emulator (make reads the board's QEMU command from firmware/Makefile)."""
    tools = tmp_path / "bin"
    tools.mkdir()
    for name in ("make", "echo"):
        (tools / name).symlink_to(shutil.which(name))
    r = subprocess.run([str(BIN / "snake-sil"), "--target", "mcu", "--board", board, "--json"], cwd=ROOT,
                       capture_output=True, text=True, env={**os.environ, "PATH": str(tools)})
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1] == f"snake-sil: error: {qemu} not found: apt-get install {packages}"
