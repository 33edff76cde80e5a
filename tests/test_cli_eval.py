"""The snake-* commands from the command line, as a user runs them: snake-eval and snake-bench
whole, every command's --help and its table of commands."""

import importlib
import json

import pytest

from conftest import run_cli

pytestmark = pytest.mark.slow  # over a few seconds: not in the fast tier (-m 'not slow')

KEYS = {"controller", "arena", "reached_goal", "steps", "sim_time_s", "routing_time_10ms_s", "collisions",
        "fitness", "final_distance_m", "path_length_m", "final_head_pose"}


@pytest.mark.parametrize("controller", ["straight", "reactive"])
def test_baseline_json_is_complete_and_reproducible(tmp_path, controller):
    args = ["--controller", controller, "--arena", "paper", "--json", "--plot", str(tmp_path / "t.png")]
    first = run_cli("snake-eval", *args)
    second = run_cli("snake-eval", *args)
    assert first.returncode == 0, first.stderr
    assert first.stdout == second.stdout  # bit for bit
    m = json.loads(first.stdout)
    assert KEYS <= set(m)
    assert m["controller"] == controller and m["steps"] > 0
    assert m["routing_time_10ms_s"] == pytest.approx(m["steps"] * 0.01)
    assert (tmp_path / "t.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("args,message", [
    (["--controller", "straight", "--arena", "nowhere"], "no such layout"),
    (["--controller", "straight", "--runs", "0"], "--runs"),
    (["missing.pkl"], "no such file"),
    (["--json"], "either a genome"),  # options but no controller (nothing at all: test_nothing_given_names_the_commands)
    (["--controller", "straight", "--task", "nosuch"], "unknown task"),
])
def test_bad_input_one_line_error(args, message):
    r = run_cli("snake-eval", *args)
    assert r.returncode == 2
    err = [line for line in r.stderr.splitlines() if line.startswith("snake-eval")]
    assert len(err) == 1 and message in err[0]


@pytest.mark.parametrize("args, missing", [
    (["snake-eval", "compare", "nosuch.toml"], "nosuch.toml"),
    (["snake-train", "run", "nosuch.toml"], "nosuch.toml"),
    (["snake-train", "curve", "--ppo", "a=nosuch", "--out", "f.png"], "nosuch/curve.csv"),
])
def test_a_missing_file_is_named_as_a_user_reads_it(tmp_path, args, missing):
    """'FILE: No such file or directory', not Python's '[Errno 2] ...' (cli_options.error_text)."""
    r = run_cli(*args, cwd=tmp_path)
    assert r.returncode == 2
    assert r.stderr.splitlines() == [f"{' '.join(args[:2])}: error: {missing}: No such file or directory"], r.stderr


@pytest.mark.parametrize("command", ["snake-eval", "snake-eval protocol", "snake-eval compare",
                                     "snake-bench", "snake-bench mcu", "snake-train",
                                     "snake-train run", "snake-train cma", "snake-train ppo", "snake-train pick",
                                     "snake-train ablate", "snake-train curve", "snake-export", "snake-sil",
                                     "snake-sil loss-sweep"])
def test_help(command):
    """Every command's --help prints (a help text with a bare % once broke argparse)."""
    r = run_cli(*command.split(), "--help")
    assert r.returncode == 0 and "usage" in r.stdout, r.stderr[-300:]


@pytest.mark.parametrize("prog, module, typo, also", [
    ("snake-train", "snakeneat.train.cli_train", "trian", ""),
    ("snake-eval", "snakeneat.train.cli_eval", "protcol", " or controller file"),
    ("snake-sil", "snakeneat.hil_sim.cli", "loss-swep", ""),
])
def test_help_lists_every_command_first_and_an_unknown_one_is_refused(prog, module, typo, also):
    commands = importlib.import_module(module).COMMANDS
    shown = run_cli(prog, "--help")
    assert shown.returncode == 0
    head = shown.stdout.split("options:")[0]  # the commands come before the options of the command itself
    assert all(f"  {name} " in head for name in commands), head
    for name in commands:
        sub = run_cli(prog, name, "--help")
        assert sub.returncode == 0 and sub.stdout.startswith(f"usage: {prog} {name}"), (name, sub.stderr[-300:])
    bad = run_cli(prog, typo, "--json")
    assert bad.returncode == 2
    assert bad.stderr.splitlines() == [f"{prog}: error: no command{also} {typo!r}; the commands are "
                                       + ", ".join(commands) + f" ({prog} --help)"], bad.stderr


@pytest.mark.parametrize("prog, module, without", [
    ("snake-train", "snakeneat.train.cli_train", "--out DIR for one NEAT run"),
    ("snake-eval", "snakeneat.train.cli_eval", "a controller file (or --controller NAME) for its episodes"),
])
def test_nothing_given_names_the_commands(prog, module, without):
    """A newcomer's first try, the bare command: one line that names what it takes, not
    argparse's word for a missing option."""
    commands = importlib.import_module(module).COMMANDS
    r = run_cli(prog)
    assert r.returncode == 2
    assert r.stderr.splitlines() == [f"{prog}: error: name a command ({', '.join(commands)}) or {without} ({prog} --help)"], r.stderr


def test_bench_without_a_benchmark_names_them():
    r = run_cli("snake-bench")
    assert r.returncode == 2
    assert r.stderr.splitlines()[-1] == "snake-bench: error: the following arguments are required: {sim,mcu,fold,sil,pil,breed}"


def test_list_of_layouts_reports_each_and_the_success_rate(tmp_path):
    r = run_cli("snake-eval", "--controller", "reactive", "--arena", "random:4-6", "--json", "--figures", str(tmp_path))
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout)
    assert [a["arena"] for a in m["arenas"]] == ["random:4", "random:5", "random:6"]
    assert m["success_rate"] == pytest.approx(sum(a["reached"] for a in m["arenas"]) / 3)
    assert 0 < m["success_rate"] < 1  # measured: goal in random:5 only
    saved = json.loads((tmp_path / "layouts.json").read_text())
    assert saved["arenas"] == m["arenas"] and saved["command"].startswith("snake-eval")
    assert (tmp_path / "layouts.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
