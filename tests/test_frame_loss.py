"""The simulator's frame loss (train/sim/frame_loss.py) is the bus's: the twin behind FrameLoss
gives the firmware's episode over CAN to the bit, with the same fault counts."""

import json

import numpy as np
import pytest

from conftest import ROOT, builds_in_firmware_tree, run_cli
from firmware_harness import build
from snakeneat import task as config
from snakeneat.export.twin_loader import TwinController, twin_task
from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.episode import run_episode
from snakeneat.train.sim.frame_loss import FrameLoss, SegmentFill

pytestmark = [pytest.mark.slow, builds_in_firmware_tree]  # over a few seconds: not in the fast tier (-m 'not slow')

TWIN = ROOT / "firmware" / "generated" / "controller_twin.py"


@pytest.mark.parametrize("drop,seed,start", [(0.05, 11, (0.01, -0.015, 1.5)), (0.2, 4, (-0.02, 0.01, -2.0))])
def test_frame_loss_equals_the_firmware_over_the_bus(tmp_path, drop, seed, start):
    sil = run_cli("snake-sil", "--can", "socketpair", "--firmware", build("host"), "--drop-rate", str(drop),
                  "--seed", str(seed), "--start=" + ",".join(map(str, start)), "--json",
                  "--log", str(tmp_path / "l.log"), "--plot", str(tmp_path / "l.png"))
    assert sil.returncode == 0, sil.stderr
    a = json.loads(sil.stdout)
    twin = TwinController(TWIN)
    env = SnakeEnv("paper", config.from_dict(twin_task(twin.module), "twin"), goal_radius="eval")
    lossy = FrameLoss(twin, drop, seed)
    m, _ = run_episode(env, lossy, seed=seed, start_offset=start)
    env.close()
    for key in ("steps", "collisions", "reached_goal", "final_head_pose"):
        assert m[key] == a[key], key
    fw = a["faults_firmware"]
    assert lossy.fill.scans_with_drops == a["faults_harness"]["scans_with_drops"] == fw["scan_faults"] > 0
    assert (lossy.fill.holds, lossy.fill.safe_stops) == (fw["holds"], fw["safe_stops"])


def test_fill_rule_holds_then_stops_then_recovers():
    fill = SegmentFill(0.0, 0)
    scan = np.arange(120, dtype=np.uint16)
    assert fill.receive(scan)[0] == "compute"
    fill.drop_rate = 1.0  # everything lost from here on
    assert [fill.receive(scan)[0] for _ in range(4)] == ["compute", "compute", "hold", "stop"]
    fill.drop_rate = 0.0
    what, ranges = fill.receive(scan + 1)
    assert what == "compute" and list(ranges) == list(scan + 1)
    with pytest.raises(ValueError):
        SegmentFill(1.5, 0)
