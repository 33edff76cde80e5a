"""The task config's input sets and output handling: defaults for stored tasks, one-line errors."""

import pytest

from snakeneat import task as task_mod


def test_nav_preset_and_stored_paper_tasks():
    nav = task_mod.load_preset("nav")
    assert (nav.inputs.set, nav.inputs.sectors, nav.num_inputs) == ("nav", 24, 27)
    assert nav.mapping.phi0_slew == 0.3 and nav.mapping.tau == 1.0 and nav.head_angle.max_deg == 180.0
    paper = task_mod.load_preset("paper")
    assert paper.num_inputs == 120 and paper.mapping.phi0_slew == 0.0
    stored = paper.to_dict()  # a task stored before [inputs] and phi0_slew existed
    del stored["inputs"]
    del stored["mapping"]["phi0_slew"]
    assert task_mod.from_dict(stored, "old best.pkl") == paper
    near = task_mod.load_preset("nav-near")  # nav with the sectors' proximity over 1.5 m
    assert near.inputs.sector_range_mm == 1500 and near.replace(inputs={"sector_range_m": 5.0}) == nav
    narrow = task_mod.load_preset("nav-narrow")  # nav-near with a smaller serpenoid amplitude
    assert narrow == near.replace(gait={"alpha_rad": 0.45})
    gentle = task_mod.load_preset("nav-gentle")  # nav-narrow with gentler steering
    assert gentle == narrow.replace(gait={"offset_scale": 0.2})
    brisk = task_mod.load_preset("nav-brisk")  # nav-gentle with omega from 1.1 rad/s instead of 0.5
    assert brisk == gentle.replace(mapping={"a": 1.1})
    stored = nav.to_dict()  # a nav task stored before sector_range_m existed: the LiDAR's range
    del stored["inputs"]["sector_range_m"]
    assert task_mod.from_dict(stored, "old best.pkl").inputs.sector_range_mm == nav.lidar.max_range_mm == 5000


@pytest.mark.parametrize("text,message", [
    ('[gait]\nalpha_rad = 0.0\n', "gait alpha_rad must be in (0, 0.7854]"),
    ('[gait]\nalpha_rad = 0.9\n', "gait alpha_rad must be in (0, 0.7854]"),
    ('[gait]\noffset_joints = "tail"\n', "gait offset_joints must be 'head', 'all' or 'travel'"),
    ('[inputs]\nset = "vision"\n', "inputs set must be one of paper, nav"),
    ('[inputs]\nset = "nav"\nsectors = 7\n', "sectors must divide the 120 used rays"),
    ('[mapping]\nphi0_slew = -0.1\n', "phi0_slew must be 0 (off) or positive"),
    ('[mapping]\na = -0.5\n', "mapping a and b must be 0 or more"),
    ('[mapping]\nb = 80.0\n', "mapping a + b must keep omega x control_period_s below 2 pi"),
    ('[inputs]\ngoal_range_m = 0.0\n', "goal_range_m must be in (0, 65.534]"),
    ('[inputs]\nsectorz = 24\n', "unknown key 'sectorz' in [inputs]"),
    ('[inputs]\nsector_range_m = 6.0\n', "sector_range_m must be in (0, 5] (the LiDAR's max_range_m)"),
    ('[inputs]\nsector_range_m = 0.0\n', "sector_range_m must be in (0, 5]"),
])
def test_bad_input_set_values_are_one_line_errors(tmp_path, text, message):
    path = tmp_path / "task.toml"
    path.write_text(text)
    with pytest.raises(task_mod.ConfigError) as e:
        task_mod.load_task(str(path))
    assert message in str(e.value) and "\n" not in str(e.value)


def test_a_task_file_extends_a_preset(tmp_path, monkeypatch):
    """``extends = "NAME"``: a file states only what it changes from that preset; a bad name,
    a non-string and presets that extend each other in a cycle are one-line errors."""
    path = tmp_path / "task.toml"
    path.write_text('extends = "nav-near"\n[gait]\nalpha_rad = 0.5\n')
    assert task_mod.load_task(str(path)) == task_mod.load_preset("nav-near").replace(gait={"alpha_rad": 0.5})
    for text, message in (('extends = "nav-far"\n', "unknown task preset 'nav-far'"),
                          ('extends = 3\n', "extends must be a preset name, not 3")):
        path.write_text(text)
        with pytest.raises(task_mod.ConfigError) as e:
            task_mod.load_task(str(path))
        assert message in str(e.value) and "\n" not in str(e.value)
    presets = tmp_path / "presets"
    presets.mkdir()
    (presets / "a.toml").write_text('extends = "b"\n')
    (presets / "b.toml").write_text('extends = "a"\n')
    monkeypatch.setattr(task_mod, "PRESETS_DIR", presets)
    with pytest.raises(task_mod.ConfigError, match="extend each other in a cycle: a -> b -> a"):
        task_mod.load_preset("a")
