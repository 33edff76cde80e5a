"""snake-sil: the compiled controller drives the simulated snake over a CAN bus."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import can

from snakeneat.hil_sim.harness import Faults, FirmwareLost, Harness
from snakeneat.hil_sim.transport import TransportError, open_link
from snakeneat.train import arena as arena_mod
from snakeneat.train import config as task_mod
from snakeneat.train import plots
from snakeneat.train.env import SnakeEnv

DEFAULT_FIRMWARE = Path("firmware/build/host/snake_ctrl")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="snake-sil", description=__doc__,
                                 epilog="snake-sil loss-sweep --help: success rate under LiDAR frame loss over seeds")
    ap.add_argument("--can", default="auto", help="auto (vcan0 if it exists, else socketpair), socketpair, or a SocketCAN interface")
    ap.add_argument("--firmware", default=str(DEFAULT_FIRMWARE), help=f"host firmware binary (default: {DEFAULT_FIRMWARE}; make -C firmware)")
    ap.add_argument("--arena", default="paper", help="paper, random:SEED or a layout file")
    ap.add_argument("--task", default="paper", help="task preset or TOML of the simulator side (episode, physics; default: paper)")
    ap.add_argument("--deadline-ms", type=float, default=500.0, help="wait for SERVO_CMD_B at most this long per step (default: 500)")
    ap.add_argument("--drop-rate", type=float, default=0.0, help="fraction of LIDAR_SEG frames dropped (seeded)")
    ap.add_argument("--corrupt-rate", type=float, default=0.0, help="fraction of LIDAR_SEG frames with one bit flipped (seeded)")
    ap.add_argument("--delay-ms", type=float, default=0.0, help="delay before each scan is sent")
    ap.add_argument("--seed", type=int, default=0, help="seed of the fault injection")
    ap.add_argument("--log", type=Path, default=Path("out/sil.log"), help="every frame, candump format (default: out/sil.log)")
    ap.add_argument("--plot", type=Path, default=Path("out/sil-trajectory.png"), help="trajectory PNG")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout, progress on stderr")
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["loss-sweep"]:
        from snakeneat.hil_sim.loss_sweep import main as sweep
        return sweep(argv[1:])
    args = build_parser().parse_args(argv)
    err = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    code, metrics = run(args, err)
    if metrics is None:
        return code
    if args.json:
        print(json.dumps(metrics))
    else:
        for k, v in metrics.items():
            err(f"{k:22s} {v}")
    if "error" in metrics:
        err(f"snake-sil: error: {metrics['error']}")
    return code


def run(args: argparse.Namespace, err) -> tuple[int, dict | None]:
    """One episode over the bus: (exit code, metrics); metrics is None when nothing ran."""
    for name in ("drop_rate", "corrupt_rate"):
        if not 0.0 <= getattr(args, name) <= 1.0:
            err(f"snake-sil: error: --{name.replace('_', '-')} must be in [0, 1]")
            return 2, None
    if args.delay_ms < 0 or args.deadline_ms <= 0:
        err("snake-sil: error: --delay-ms must be >= 0 and --deadline-ms > 0")
        return 2, None
    try:
        layout = arena_mod.load_layout(args.arena)
        task = task_mod.load_task(args.task)
        proc, can_bus, transport = open_link(args.can, args.firmware, log=err)
    except (ValueError, OSError, TransportError) as e:
        err(f"snake-sil: error: {e}")
        return 2, None
    args.log.parent.mkdir(parents=True, exist_ok=True)
    logger = can.Logger(str(args.log))
    env = SnakeEnv(layout, task, goal_radius="eval")
    harness = Harness(env, can_bus, proc, Faults(args.drop_rate, args.corrupt_rate, args.delay_ms, args.seed),
                      args.deadline_ms / 1000, logger,
                      progress=lambda steps, d, coll: err(f"  step {steps}: {d:.2f} m to the goal, {coll} collisions"),
                      channel=transport.split()[-1])
    err(f"snake-sil: {args.firmware} on {transport}, arena {layout.name}")
    code = 0
    try:
        metrics = harness.run()
    except FirmwareLost as e:
        code = 1
        metrics = harness.metrics(None)
        metrics["error"] = str(e)
    finally:
        can_bus.shutdown()
        logger.stop()
        try:
            rc = proc.wait(5)
        except Exception:
            proc.kill()
            rc = proc.wait(5)
        env.close()
    metrics["transport"] = transport
    metrics["firmware_exit_code"] = rc
    metrics["log"] = str(args.log)
    plots.trajectory(layout, {"firmware over CAN": harness.trace_xy}, args.plot, title=f"snake-sil in {layout.name}")
    metrics["trajectory_png"] = str(args.plot)
    return code, metrics


if __name__ == "__main__":
    sys.exit(main())
