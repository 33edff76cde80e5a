"""Layout files, the paper layout's design rules, the random generator and the planner."""

import dataclasses
import json

import pytest

from snakeneat.train.sim import arena
from snakeneat.train.sim.arena import LayoutError


def test_paper_layout_forces_turning(paper):
    assert len(paper.cylinders) == 28
    assert not arena.straight_line_free(paper)
    length = arena.check_passable(paper)
    assert length is not None and length > 16.0  # the planned path weaves: longer than the 16 m line


@pytest.mark.parametrize("seed", range(1, 21))
def test_random_layouts_are_passable_and_blocked(seed, paper):
    layout = arena.load_layout(f"random:{seed}")
    assert arena.check_passable(layout) is not None
    assert not arena.straight_line_free(layout)
    assert 0.7 * len(paper.cylinders) <= len(layout.cylinders) <= 1.3 * len(paper.cylinders)
    assert layout == arena.load_layout(f"random:{seed}")


def test_unreachable_goal_is_detected(paper):
    wall = tuple((x * 0.45 - 0.5, 8.0) for x in range(10))  # a row of cylinders with no gap
    blocked = dataclasses.replace(paper, cylinders=paper.cylinders + wall)
    assert arena.check_passable(blocked) is None


def test_user_file_round_trip(tmp_path, paper):
    f = tmp_path / "mine.json"
    f.write_text(json.dumps(paper.to_dict()))
    assert dataclasses.replace(arena.load_layout(str(f)), name="paper") == paper


@pytest.mark.parametrize("text,message", [
    ('name = "x"\nstart = [1, 2]', "missing key"),
    ("[[[", "not valid TOML"),
    (None, "unknown key 'colour'"),
    (None, "must be two numbers"),
    (None, "outside the corridor"),
])
def test_bad_files_give_one_line_errors(tmp_path, paper, text, message):
    f = tmp_path / "bad.toml"
    d = paper.to_dict()
    if message.startswith("unknown key"):
        d["colour"] = "red"
    elif message.startswith("must be two"):
        d["goal"] = [1.0, 2.0, 3.0]
    elif message.startswith("outside"):
        d["goal"] = [9.0, 16.5]
    if text is None:
        f = tmp_path / "bad.json"
        text = json.dumps(d)
    f.write_text(text)
    with pytest.raises(LayoutError) as e:
        arena.load_layout(str(f))
    assert message in str(e.value) and "\n" not in str(e.value)


def test_unknown_names():
    with pytest.raises(LayoutError, match="no such layout"):
        arena.load_layout("nowhere")
    with pytest.raises(LayoutError, match="integer SEED"):
        arena.load_layout("random:x")
    assert len(arena.parse_arena_list("paper,random:3-5")) == 4
