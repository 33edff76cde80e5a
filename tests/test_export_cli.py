"""snake-export: inputs it takes, what it refuses (writing nothing), reproducible bytes, --report."""

import json
import math
import os
import pickle
import shutil
import subprocess

import pytest

from conftest import ROOT, run_cli
from exporting import CFLAGS, config_file, export, genomes, save
from snakeneat import genome_io
from snakeneat.neat_config import load_neat_config
from snakeneat.task import load_preset

ROOT_MODELS = ROOT / "models"


@pytest.fixture()
def paper_genome(tmp_path):
    ini = config_file(tmp_path)
    cfg = load_neat_config(ini)
    return genomes(cfg, seed=3, count=1)[0], cfg, ini


def test_same_input_same_bytes_and_it_compiles(tmp_path, paper_genome):
    g, cfg, ini = paper_genome
    f = save(tmp_path, g, ini)
    outs = []
    for _ in range(2):
        code, c = export(tmp_path, f, out_dir="same")
        assert code == 0
        outs.append({p.name: p.read_bytes() for p in c.parent.iterdir()})
    assert outs[0] == outs[1]
    plain = tmp_path / "plain"
    plain.write_text("x")
    assert {p.name: p.stat().st_mode for p in c.parent.iterdir()} == dict.fromkeys(outs[0], plain.stat().st_mode)
    src = outs[0]["controller.c"].decode()
    assert "genome sha256" in src and "NEAT config sha256" in src and "snake-export 0." in src
    assert "static const float snake_weight" in src and "#include <math.h>" not in src
    for opt in ("-O0", "-O2", "-Os"):
        subprocess.run(["gcc", *CFLAGS, opt, "-c", str(c), "-o", str(tmp_path / f"c{opt}.o")], check=True)


def test_a_table_without_padding_compiles(tmp_path, paper_genome):
    """Every node's connections a multiple of four fill its slots: no padding, so no zero
    source to declare (an unused static const is an error under -Werror; a nav-relu genome
    of an ablation run met it in training)."""
    g, cfg, ini = paper_genome
    g.connections.clear()
    for out in (0, 1):
        for i in range(4):
            g.add_connection(cfg.genome_config, -(1 + 2 * i + out), out, 0.5 + i, True)  # not one run of inputs
    code, c = export(tmp_path, save(tmp_path, g, ini))
    assert code == 0
    src = c.read_text()
    assert "snake_source" in src and "snake_zero" not in src
    subprocess.run(["gcc", *CFLAGS, "-O2", "-c", str(c), "-o", str(tmp_path / "c.o")], check=True)


def test_bare_genome_with_config_and_json_give_the_same_c(tmp_path, paper_genome):
    g, cfg, ini = paper_genome
    code, c1 = export(tmp_path, save(tmp_path, g, ini, task=None), out_dir="a")
    bare = tmp_path / "bare.pkl"
    bare.write_bytes(pickle.dumps(g))
    code2, c2 = export(tmp_path, bare, "--config", str(ini), out_dir="b")
    genome_io.save_controller(tmp_path / "j", g, ini.read_text(), None, "paper")
    code3, c3 = export(tmp_path, tmp_path / "j" / "best.json", out_dir="c")
    assert code == code2 == code3 == 0

    def body(p):  # without the command line, which names the input
        return [line for line in p.read_text().splitlines() if "command snake-export" not in line]
    assert body(c1) == body(c2) == body(c3)


def test_malicious_pickle_is_refused_before_it_runs(tmp_path):
    marker = tmp_path / "pwned"

    class Evil:
        def __reduce__(self):
            return (os.system, (f"touch {marker}",))

    bad = tmp_path / "evil.pkl"
    bad.write_bytes(pickle.dumps({"format": genome_io.FORMAT, "genome": Evil()}))
    r = run_cli("snake-export", str(bad), "-o", str(tmp_path / "out" / "controller.c"))
    assert r.returncode == 2 and "refusing to unpickle posix.system" in r.stderr
    assert not marker.exists() and not (tmp_path / "out").exists()


def _refused(tmp_path, genome_file, *extra, message):
    out = tmp_path / "refused"
    out.mkdir(exist_ok=True)
    (out / "controller.c").write_text("/* the previous export */\n")
    code, c = export(tmp_path, genome_file, *extra, out_dir="refused")
    assert code == 2
    assert sorted(p.name for p in out.iterdir()) == ["controller.c"]  # nothing written, no temp left
    assert (out / "controller.c").read_text() == "/* the previous export */\n"


@pytest.mark.parametrize("damage,message", [
    ("nan_weight", "weight of connection"),
    ("inf_bias", "bias is inf"),
    ("nan_response", "response is nan"),
    ("activation", "activation 'swish'"),
    ("aggregation", "aggregation 'sumsq'"),
    ("cycle", "closes a cycle"),
    ("foreign_input", "genome uses inputs [-500]"),
    ("no_output", "lacks output nodes"),
])
def test_refusals(tmp_path, paper_genome, capsys, damage, message):
    g, cfg, ini = paper_genome
    hidden = max(g.nodes)
    if damage == "nan_weight":
        next(iter(g.connections.values())).weight = math.nan
    elif damage == "inf_bias":
        g.nodes[0].bias = math.inf
    elif damage == "nan_response":
        g.nodes[1].response = math.nan
    elif damage == "activation":
        g.nodes[0].activation = "swish"
    elif damage == "aggregation":
        g.nodes[0].aggregation = "sumsq"
    elif damage == "cycle":
        a, b = next(k for k in g.connections if k[0] >= 0 and k[1] >= 0 and k[0] != k[1]) if any(
            k[0] >= 0 for k in g.connections) else (hidden, 0)
        g.add_connection(cfg.genome_config, 0, hidden, 1.0, True)
        g.add_connection(cfg.genome_config, hidden, 0, 1.0, True)
    elif damage == "foreign_input":
        g.add_connection(cfg.genome_config, -500, 0, 1.0, True)
    elif damage == "no_output":
        del g.nodes[1]
    _refused(tmp_path, save(tmp_path, g, ini), message=message)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_recurrent_config_and_wrong_shape_refused(tmp_path, capsys):
    ini = config_file(tmp_path, inputs=10, outputs=2)
    cfg = load_neat_config(ini, controller_shape=False)
    g = genomes(cfg, seed=1, count=1)[0]
    f = save(tmp_path, g, ini)
    _refused(tmp_path, f, message="120 inputs")
    assert "use --net-only" in capsys.readouterr().err
    code, _ = export(tmp_path, f, "--net-only", out_dir="netonly")
    assert code == 0
    rec = tmp_path / "rec.ini"
    rec.write_text(ini.read_text().replace("feed_forward            = True", "feed_forward            = False"))
    _refused(tmp_path, save(tmp_path, g, rec, "r.pkl"), "--net-only", message="feed_forward")
    assert "feed_forward" in capsys.readouterr().err


def test_report_json(tmp_path, paper_genome):
    g, cfg, ini = paper_genome
    f = save(tmp_path, g, ini)
    r = run_cli("snake-export", str(f), "--report", "--json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["inputs"] == 120 and rep["outputs"] == 2 and rep["mode"] == "table"
    assert rep["parameters"] == rep["enabled_connections"] + 2 * rep["nodes"]
    folded = json.loads(run_cli("snake-export", str(f), "--report", "--json", "--fold-affine").stdout)
    assert folded["folded_parameters"] == 242 and folded["table_bytes_total"] == 968
    assert not (tmp_path / "firmware").exists()


def test_header_comment_describes_the_mode_generated(tmp_path, paper_genome):
    g, cfg, ini = paper_genome
    f = save(tmp_path, g, ini)
    for mode, says, never in (((), "table-driven", "folded affine form"), (("--fold-affine",), "folded affine form", "table-driven")):
        code, c = export(tmp_path, f, *mode, out_dir="fold" if mode else "table")
        assert code == 0
        head = c.read_text().split("*/", 1)[0]
        assert says in head and never not in head, mode


@pytest.mark.skipif(shutil.which("nm") is None, reason="needs binutils' nm")
def test_the_header_says_whether_the_controller_keeps_state(tmp_path, paper_genome):
    """What the header promises about globals is what the object file holds: the folded form
    has no writable data, the table form one value array, and its header says it is not
    reentrant."""
    g, cfg, ini = paper_genome
    f = save(tmp_path, g, ini)
    for mode in ((), ("--fold-affine",)):
        code, c = export(tmp_path, f, *mode, out_dir="fold" if mode else "table")
        assert code == 0
        obj = c.with_suffix(".o")
        # no PIC: the const pointer table goes to .rodata, not .data.rel.ro
        subprocess.run(["gcc", "-std=c99", "-O2", "-fno-pic", "-c", "-o", str(obj), str(c)], check=True)
        writable = [line.split()[-1] for line in subprocess.run(["nm", str(obj)], capture_output=True, text=True,
                                                                  check=True).stdout.splitlines()
                    if line.split()[-2] in "bBdD"]
        header = c.with_suffix(".h").read_text().split("*/", 1)[0]
        if writable:
            assert writable == ["snake_v"] and "not reentrant" in header and "no mutable globals" not in header
        else:
            assert "no mutable globals" in header and "not reentrant" not in header
        assert bool(writable) == (not mode)


def test_fold_when_affine_folds_only_affine_genomes(tmp_path, paper_genome):
    """The firmware's form (make -C firmware generate, make demo): an affine genome folded,
    one with nonlinear nodes table-driven, where --fold-affine refuses it."""
    g, cfg, ini = paper_genome
    code, c = export(tmp_path, save(tmp_path, g, ini), "--fold-when-affine", out_dir="affine")
    assert code == 0 and "folded affine form" in c.read_text().split("*/", 1)[0]
    mixed = config_file(tmp_path, everything=True)
    nonlinear = save(tmp_path, genomes(load_neat_config(mixed), seed=4, count=1, every_function=True)[0], mixed, "n.pkl")
    code, c = export(tmp_path, nonlinear, "--fold-when-affine", out_dir="nonlinear")
    assert code == 0 and "table-driven" in c.read_text().split("*/", 1)[0]
    refused = run_cli("snake-export", str(nonlinear), "--fold-affine", "-o", str(tmp_path / "no" / "controller.c"))
    assert refused.returncode == 2 and not (tmp_path / "no").exists()
    both = run_cli("snake-export", str(nonlinear), "--fold-affine", "--fold-when-affine", "--report")
    assert both.returncode == 2 and "not allowed with" in both.stderr


def test_nav_genome_without_its_task_is_refused(tmp_path):
    """A nav genome stored without its task would be exported as a paper controller: refused."""
    from snakeneat.neat_config import load_neat_config
    from snakeneat.train.neat_setup import CONFIGS_DIR
    cfg = load_neat_config(CONFIGS_DIR / "nav.ini", num_inputs=27)
    g = genomes(cfg, seed=4, count=1)[0]
    bare = save(tmp_path, g, CONFIGS_DIR / "nav.ini", "nav.pkl", task=None)
    r = run_cli("snake-export", str(bare), "-o", str(tmp_path / "x" / "controller.c"))
    assert r.returncode == 2 and not (tmp_path / "x").exists()
    last = r.stderr.strip().splitlines()[-1]
    assert "needs 120 inputs" in last and "give --task" in last
    ok = run_cli("snake-export", str(bare), "--task", "nav", "-o", str(tmp_path / "y" / "controller.c"))
    assert ok.returncode == 0, ok.stderr
    assert "#define SNAKE_NEEDS_GOAL 1" in (tmp_path / "y" / "controller.h").read_text()
    assert load_preset("nav").num_inputs == 27


def test_a_generation_file_becomes_a_shipped_controller(tmp_path):
    """python -m snakeneat.genome_io: a run's generations/NNNN.json as best.pkl + best.json."""
    import sys
    src = ROOT_MODELS / "nav" / "stage1" / "best.json"
    r = subprocess.run([sys.executable, "-m", "snakeneat.genome_io", str(src), str(tmp_path / "m")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    a = genome_io.load_controller(tmp_path / "m" / "best.pkl")
    b = genome_io.load_controller(src)
    assert genome_io.genome_to_dict(a[0]) == genome_io.genome_to_dict(b[0]) and a[3] == b[3]
    bad = subprocess.run([sys.executable, "-m", "snakeneat.genome_io", str(tmp_path / "none.json"), str(tmp_path / "x")],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "no such file" in bad.stderr and not (tmp_path / "x").exists()


def test_a_controller_moves_onto_another_task(tmp_path):
    """genome_io --task: the same genome stored with another task (here a narrower gait);
    a task that feeds another number of inputs is a one-line error and writes nothing."""
    import sys
    src = ROOT_MODELS / "nav" / "stage1" / "best.json"
    cmd = [sys.executable, "-m", "snakeneat.genome_io", str(src)]
    r = subprocess.run(cmd + [str(tmp_path / "m"), "--task", "nav-narrow"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    moved, before = genome_io.load_controller(tmp_path / "m" / "best.json"), genome_io.load_controller(src)
    assert genome_io.genome_to_dict(moved[0]) == genome_io.genome_to_dict(before[0])
    assert moved[3] == load_preset("nav-narrow").to_dict() != before[3]
    bad = subprocess.run(cmd + [str(tmp_path / "x"), "--task", "paper"], capture_output=True, text=True)
    assert bad.returncode == 2 and not (tmp_path / "x").exists()
    assert bad.stderr.strip().splitlines()[-1].endswith("task paper feeds 120 inputs; the genome's config has 27")


def test_the_shipped_controller_is_what_its_provenance_command_writes(tmp_path):
    """models/nav/PROVENANCE.md: stage 3's generation-6 best (best.json, as the run wrote it)
    stored with its own task gives models/nav's best.pkl byte for byte; stage 2's command (its
    generation-17 best with the nav-brisk task) gives models/nav/stage2's best files, where
    stage 3 starts."""
    import sys
    store = [sys.executable, "-m", "snakeneat.genome_io"]
    for source, out, task, model in (("nav/best.json", "v8", [], "nav"),
                                     ("nav/stage2/generation-17.json", "v7", ["--task", "nav-brisk"], "nav/stage2")):
        r = subprocess.run(store + [str(ROOT_MODELS / source), str(tmp_path / out), *task], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        for name in ("best.json", "best.pkl"):
            assert (tmp_path / out / name).read_bytes() == (ROOT_MODELS / model / name).read_bytes(), (model, name)


def test_an_activation_the_exporter_cannot_write_is_an_export_error(paper_genome):
    """A plan with an activation the C has no code for is refused at export time, naming it;
    never a C switch that would return 0 for it."""
    import dataclasses

    from snakeneat.export.generate import generate
    from snakeneat.export.plan import ExportError, build_plan

    g, cfg, _ = paper_genome
    plan = build_plan(g, cfg)
    odd = dataclasses.replace(plan, nodes=(dataclasses.replace(plan.nodes[0], activation="swish"), *plan.nodes[1:]))
    with pytest.raises(ExportError, match=f"node {plan.nodes[0].key}: activation 'swish'"):
        generate(odd, c_name="c.c", header_name="c.h", twin_name="t.py", provenance=[], task=None, net_only=True,
                 folded=False)
    c = generate(plan, c_name="c.c", header_name="c.h", twin_name="t.py", provenance=[], task=None, net_only=True,
                 folded=False)["c.c"]
    activate = c[c.index("static float snake_activate"):].split("\n}\n", 1)[0]
    assert "return 0.0f;" not in activate
