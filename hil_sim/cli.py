"""snake-sil: the compiled controller drives the simulated snake over a CAN bus.

--target host (default) runs the host build of the firmware on a socketpair or SocketCAN;
--target mcu runs a target's image itself under QEMU, on SLCAN over its UART: the Cortex-M4F
(--board m4f, the default) or the RV32IMAFC (--board rv32f), or without an FPU the Cortex-M3
(--board m3), the Cortex-M0 (--board m0) or the RV32IMAC (--board rv32).
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path

import can

from snakeneat import task as task_mod
from snakeneat.cli_options import fail, no_command, parents, run_command, with_commands
from snakeneat.export.twin_loader import load_twin_module, twin_task
from snakeneat.hil_sim import pil
from snakeneat.hil_sim.harness import Faults, FirmwareLost, Harness
from snakeneat.hil_sim.transport import TransportError, open_link, pin_to_cpu
from snakeneat.train.sim import arena as arena_mod
from snakeneat.train.sim import perturb, plots
from snakeneat.train.sim.env import SnakeEnv

DEFAULT_FIRMWARE = Path("firmware/build/host/snake_ctrl")
DEFAULT_CONTROLLER = Path("firmware/generated")


def exported_task(controller_dir: Path, given: str | None) -> task_mod.TaskConfig:
    """The task the controller in ``controller_dir`` was exported for; ``given`` must match it."""
    exported = task_mod.from_dict(twin_task(load_twin_module(controller_dir / "controller_twin.py")),
                                  f"{controller_dir}/controller_twin.py")
    if given is not None:
        wanted = task_mod.load_task(given)
        if wanted != exported:
            differ = sorted(k for k, v in wanted.to_dict().items() if exported.to_dict()[k] != v)
            raise ValueError(f"--task {given} is not the task {controller_dir} was exported for "
                             f"(input set {exported.inputs.set}; they differ in [{'], ['.join(differ)}]): "
                             "leave --task out, or re-export the firmware for it")
    return exported


COMMANDS = {  # name: (module, what it does)
    "loss-sweep": ("snakeneat.hil_sim.loss_sweep", "success rate under LiDAR frame loss, over seeds"),
}


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="snake-sil", usage="snake-sil [COMMAND] [options]",
                                 description=with_commands(__doc__, COMMANDS,
                                                           "without a command: one episode over the bus, with the "
                                                           "options below."),
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 parents=parents(arena="paper", seed=0, json=True))
    ap.add_argument("--target", choices=["host", "mcu"], default="host",
                    help="host: the host build (make -C firmware); mcu: the --board's image under QEMU, on SLCAN "
                         "(make -C firmware mcu-pil TARGET=BOARD)")
    ap.add_argument("--board", choices=pil.BOARDS, default="m4f",
                    help="with --target mcu: m4f, the Cortex-M4F on mps2-an386; m3, the Cortex-M3 (soft float) "
                         "on mps2-an385; m0, the Cortex-M0 (soft float) on microbit; rv32, the RV32IMAC (soft float) on sifive_e; "
                         "rv32f, the RV32IMAFC on virt (default: %(default)s)")
    ap.add_argument("--image", type=Path, default=None,
                    help="with --target mcu: the PIL image (default: firmware/build/BOARD/snake_pil.elf)")
    ap.add_argument("--can", default="auto", help="auto (vcan0 if it exists, else socketpair), socketpair, or a SocketCAN interface")
    ap.add_argument("--firmware", default=str(DEFAULT_FIRMWARE),
                    help=f"host firmware binary (default: {DEFAULT_FIRMWARE}; make -C firmware)")
    ap.add_argument("--controller", type=Path, default=DEFAULT_CONTROLLER,
                    help=f"the exported controller the firmware was built from (default: {DEFAULT_CONTROLLER}): "
                         "the simulator runs its task and sends GOAL_VECTOR if its input set needs it")
    ap.add_argument("--task", default=None,
                    help="check that the firmware was exported for this task preset or TOML (default: use the exported one)")
    ap.add_argument("--deadline-ms", type=float, default=500.0, help="wait for SERVO_CMD_B at most this long per step (default: 500)")
    ap.add_argument("--drop-rate", type=float, default=0.0, help="fraction of LIDAR_SEG frames dropped (seeded)")
    ap.add_argument("--corrupt-rate", type=float, default=0.0, help="fraction of LIDAR_SEG frames with one bit flipped (seeded)")
    ap.add_argument("--delay-ms", type=float, default=0.0,
                    help="deliver SIM_TICK this late after its scan; past --deadline-ms it is a deadline miss and the tick "
                         "arrives after the next scan (a stale tick to the firmware)")
    ap.add_argument("--delay-rate", type=float, default=1.0, help="fraction of scans whose tick is delayed (default: 1, every one)")
    ap.add_argument("--start", default="0,0,0", metavar="DX,DY,DYAW",
                    help="start pose offset from the layout's start: metres, metres, degrees (default: 0,0,0)")
    ap.add_argument("--range-noise-mm", type=float, default=0.0, help="Gaussian LiDAR range noise in the simulator (mm)")
    ap.add_argument("--perturb", choices=list(perturb.NAMED), default=None, metavar="NAME",
                    help="the robot the firmware meets, drawn from --seed (snake-eval protocol --set stress): "
                         + "; ".join(f"{k}: {what}" for k, (what, _) in perturb.NAMED.items()).replace("%", "%%")
                         + ". Goal error and dead rays go out in GOAL_VECTOR and LIDAR_SEG, latency delays the "
                           "firmware's commands, robot constants change the simulator")
    ap.add_argument("--pin-cpu", type=int, default=None, metavar="CPU",
                    help="run snake-sil and the host firmware on this one CPU: in lockstep they never run at once, "
                         "and the bus round trip drops by about half on an idle machine (default: no pinning)")
    ap.add_argument("--max-steps", type=int, default=None, metavar="N",
                    help="end the episode after N control steps (default: the task's episode length)")
    ap.add_argument("--log", type=Path, default=Path("out/sil.log"), help="every frame, candump format (default: out/sil.log)")
    ap.add_argument("--plot", type=Path, default=Path("out/sil-trajectory.png"), help="trajectory PNG")
    return ap


def _join_start(argv: list[str]) -> list[str]:
    """``--start -0.1,0,0`` as ``--start=-0.1,0,0``: argparse takes a word that begins with "-"
    and is not one number for an option, and would say --start "expected one argument"."""
    out: list[str] = []
    for word in argv:
        if out and out[-1] == "--start" and word.startswith("-") and "," in word:
            out[-1] = f"--start={word}"
        else:
            out.append(word)
    return out


def main(argv: list[str] | None = None) -> int:
    argv = _join_start(sys.argv[1:] if argv is None else argv)
    if (code := run_command(argv, COMMANDS)) is not None:
        return code
    if argv[:1] and not argv[0].startswith("-"):
        return no_command("snake-sil", argv[0], COMMANDS)
    args = build_parser().parse_args(argv)
    err = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    signal.signal(signal.SIGTERM, _terminate)  # so that every finally (QEMU's teardown) runs
    try:
        code, metrics = run(args, err)
    except KeyboardInterrupt:
        err("snake-sil: interrupted")
        return 130
    if metrics is None:
        return code
    if args.json:
        print(json.dumps(metrics))
    else:
        for k, v in metrics.items():
            print(f"{k:22s} {v}")  # the report on stdout, progress and errors on stderr
    if "error" in metrics:
        err(f"snake-sil: error: {metrics['error']}")
    return code


def _terminate(signum, frame):
    raise KeyboardInterrupt


def _open(args, err):
    """(link, PilTarget or None) for ``--target``."""
    if args.target == "host":
        link = open_link(args.can, args.firmware, log=err)
        if args.pin_cpu is not None:
            try:
                pin_to_cpu(link, args.pin_cpu)
            except (TransportError, OSError):
                link.close()
                raise
        return link, None
    if args.pin_cpu is not None:
        raise TransportError("--pin-cpu applies to the host build (QEMU runs the target)")
    if args.can != "auto":
        raise TransportError("--can does not apply to --target mcu: the image speaks SLCAN on its UART")
    target = pil.PilTarget(args.image, args.board)
    try:
        return target.open(), target
    except BaseException:
        target.cleanup()
        raise


def _episode(args, err, layout, task, link, target, start) -> tuple[dict, int]:
    """Run the episode on the open link: (metrics, exit code)."""
    args.log.parent.mkdir(parents=True, exist_ok=True)
    logger = can.Logger(str(args.log))
    env = SnakeEnv(layout, task, goal_radius="eval", range_noise_mm=args.range_noise_mm,
                   perturbations=perturb.NAMED[args.perturb][1] if args.perturb else None)
    harness = Harness(env, link.bus, link.proc, Faults(args.drop_rate, args.corrupt_rate, args.delay_ms, args.seed, args.delay_rate),
                      args.deadline_ms / 1000, logger,
                      progress=lambda steps, d, coll: err(f"  step {steps}: {d:.2f} m to the goal, collisions so far: {coll}"),
                      channel="slcan0" if target else link.name.split()[-1], goal_vector=task.inputs.set == "nav",
                      cost_unit="instructions" if target else "us")
    err(f"snake-sil: {target.image if target else args.firmware} on {link.name}, arena {layout.name}")
    try:
        metrics, code = harness.run(start_offset=start, seed=args.seed), 0
    except FirmwareLost as e:
        metrics, code = harness.metrics(None), 1
        metrics["error"] = str(e)
    finally:
        logger.stop()
        env.close()
    metrics["trace_xy"] = harness.trace_xy
    return metrics, code


def run(args: argparse.Namespace, err) -> tuple[int, dict | None]:
    """One episode over the bus: (exit code, metrics); metrics is None when nothing ran."""
    for name in ("drop_rate", "corrupt_rate", "delay_rate"):
        if not 0.0 <= getattr(args, name) <= 1.0:
            return fail("snake-sil", f"--{name.replace('_', '-')} must be in [0, 1]"), None
    if args.delay_ms < 0 or args.deadline_ms <= 0 or args.range_noise_mm < 0 or (args.max_steps is not None and args.max_steps < 1):
        return fail("snake-sil", "--delay-ms and --range-noise-mm must be >= 0, --deadline-ms > 0 and --max-steps >= 1"), None
    try:
        start = tuple(float(v) for v in args.start.split(","))
        if len(start) != 3:
            raise ValueError
    except ValueError:
        return fail("snake-sil", f"--start takes DX,DY,DYAW (metres, metres, degrees), not {args.start!r}"), None
    try:
        layout = arena_mod.load_layout(args.arena)
        task = exported_task(args.controller, args.task)
        if args.max_steps is not None:
            task = task.replace(episode={"max_steps": args.max_steps})
        link, target = _open(args, err)
    except (ValueError, OSError, TransportError) as e:
        return fail("snake-sil", e), None
    try:
        metrics, code = _episode(args, err, layout, task, link, target, start)
        if target:
            metrics["pil"] = target.figures(metrics["steps"])
    finally:
        rc = link.close()
        if target:
            target.cleanup()
    metrics["transport"] = link.name
    metrics["firmware_exit_code"] = rc
    metrics["log"] = str(args.log)
    plots.trajectory(layout, {"firmware over CAN": metrics.pop("trace_xy")}, args.plot, title=f"snake-sil in {layout.name}")
    metrics["trajectory_png"] = str(args.plot)
    return code, metrics


if __name__ == "__main__":
    sys.exit(main())
