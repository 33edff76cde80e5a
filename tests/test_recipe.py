"""snake-train run: a recipe runs end to end, chooses for itself, resumes to the same bits,
and a bad recipe gets one line naming the file and the key."""

import json
import subprocess
from pathlib import Path

import pytest

from conftest import BIN, ROOT, run_cli, terminate_when
from snakeneat.train import options, protocol, recipe
from snakeneat.train.neat_setup import CONFIGS_DIR

SHORT_TASK = """
extends = "nav-near"

[episode]
max_steps = 40
"""


def short_recipe(d, generations=(2, 2)):
    """Two tiny NEAT stages, a selection over both generation bests and the champion, the store."""
    ini = (CONFIGS_DIR / "nav.ini").read_text()
    ini = "\n".join("pop_size = 6" if line.replace(" ", "").startswith("pop_size=") else line for line in ini.splitlines())
    (d / "neat.ini").write_text(ini + "\n")
    (d / "task.toml").write_text(SHORT_TASK)
    text = f"""
description = "a test pipeline"
[defaults]
task = "{d / 'task.toml'}"
config = "{d / 'neat.ini'}"
score = "goal"
starts = 2
every_start = true
resample_starts = "all"
accumulate = true

[[stage]]
name = "one"
generations = {generations[0]}
seed = 3

[[stage]]
name = "two"
init_from = "pick"
generations = {generations[1]}
episode_offset = 100
seed = 4

[[selection]]
name = "pick"
from = "one"
generations = [0, -1]
champion = true
starts = 1
layouts = 1
rank = ["reached", "clean", "steps"]

[store]
from = "two"
task = "nav-brisk"
"""
    (d / "r.toml").write_text(text)
    return d / "r.toml"


def outcome(out):
    """What a run decided, without its wall times."""
    record = json.loads((out / "run.json").read_text())
    stats = {name: [line.split(",")[:10] for line in (out / name / "statistics.csv").read_text().splitlines()]
             for name in ("one", "two")}
    picked = json.loads((out / "pick" / "pick.json").read_text())["ranking"]
    return (stats, [(r["candidate"].replace(str(out), "OUT"), r["reached"], r["steps_mean"]) for r in picked],
            record["control_steps"],
            (out / "model" / "best.pkl").read_bytes(), (out / "model" / "best.json").read_bytes())


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    d = tmp_path_factory.mktemp("recipe")
    r = run_cli("snake-train", "run", str(short_recipe(d)), "--out", str(d / "out"), "--workers", "2")
    assert r.returncode == 0, r.stderr
    return d, d / "out", r


@pytest.mark.slow
def test_a_recipe_runs_end_to_end_and_records_itself(uninterrupted):
    d, out, r = uninterrupted
    record = json.loads((out / "run.json").read_text())
    assert record["recipe"]["text"] == (d / "r.toml").read_text()
    assert len(record["recipe"]["sha256"]) == 64
    steps = record["steps"]
    assert list(steps) == ["one", "pick", "two"]  # two starts from pick's winner, so pick runs first
    assert all(s["status"] == "done" for s in steps.values())
    assert steps["one"]["options"]["starts"] == 2 and steps["one"]["options"]["collision_penalty"] == 0.1
    # the selection's winner is what stage two started from, and the store took stage two's champion
    two_run = json.loads((out / "two" / "run.json").read_text())
    assert two_run["init_from"]["path"] == steps["pick"]["winner"].partition("@")[0]
    assert two_run["recipe"]["stage"] == "two" and two_run["options"]["episode_offset"] == 100
    assert record["control_steps"] == sum(s["control_steps"] for s in steps.values()) > 0
    # the candidates: the distinct bests of generations 0-1, latest first, and the champion unless it is one of them
    cands = steps["pick"]["candidates"]
    assert cands[0].endswith("generations/0001.json") and len(set(cands)) == len(cands)
    genes = [recipe._genome_text(Path(c)) for c in cands]
    assert len(set(genes)) == len(genes)  # the same genes count once, whatever fitness a file records
    stored = json.loads((out / "model" / "best.json").read_text())
    assert stored["task"]["gait"]["alpha_rad"] == 0.45  # nav-brisk, the store's task
    assert "snake-train run: done" in r.stderr
    assert f"  judge it:  snake-eval protocol {out}/model/best.pkl" in r.stderr.splitlines()  # what to do next


@pytest.mark.slow
def test_a_finished_run_is_not_overwritten_and_resume_is_a_no_op(uninterrupted):
    d, out, _ = uninterrupted
    before = outcome(out)
    again = run_cli("snake-train", "run", str(d / "r.toml"), "--out", str(out), "--workers", "1")
    assert again.returncode == 2 and "--resume" in again.stderr
    resumed = run_cli("snake-train", "run", str(d / "r.toml"), "--out", str(out), "--workers", "1", "--resume")
    assert resumed.returncode == 0, resumed.stderr
    assert "done already" in resumed.stderr and outcome(out) == before


@pytest.mark.slow
@pytest.mark.parametrize("cut_when", ["inside a stage", "between stages"])
def test_killed_and_resumed_equals_uninterrupted(uninterrupted, tmp_path, cut_when):
    d, full, _ = uninterrupted
    out = tmp_path / "cut"
    cmd = [str(BIN / "snake-train"), "run", str(d / "r.toml"), "--out", str(out), "--workers", "1"]
    marker = out / "one" / "generations" / "0000.json" if cut_when == "inside a stage" else out / "pick" / "pick.json"
    code, err = terminate_when(cmd, marker.exists)
    assert code == 130, err
    assert "--resume" in err
    r = subprocess.run(cmd + ["--resume"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert outcome(out) == outcome(full)


@pytest.mark.slow
def test_an_adapted_recipe_reuses_the_steps_it_shares(uninterrupted, tmp_path):
    """Only the selection changes (it ranks on a stress condition too): stage one is copied
    from the first run, the selection and the stage that starts from its winner run again."""
    d, first, _ = uninterrupted
    text = (d / "r.toml").read_text().replace('rank = ["reached", "clean", "steps"]',
                                              'rank = ["reached", "clean", "steps"]\nconditions = ["nominal", "combined"]')
    path = tmp_path / "adapted.toml"
    path.write_text(text)
    out = tmp_path / "out"
    r = run_cli("snake-train", "run", str(path), "--out", str(out), "--workers", "1", "--reuse", str(first))
    assert r.returncode == 0, r.stderr
    assert "one: the same step as in" in r.stderr and "snake-train run: pick (selection)" in r.stderr
    assert "snake-train run: two (stage)" in r.stderr
    mine, theirs = (json.loads((o / "run.json").read_text())["steps"] for o in (out, first))
    assert mine["one"]["reused_from"]["run"] == str(first) and "reused_from" not in mine["pick"]
    assert mine["one"]["control_steps"] == theirs["one"]["control_steps"]  # the cost from nothing counts
    assert mine["one"]["out"] == str(out / "one")
    assert (out / "one" / "statistics.csv").read_bytes() == (first / "one" / "statistics.csv").read_bytes()
    # the selection ran on the nominal and combined conditions of the selection seeds, one start each
    episodes = json.loads((out / "pick" / "pick.json").read_text())["episodes"]
    assert {protocol.ALL_CONDITIONS[e["condition"]].name for e in episodes} == {"nominal", "combined"}
    assert all(c.startswith(str(out)) for c in mine["pick"]["candidates"])
    bad = run_cli("snake-train", "run", str(path), "--out", str(tmp_path / "o2"), "--reuse", str(tmp_path))
    assert bad.returncode == 2 and "--reuse" in bad.stderr and "not a recipe run" in bad.stderr


BAD = [
    ('[[stage]]\nname = "a"\ngenerations = 1\nstartz = 3\n[store]\nfrom = "a"\n', "stage 'a': unknown key 'startz'"),
    ('[[stage]]\nname = "a"\ninit_from = "nothing"\n[store]\nfrom = "a"\n', "init_from 'nothing' names no stage"),
    ('[[stage]]\nname = "a"\ngenerations = 3\n[[selection]]\nname = "p"\nfrom = "a"\ngenerations = [5, 9]\n'
     '[store]\nfrom = "p"\n', "selection 'p': no candidates"),
    ('[[stage]]\nname = "a"\nconfig = "no-such.ini"\n[store]\nfrom = "a"\n', "config 'no-such.ini': no such file"),
    ('[[stage]]\nname = "a"\nsigma = 0.3\n[store]\nfrom = "a"\n', "unknown key 'sigma' (a cma option, not neat)"),
    ('[[stage]]\nname = "a"\n[store]\nfrom = "b"\n', "store: from 'b' names no stage"),
    ('[[stage]]\nname = "a"\nscore = "speed"\n[store]\nfrom = "a"\n', "score = 'speed' is not one of"),
    ('[[stage]]\nname = "a"\n[[selection]]\nname = "p"\nfrom = "a"\nchampion = true\nrank = ["luck"]\n'
     '[store]\nfrom = "p"\n', "rank ['luck'] must name some of"),
    ('[[stage]]\nname = "a"\n[[selection]]\nname = "p"\nfrom = "a"\nchampion = true\nconditions = ["storm"]\n'
     '[store]\nfrom = "p"\n', "conditions ['storm'] must name some of the protocol's"),
    ('title = 1\n', "unknown key 'title'"),
]


@pytest.mark.parametrize("text, message", BAD)
def test_a_bad_recipe_gets_one_line_naming_file_and_key(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    r = run_cli("snake-train", "run", str(path), "--out", str(tmp_path / "out"))
    assert r.returncode == 2
    lines = r.stderr.splitlines()  # one line: not even pybullet's banner (train/sim/bullet.py)
    assert len(lines) == 1 and str(path) in lines[0] and message in lines[0], r.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("name", sorted(p.stem for p in (ROOT / "recipes").glob("*.toml")))
def test_the_shipped_recipes_load(name):
    r = recipe.load(ROOT / "recipes" / f"{name}.toml")
    assert r.steps() and r.store_from


def test_the_contact_recipe_is_the_robust_ppo_recipe_at_a_higher_collision_penalty():
    robust, contact = (recipe.load(ROOT / "recipes" / f"{n}.toml") for n in ("ppo-robust", "ppo-robust-contact"))
    (a,), (b,) = robust.stages, contact.stages
    assert a.opts["collision_penalty"] == 0.1 and b.opts["collision_penalty"] == 0.3
    assert {**a.opts, "collision_penalty": 0.3} == b.opts and robust.selections == contact.selections


def test_the_robust_recipe_shares_the_nav_recipes_first_stages():
    nav, robust = (recipe.load(ROOT / "recipes" / f"{n}.toml") for n in ("nav", "nav-robust"))
    assert robust.stages[:2] == nav.stages[:2]  # so --reuse takes them from a nav run
    assert robust.stages[2].opts["randomise"] == "combined" and robust.stages[2].opts["init_from"] == "stage2"


def test_the_options_page_is_the_table():
    page = (ROOT / "docs" / "training-options.md").read_text()
    assert options.table_markdown() in page


def test_flags_and_recipe_keys_mean_the_same(tmp_path):
    """A stage's options and the same options given as flags resolve to the same values."""
    opts = options.resolve({"starts": 3, "jitter": [0.1, 10], "resample_starts": "all", "accumulate": True},
                           options.NEAT, "test")
    import argparse
    ap = argparse.ArgumentParser()
    options.add_flags(ap, options.NEAT)
    args = ap.parse_args(options.flags(opts, options.NEAT))
    assert options.from_args(args, options.NEAT) == opts


def test_a_cma_stage_runs_in_a_recipe_on_the_same_options(tmp_path):
    """learner = "cma": CMA-ES takes the table's options under the same names; the store
    takes its distribution mean."""
    short_recipe(tmp_path)  # the short task and config
    (tmp_path / "c.toml").write_text(f"""
[[stage]]
name = "linear"
learner = "cma"
task = "{tmp_path / 'task.toml'}"
config = "{CONFIGS_DIR / 'nav.ini'}"
generations = 2
pop_size = 4
starts = 1
score = "clean"
seed = 5

[store]
from = "linear"
""")
    r = run_cli("snake-train", "run", str(tmp_path / "c.toml"), "--out", str(tmp_path / "out"), "--workers", "1")
    assert r.returncode == 0, r.stderr
    stage = json.loads((tmp_path / "out" / "linear" / "run.json").read_text())
    assert stage["learner"] == "cma-es" and stage["options"]["pop_size"] == 4 and stage["generations_run"] == 2
    assert stage["control_steps"] == 2 * 4 * 40  # no genome reaches the goal in 40 steps
    assert (tmp_path / "out" / "model" / "best.json").read_bytes() == (tmp_path / "out" / "linear" / "best.json").read_bytes()


def test_a_ppo_stage_counts_its_checkpoints_as_generations(tmp_path):
    """learner = "ppo": the stage's options are PPO's, and a selection over its last
    generations ranks its last checkpoints (control_steps / checkpoint_steps, whole rollouts)."""
    path = tmp_path / "ppo.toml"
    path.write_text('[[stage]]\nname = "p"\nlearner = "ppo"\ntask = "nav-brisk"\nscore = "goal"\n'
                    'control_steps = 10000\ncheckpoint_steps = 4096\nn_envs = 2\nn_steps = 1024\n'
                    '[[selection]]\nname = "pick"\nfrom = "p"\ngenerations = [-2, -1]\n[store]\nfrom = "pick"\n')
    r = recipe.load(path)
    assert r.stages[0].learner == "ppo" and r.stages[0].opts["control_steps"] == 10000
    assert recipe.generations_of(r.stages[0]) == 3  # 4,096 a checkpoint: 4,096, 8,192, then the last 1,808
    path.write_text('[[stage]]\nname = "p"\nlearner = "ppo"\ngenerations = 5\n[store]\nfrom = "p"\n')
    with pytest.raises(ValueError, match="unknown key 'generations' \\(a neat option, not ppo\\)"):
        recipe.load(path)
