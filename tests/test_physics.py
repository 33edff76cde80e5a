"""Physics sanity of the snake on open ground: head first, speed monotone, turning sign, limits."""

import math

import numpy as np
import pytest

from snakeneat import contract
from snakeneat.bench.sim import gait_measure
from snakeneat.train.sim.gait import Serpenoid
from snakeneat.train.sim.world import World


def drive(layout, task, omega, phi0, steps):
    world = World(layout, task)
    gait = Serpenoid(task.gait, world.robot.num_joints, task.physics.control_period_s)
    start = world._state(frozenset())
    angles = []
    for _ in range(steps):
        state = world.apply_servo_counts(contract.servo_counts(gait.step(omega, phi0)))
        angles.append(world.joint_states()[0])
    world.close()
    return start, state, np.array(angles)


def test_moves_head_first(open_ground, task):
    start, end, _ = drive(open_ground, task, 2.0, 0.0, 240)
    # the start faces +y; the centroid must have advanced towards where the head pointed
    advance = end.centroid_xy[1] - start.centroid_xy[1]
    assert advance > 2.0, f"centroid advanced only {advance:.2f} m in 20 s"


def test_tail_first_with_the_other_wave_direction(open_ground, task):
    flipped = task.replace(gait={"delta_rad": -task.gait.delta_rad})
    start, end, _ = drive(open_ground, flipped, 2.0, 0.0, 240)
    assert end.centroid_xy[1] - start.centroid_xy[1] < -1.0


def test_speed_rises_with_omega(task):
    speeds = [gait_measure(task, omega, 0.0)[0] for omega in (0.5, 1.0, 1.5, 2.0, 2.5)]
    assert all(b > a for a, b in zip(speeds, speeds[1:])), speeds
    assert speeds[-1] > 0.2


@pytest.mark.parametrize("placement,phi0", [("all", 0.3), ("head", 1.0), ("travel", 0.3)])
def test_positive_offset_turns_clockwise(task, placement, phi0):
    t = task.replace(gait={"offset_joints": placement})
    right = gait_measure(t, 2.0, phi0)[1]
    left = gait_measure(t, 2.0, -phi0)[1]
    assert right < 0 < left, (placement, right, left)
    if placement == "all":
        assert min(-right, left) > 30.0  # deg/s: the strong steering of the serpenoid literature


def test_joint_limits_hold(open_ground, task):
    """Commands are clipped to 45 degrees; the joint-limit constraint is soft in PyBullet and
    the body's friction drags a joint at most a few degrees past it (measured: 3.6)."""
    t = task.replace(gait={"offset_joints": "all"})
    _, _, angles = drive(open_ground, t, 2.5, 1.0, 120)  # alpha + phi0 far beyond 45 degrees
    assert np.abs(angles).max() <= contract.JOINT_LIMIT_RAD + math.radians(5.0)
    assert np.abs(angles).max() > contract.JOINT_LIMIT_RAD - math.radians(2.0)  # it did reach the limit


def test_close_interrupted_in_the_disconnect_does_not_fail_again(open_ground, task, monkeypatch):
    """A SIGTERM during PyBullet's disconnect surfaces just after it, as KeyboardInterrupt
    (SignalsAsInterrupt); the cleanup that follows closes the same World again. That second
    close must neither raise ("Not connected to physics server") nor disconnect a client
    PyBullet has since handed to another World (CI met this in tests/test_ppo.py)."""
    import pybullet

    world = World(open_ground, task)
    real = pybullet.disconnect

    def interrupted(*args, **kwargs):
        real(*args, **kwargs)
        raise KeyboardInterrupt

    monkeypatch.setattr(pybullet, "disconnect", interrupted)
    with pytest.raises(KeyboardInterrupt):
        world.close()
    monkeypatch.setattr(pybullet, "disconnect", real)
    other = World(open_ground, task)  # may be given the client number just freed
    world.close()
    assert pybullet.isConnected(physicsClientId=other.client)
    other.close()
