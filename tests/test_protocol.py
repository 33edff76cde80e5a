"""The evaluation protocol: seed ranges apart from training and selection, Wilson intervals
on known counts, the same results in any number of workers, the command as a user runs it."""

import json
from pathlib import Path

import pytest

from conftest import run_cli
from snakeneat.train import protocol, seeds
from snakeneat.train.evaluate import start_offsets
from snakeneat.train.sim.arena import load_layout


def test_seed_ranges_are_disjoint():
    seeds.check_disjoint()
    report = protocol.plan(2, 200, 50, "report")
    select = protocol.plan(2, 200, 50, "select")
    assert {e.seed for e in report} <= set(seeds.REPORT_EPISODES)
    assert {e.seed for e in select} <= set(seeds.SELECT_EPISODES)
    assert not {e.seed for e in report} & {e.seed for e in select}
    assert len({(e.controller, e.seed) for e in report}) == len(report)  # no episode twice
    report_layouts = {e.arena for e in report if e.arena != "paper"}
    assert report_layouts == {f"random:{k}" for k in range(1, 51)}
    assert not report_layouts & {e.arena for e in select}
    # training: episodes keyed by the generation, layouts from random:100000 up
    train = {seeds.train_episode(g, li, i) for g in range(1000) for li in range(4) for i in range(12)}
    assert not train & set(seeds.REPORT_EPISODES) and not train & set(seeds.SELECT_EPISODES)
    assert min(seeds.train_layouts(0, 10)) > max(seeds.SELECT_LAYOUTS)
    assert start_offsets(3, 5, nominal=False) != start_offsets(3, 6, nominal=False)


def test_skip_gives_a_second_look_only_new_episodes():
    """``snake-train pick --skip 20 --starts 40 --layouts 20`` meets none of the episodes of a
    pick with the default 20 starts and 10 layouts, and its episodes are those of a longer pick."""
    first = protocol.plan(1, 20, 10, "select")
    second = protocol.plan(1, 40, 20, "select", skip=20)
    longer = protocol.plan(1, 60, 40, "select")
    assert not {(e.seed, e.arena) for e in first} & {(e.seed, e.arena) for e in second}
    assert not {e.arena for e in first if e.arena != "paper"} & {e.arena for e in second}
    assert {(e.seed, e.arena) for e in second} == {(e.seed, e.arena) for e in longer if e.index >= 20}
    with pytest.raises(ValueError, match="at most"):
        protocol.plan(1, 1, 10, "report", skip=45)
    with pytest.raises(ValueError, match="0 or more"):
        protocol.plan(1, 1, 1, "select", skip=-1)


@pytest.mark.parametrize("k,n,lo,hi", [(0, 10, 0.0, 0.2775), (5, 10, 0.2366, 0.7634), (10, 10, 0.7225, 1.0),
                                        (24, 100, 0.1669, 0.3323), (99, 100, 0.9455, 0.9982)])
def test_wilson_interval_on_known_counts(k, n, lo, hi):
    got = protocol.wilson(k, n)
    assert got == pytest.approx((lo, hi), abs=5e-4)


@pytest.mark.slow
def test_parallel_equals_serial():
    specs = ["straight", "gap"]
    serial = protocol.run(specs, starts=1, layouts=1, workers=1)
    parallel = protocol.run(specs, starts=1, layouts=1, workers=2)
    assert serial == parallel
    assert len(serial) == 2 * (5 * 1 + 1)
    rows = protocol.summarise(serial, specs)
    assert {r["condition"] for r in rows} == {c.name for c in protocol.CONDITIONS}
    for r in rows:
        assert r["success"] + r["collision_failures"] + r["timeouts"] == r["episodes"]
        # every collision event is put down to the head, the tail or a segment between
        runs = [e for e in serial if e["controller"] == specs.index(r["controller"])
                and protocol.CONDITIONS[e["condition"]].name == r["condition"]]
        assert sum(r["collisions_begin"].values()) == sum(e["collisions"] for e in runs)
        # ... and to the obstacle it hit, counted per obstacle where every run has the same ones
        if r["condition"] == "layouts":
            assert r["obstacles_hit"] is None
        else:
            assert sum(r["obstacles_hit"].values()) == sum(e["collisions"] for e in runs)
            assert list(r["obstacles_hit"].values()) == sorted(r["obstacles_hit"].values(), reverse=True)
    straight = [r for r in rows if r["controller"] == "straight"]
    assert sum(r["collisions_begin"]["head"] for r in straight) > 0  # it drives into the first row
    hit = protocol.paper_obstacles_hit(rows, "straight")
    assert sum(hit.values()) == pytest.approx(sum(r["collisions_mean_all"] * r["episodes"] for r in straight
                                                  if r["obstacles_hit"] is not None))
    for key in hit:  # real obstacles of paper
        kind, index = key.split()
        assert kind in ("cylinder", "wall") and (kind != "cylinder" or int(index) < len(load_layout("paper").cylinders))


def test_body_parts():
    assert protocol.body_parts([0, 0, 3, 8, 8, 8]) == {"head": 2, "body": 1, "tail": 3}


def test_representative_runs_are_the_median_success_and_a_typical_failure():
    rs = [{"controller": 0, "condition": 0, "reached_goal": ok, "failure": f, "steps": s, "seed": k}
          for k, (ok, f, s) in enumerate([(True, None, 900), (True, None, 1000), (True, None, 1100),
                                           (False, "collisions", 400), (False, "collisions", 600),
                                           (False, "timeout", 2000)])]
    picks = protocol.representative(rs, 0)
    assert picks["median success"]["steps"] == 1000
    assert picks["typical failure (collisions)"]["steps"] == 400


@pytest.mark.slow
def test_protocol_command(tmp_path):
    r = run_cli("snake-eval", "protocol", "straight", "--starts", "1", "--layouts", "1", "--workers", "1",
                "--seeds", "select", "--out", str(tmp_path), "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["seeds"] == "select" and len(doc["rows"]) == len(protocol.CONDITIONS)
    assert "| straight | nominal" in (tmp_path / "protocol.md").read_text()
    assert (tmp_path / "protocol.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "collisions.png").read_bytes()[:4] == b"\x89PNG"
    assert "| straight | " in (tmp_path / "protocol.md").read_text().split("Where the collisions")[1]
    assert len(json.loads((tmp_path / "protocol.json").read_text())["episodes"]) == 6
    assert "snake-eval protocol: 1 controller(s), 6 episodes on 1 worker(s), select seeds" in r.stderr


@pytest.mark.parametrize("args,message", [(["nosuch.pkl"], "no such file"), (["straight", "--starts", "0"], "at least 1"),
                                          (["straight", "--layouts", "51"], "at most 50")])
def test_protocol_bad_input(args, message):
    r = run_cli("snake-eval", "protocol", *args)
    assert r.returncode == 2
    [line] = r.stderr.strip().splitlines()  # the error alone: nothing is announced before the input is read
    assert line.startswith("snake-eval protocol: error: ") and message in line


def test_main_job_runs_the_shipped_controllers_median_successful_start():
    """make demo's one episode starts where the committed protocol's median successful
    nominal run started, not from the layout's own start (one draw)."""
    from snakeneat import SHIPPED_MODEL
    from snakeneat.hil_sim.chain import representative_start
    from snakeneat.task import START_JITTER
    from snakeneat.train.sim.episode import jittered_start

    model = Path(__file__).resolve().parents[1] / SHIPPED_MODEL
    seed, start = representative_start(model)
    doc = json.loads((model.parent / "protocol" / "protocol.json").read_text())
    nominal = [r for r in doc["episodes"] if r["controller"] == 0 and r["condition"] == 0]
    chosen = next(r for r in nominal if r["seed"] == seed)
    steps = sorted(r["steps"] for r in nominal if r["reached_goal"])
    assert chosen["reached_goal"] and chosen["steps"] == steps[(len(steps) - 1) // 2]
    assert start == jittered_start(seed, START_JITTER)
    assert representative_start(model.parent / "elsewhere" / "best.pkl") is None  # no protocol beside it


def test_a_controller_spec_may_name_the_task_it_runs_with():
    """``best.pkl@TASK`` (pick and protocol): the genome with another task, without a copy."""
    from snakeneat import genome_io
    from snakeneat import task as task_mod
    from snakeneat.train.controllers import load, split_spec

    nav = str(Path(__file__).resolve().parents[1] / "models" / "nav" / "best.pkl")
    _c, stored = load(nav)
    ctrl, gentle = load(nav + "@nav-gentle")
    assert gentle == task_mod.load_preset("nav-gentle") != stored and ctrl.layer.TASK_JSON != load(nav)[0].layer.TASK_JSON
    assert split_spec("gap") == ("gap", None) and split_spec("a@b@nav") == ("a@b", "nav")
    with pytest.raises(genome_io.GenomeFileError, match="needs 120 and 2"):
        load(nav + "@paper")  # 27 inputs against the paper input set's 120
    with pytest.raises(ValueError, match="unknown task 'no-such-task'"):
        load(nav + "@no-such-task")


def test_main_job_quotes_the_condition_table_of_the_committed_protocol():
    from snakeneat import SHIPPED_MODEL
    from snakeneat.hil_sim.chain import _protocol_rows

    md = (Path(__file__).resolve().parents[1] / SHIPPED_MODEL).parent.joinpath("protocol", "protocol.md").read_text()
    rows = _protocol_rows(md, SHIPPED_MODEL).splitlines()
    assert rows[0].startswith("| controller | condition") and len(rows) == 2 + len(protocol.CONDITIONS)
    assert all(r.split("|")[1].strip() == SHIPPED_MODEL for r in rows[2:])
    assert "Where the collisions" in md and not any("obstacles hit most" in r for r in rows)


def test_main_job_reads_a_protocol_stored_gzipped_under_the_path_it_ran_from():
    """make demo MODEL=models/ppo-nav/seed-3/best.json: its protocol is protocol.json.gz and
    names the controller by the path it was evaluated at; the model is its first controller."""
    import gzip

    from snakeneat.hil_sim.chain import _protocol_rows, representative_start

    model = Path(__file__).resolve().parents[1] / "models" / "ppo-nav" / "seed-3" / "best.json"
    seed, _start = representative_start(model)
    doc = json.loads(gzip.decompress((model.parent / "protocol" / "protocol.json.gz").read_bytes()))
    nominal = [r for r in doc["episodes"] if r["controller"] == 0 and r["condition"] == 0]
    steps = sorted(r["steps"] for r in nominal if r["reached_goal"])
    assert next(r for r in nominal if r["seed"] == seed)["steps"] == steps[(len(steps) - 1) // 2]
    rows = _protocol_rows((model.parent / "protocol" / "protocol.md").read_text(), "models/ppo-nav/seed-3/best.json")
    names = {r.split("|")[1].strip() for r in rows.splitlines()[2:]}
    assert len(rows.splitlines()) == 2 + len(protocol.CONDITIONS) and names == {doc["rows"][0]["controller"]}


def test_a_subset_of_conditions_keeps_each_episodes_seed():
    from snakeneat.train import protocol
    whole = protocol.plan(1, 4, 3, "report")
    part = protocol.plan(1, 4, 3, "report", conditions=("nominal", "layouts"))
    assert {protocol.CONDITIONS[e.condition].name for e in part} == {"nominal", "layouts"}
    assert set(part) <= set(whole) and len(part) == 4 + 3
    with pytest.raises(ValueError, match="no condition 'windy'"):
        protocol.plan(1, 4, 3, "report", conditions=("windy",))
