"""Collision events: a brush of the undulating body past a cylinder counts once, a crash counts."""

import dataclasses

import numpy as np

from snakeneat import contract
from snakeneat.train.sim.collisions import CollisionCounter
from snakeneat.train.sim.gait import Serpenoid
from snakeneat.train.sim.world import World


def test_counter_merges_touches_closer_than_separation():
    c = CollisionCounter(separation_s=1.0)
    dt = 1 / 12
    pattern = [1, 1, 0, 1, 0, 0, 1] + [0] * 14 + [1, 0, 1]  # one brush, 14 steps clear, another
    events = [c.update((k + 1) * dt, {("cylinder", 3)} if hit else set(), k * dt) for k, hit in enumerate(pattern)]
    assert c.count == 2
    assert events[0] == [("cylinder", 3)] and events[21] == [("cylinder", 3)] and sum(map(len, events)) == 2


def test_counter_keeps_obstacles_apart():
    c = CollisionCounter(separation_s=1.0)
    c.update(0.1, {("cylinder", 1), ("wall", 0)}, 0.0)
    c.update(0.2, {("cylinder", 2), ("wall", 0)}, 0.1)
    assert c.count == 3


def _drive(layout, task, steps=100):
    world = World(layout, task)
    gait = Serpenoid(task.gait, world.robot.num_joints, task.physics.control_period_s)
    counter = CollisionCounter(task.collision.separation_s)
    frames, onsets, prev, t_prev, links, heads, began = 0, 0, False, 0.0, [], [], []
    for _ in range(steps):
        state = world.apply_servo_counts(contract.servo_counts(gait.step(2.5, 0.0)))
        links.append(state.link_xy)
        heads.append(state.head_xy)
        touch = ("cylinder", 0) in state.touched
        frames += touch
        onsets += touch and not prev
        prev = touch
        began += [state.touched_by[key] for key in counter.update(world.t_s, state.touched, t_prev)]
        t_prev = world.t_s
    world.close()
    _drive.began = began  # the segment that began each event (0 = head)
    return frames, onsets, counter.count, np.array(links), np.array(heads)


def test_scripted_brush_counts_once(paper, task):
    empty = dataclasses.replace(paper, cylinders=())
    *_, links, _ = _drive(empty, task)
    pts = links[30:70].reshape(-1, 2)
    y_mid = pts[:, 1].mean()
    x_max = pts[np.abs(pts[:, 1] - y_mid) < 0.3][:, 0].max()
    # a cylinder whose surface reaches 4.5 cm into the band the body sweeps on its right
    brush = dataclasses.replace(paper, cylinders=((x_max + 0.025 + 0.25 - 0.07, y_mid),))
    frames, onsets, events, *_ = _drive(brush, task)
    assert frames >= 5 and onsets >= 2, (frames, onsets)  # the body touches, leaves, touches again
    assert events == 1
    assert _drive.began[0] in range(contract.NUM_JOINTS + 1)  # a segment of the body: 0 (head) to 8 (tail)


def test_scripted_crash_counts(paper, task):
    empty = dataclasses.replace(paper, cylinders=())
    *_, heads = _drive(empty, task, steps=80)
    # a cylinder centred on where the head will be at step 60: the snake runs into it
    x, y = heads[60]
    crash = dataclasses.replace(paper, cylinders=((float(x), float(y) + 0.1),))
    frames, _onsets, events, *_ = _drive(crash, task, steps=100)
    assert frames >= 3
    assert 1 <= events <= 2
    assert _drive.began[0] == 0  # the head ran into it
